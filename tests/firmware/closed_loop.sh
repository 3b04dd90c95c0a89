#!/usr/bin/env bash
# The closed loop in QEMU (ctest firmware_qemu_closed_loop, docs/firmware.md "Closed loop in QEMU"): the
# closed-loop image drives its own CMSDK UART driver and Dynamixel code on UART0, a QEMU chardev socket, against
# nine simulated servos on the MuJoCo leader arm played by sim_servo_peer.
#
#   1. the image passes the same static proofs as the self-test image: linked with the heap guard, no
#      allocator / exception / RTTI symbols, flash and RAM within 64 KiB / 16 KiB, worst-case stack within 4 KiB;
#   2. the peer listens on two Unix sockets; QEMU connects UART0 (the Dynamixel bus) to the first and UART1
#      (the host link: CAN frames in the COBS carrier) to the second, and runs the image. On UART1 the peer
#      plays the host: it checks every LeaderState against the plant and sends SHC off/on, an e-stop latch and
#      reset, and time-sync requests (tests/firmware/tools/host_link_checker.hpp);
#   3. PASS only if QEMU exits 0 with "AIREC CLOSED LOOP PASS", the peer exits 0 with "SIM SERVO PEER PASS"
#      (it saw one Fast Sync Read and one Sync Write per tick, the released arm came back to neutral, every Goal
#      Current stayed in the SHC band), and the firmware counted CRC errors for the replies the peer corrupted.
#
#   usage: closed_loop.sh PEER [STACK_REPORT_TOOL]
#   environment: AIREC_FW_IMAGE (default build/firmware-m4/firmware/airec_leader_mps2_closed_loop.elf),
#                QEMU_TIMEOUT_S (default 120)
# Every wait has a timeout; the peer and QEMU are killed and the socket removed on any exit.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
src=$(cd "$here/../.." && pwd)
peer=${1:?usage: closed_loop.sh PEER [STACK_REPORT_TOOL]}
stack_tool=${2:-}
image=${AIREC_FW_IMAGE:-$src/build/firmware-m4/firmware/airec_leader_mps2_closed_loop.elf}
qemu_timeout=${QEMU_TIMEOUT_S:-120}

# The run (2026-12-12): 3000 ticks (the image's AIREC_CLOSED_LOOP_TICKS), the arm held displaced for 200 and
# then released, one read reply in 500 corrupted (54 of 27,000: each costs the firmware's 10 ms reply timeout,
# ~125 ms of host time at -icount shift=0).
ticks=3000
hold_ticks=200
corrupt_every=500
# -icount shift=0: 1 instruction = 1 ns of QEMU time. While the guest polls UART0 for a byte the host has not
# delivered yet, QEMU time runs at the guest's instruction rate; at shift=0 a reply costs ~10 us of it, so the
# loop keeps its 1 kHz in QEMU time (at shift=5, as the self-test runs, it cost ~7 ms). sleep=off: WFI between
# ticks jumps to the next SysTick, so idle time costs no host time.
qemu_icount=shift=0,align=off,sleep=off

for tool in qemu-system-arm timeout arm-none-eabi-nm ninja; do
  command -v "$tool" >/dev/null 2>&1 ||
    { echo "closed loop: missing $tool; run scripts/install-deps.sh" >&2; exit 1; }
done
[ -x "$peer" ] || { echo "closed loop: no peer binary at $peer" >&2; exit 1; }
[ -f "$image" ] || { echo "closed loop: no image at $image; build the firmware-m4 preset first" >&2; exit 1; }

work=$(mktemp -d "${TMPDIR:-/tmp}/airec-closed-loop.XXXXXX")
socket=$work/uart0.sock
host_socket=$work/uart1.sock
peer_pid=
qemu_pid=
cleanup() {
  # Only the processes this script started, by their PID.
  [ -n "$qemu_pid" ] && kill "$qemu_pid" 2>/dev/null || true
  [ -n "$peer_pid" ] && kill "$peer_pid" 2>/dev/null || true
  wait 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
trap 'exit 143' TERM INT  # so that a ctest timeout still runs the cleanup
[ ${#socket} -lt 100 ] || { echo "closed loop: socket path too long for AF_UNIX: $socket" >&2; exit 1; }

status=0
fail() { echo "CLOSED LOOP FAIL: $*"; status=1; }

# 1. Static proofs of the image.
fw_build=$(dirname "$(dirname "$image")")
link_line=$(ninja -C "$fw_build" -t commands "firmware/$(basename "$image")" 2>/dev/null | tail -1 || true)
heap_guard=(malloc free calloc realloc _malloc_r _free_r _calloc_r _realloc_r
            _Znwj _Znaj _ZdlPv _ZdaPv _ZdlPvj _ZdaPvj)
for sym in "${heap_guard[@]}"; do
  grep -q -- "--wrap=$sym\b" <<<"$link_line" || { fail "the image's link line lacks --wrap=$sym"; break; }
done
AIREC_FW_IMAGE=$image bash "$here/build_and_run.sh" symbols || fail "symbol scan"
AIREC_FW_IMAGE=$image bash "$here/build_and_run.sh" size || fail "size budget"
AIREC_FW_IMAGE=$image bash "$here/build_and_run.sh" stack "$stack_tool" || fail "stack budget"

# 2. The peer first (it owns the socket), then QEMU, each under its own timeout.
timeout $((qemu_timeout + 30)) "$peer" --socket "$socket" --expect-ticks "$ticks" --hold-ticks "$hold_ticks" \
  --corrupt-every "$corrupt_every" --accept-timeout-s 30 --idle-timeout-s 30 --host-socket "$host_socket" \
  >"$work/peer.log" 2>&1 &
peer_pid=$!
for _ in $(seq 100); do
  [ -S "$socket" ] && [ -S "$host_socket" ] && break
  kill -0 "$peer_pid" 2>/dev/null || break
  sleep 0.1
done
if [ ! -S "$socket" ] || [ ! -S "$host_socket" ]; then
  cat "$work/peer.log"
  echo "CLOSED LOOP FAIL: the peer did not open $socket and $host_socket"
  exit 1
fi

started=$(date +%s.%N)
timeout "$qemu_timeout" qemu-system-arm -M mps2-an386 -nographic -monitor none \
  -chardev "socket,id=dxl,path=$socket" -serial chardev:dxl \
  -chardev "socket,id=host,path=$host_socket" -serial chardev:host \
  -semihosting-config enable=on,target=native -icount "$qemu_icount" -kernel "$image" >"$work/qemu.log" 2>&1 &
qemu_pid=$!
qemu_rc=0
wait "$qemu_pid" || qemu_rc=$?
qemu_pid=
# QEMU's exit closes the socket, which ends the peer at once. If QEMU never connected (it failed to start),
# the peer would wait for its accept timeout: give it 10 s, then stop it.
for _ in $(seq 100); do
  kill -0 "$peer_pid" 2>/dev/null || break
  sleep 0.1
done
kill "$peer_pid" 2>/dev/null || true
peer_rc=0
wait "$peer_pid" || peer_rc=$?
peer_pid=
elapsed=$(awk -v a="$started" -v b="$(date +%s.%N)" 'BEGIN {printf "%.1f", b - a}')

echo "--- firmware (QEMU UART0 and UART1 <-> sim_servo_peer), qemu exit $qemu_rc"
cat "$work/qemu.log"
echo "--- sim_servo_peer, exit $peer_rc"
cat "$work/peer.log"
echo "---"

# 3. Verdict.
[ "$qemu_rc" -eq 0 ] || fail "qemu exit status $qemu_rc (124: timeout, 3: watchdog, 98: hard fault)"
grep -q '^AIREC CLOSED LOOP PASS$' "$work/qemu.log" || fail "no AIREC CLOSED LOOP PASS marker"
! grep -q '^FAIL ' "$work/qemu.log" || fail "a firmware check failed"
[ "$peer_rc" -eq 0 ] || fail "peer exit status $peer_rc (124: timeout)"
grep -q '^SIM SERVO PEER PASS$' "$work/peer.log" || fail "no SIM SERVO PEER PASS marker"
grep -q '^PEER host link: states=' "$work/peer.log" || fail "the peer did not check the host link"
crc_errors=$(sed -nE 's/^INFO bus:.* crc_errors=([0-9]+).*/\1/p' "$work/qemu.log")
missing=$(sed -nE 's/^INFO bus:.* missing_replies=([0-9]+).*/\1/p' "$work/qemu.log")
corrupted=$(sed -nE 's/^PEER faults: corrupted=([0-9]+) .*/\1/p' "$work/peer.log")
if [ -z "$crc_errors" ] || [ -z "$corrupted" ] || [ "$crc_errors" -eq 0 ]; then
  fail "the firmware reported no CRC errors for the replies the peer corrupted (${corrupted:-?})"
fi
# Exact detection needs every good reply in time: a host stall longer than the reply timeout (~125 ms while the
# guest polls) makes a reply late, which the loop survives but which changes the counts. Reported, not failed.
if [ -n "$crc_errors" ] && [ -n "$corrupted" ] && [ -n "$missing" ]; then
  # The image reads with Fast Sync Read: one corrupted part fails the combined reply, so each costs all nine
  # servos of that tick (docs/dynamixel.md). With Sync Read it would be one servo each.
  servos=9
  if [ "$crc_errors" = "$corrupted" ] && [ "$missing" = "$((servos * corrupted))" ]; then
    echo "detection exact: $corrupted replies corrupted, $crc_errors CRC errors, $missing missing servo replies" \
         "($servos per corrupted Fast Sync Read reply)"
  else
    echo "detection not exact (host stalls made replies late): $corrupted replies corrupted, $crc_errors CRC" \
         "errors, $missing missing replies"
  fi
fi
echo "host time of the QEMU run: $elapsed s"
if [ $status -eq 0 ]; then echo "CLOSED LOOP OK"; else echo "CLOSED LOOP FAIL"; fi
exit $status
