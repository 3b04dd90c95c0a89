"""A client of `airec sim servos --pty` that knows nothing of airec: the pty opened with os.open (no pyserial,
no DynamixelSDK), raw Protocol 2.0 packets written, the status bytes checked by hand (header, ID, 0x55,
error, the Ping's model number and firmware, CRC-16 as the e-manual gives it). Then one Fast Sync Read of
every ID (the request's bytes from argv, as `airec dxl encode` printed them): one combined reply whose CRC
and length are checked.

usage: sim_servos_pty_check.py PTY IDS FAST_SYNC_READ_HEX
"""
import os
import select
import sys
import time


def crc16(data):
    crc = 0
    for byte in data:
        i = ((crc >> 8) ^ byte) & 0xFF
        c = i << 8
        for _ in range(8):
            c = ((c << 1) ^ 0x8005) if c & 0x8000 else (c << 1)
        crc = ((crc << 8) ^ c) & 0xFFFF
    return crc


def with_crc(body):
    c = crc16(body)
    return bytes(body) + bytes([c & 0xFF, c >> 8])


def read_packet(fd, timeout_s=1.0):
    """One status packet: the header, then LEN bytes."""
    buf = b""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if len(buf) >= 7 and len(buf) >= 7 + (buf[5] | buf[6] << 8):
            return buf
        ready, _, _ = select.select([fd], [], [], 0.05)
        if ready:
            buf += os.read(fd, 4096)
    raise SystemExit(f"no complete status packet within {timeout_s} s, got {buf.hex(' ')}")


def check_status(packet, servo_id, params_len):
    if packet[:4] != b"\xff\xff\xfd\x00":
        raise SystemExit(f"bad header: {packet.hex(' ')}")
    length = packet[5] | packet[6] << 8
    if packet[4] != servo_id or packet[7] != 0x55 or length != 4 + params_len:
        raise SystemExit(f"not the status of ID {servo_id} with {params_len} parameters: {packet.hex(' ')}")
    if packet[8] != 0:
        raise SystemExit(f"error byte {packet[8]:#x}: {packet.hex(' ')}")
    end = 7 + length
    if crc16(packet[: end - 2]) != (packet[end - 2] | packet[end - 1] << 8):
        raise SystemExit(f"CRC mismatch: {packet.hex(' ')}")
    return packet[9 : end - 2]


def main():
    path, ids, fast_sync_hex = sys.argv[1], [int(i) for i in sys.argv[2].split(",")], sys.argv[3]
    fd = os.open(path, os.O_RDWR | os.O_NOCTTY)
    for servo_id in ids:
        os.write(fd, with_crc([0xFF, 0xFF, 0xFD, 0x00, servo_id, 0x03, 0x00, 0x01]))
        params = check_status(read_packet(fd), servo_id, 3)
        model = params[0] | params[1] << 8
        if model not in (1020, 1130):  # XM430-W350, XM540-W150
            raise SystemExit(f"ID {servo_id}: model number {model}")
    print(f"ping: {len(ids)} servos answered, CRC and model checked")

    os.write(fd, bytes.fromhex(fast_sync_hex))
    reply = read_packet(fd)
    # One packet from 0xFE: per servo ERR, ID, 4 data bytes, CRC (8 bytes), the last CRC being the packet's.
    length = reply[5] | reply[6] << 8
    if reply[4] != 0xFE or reply[7] != 0x55 or length != 1 + 8 * len(ids):
        raise SystemExit(f"not a Fast Sync Read reply of {len(ids)} servos: {reply.hex(' ')}")
    end = 7 + length
    if crc16(reply[: end - 2]) != (reply[end - 2] | reply[end - 1] << 8):
        raise SystemExit(f"Fast Sync Read reply: CRC mismatch: {reply.hex(' ')}")
    seen = [reply[9 + 8 * k] for k in range(len(ids))]
    if seen != ids:
        raise SystemExit(f"Fast Sync Read reply: IDs {seen}, expected {ids}")
    print(f"fast sync read: one reply of {len(ids)} servos, CRC checked")
    os.close(fd)


main()
