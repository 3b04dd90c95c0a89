#!/usr/bin/env python3
"""Reads a candump log the bridge wrote with python-can (an independent reader) and checks every frame against
the expectation file write_candump_sample wrote beside it. Usage: read_candump_with_python_can.py LOG EXPECTED.
Fails (exit 1) if python-can is missing: this test must not pass by skipping."""
import sys

try:
    import can
except ImportError:
    sys.exit("FAIL: python-can is not installed for " + sys.executable + " (Debian: apt-get install python3-can)")


def main(log_path, expected_path):
    expected = []
    with open(expected_path) as f:
        for line in f:
            (channel, time_us, can_id, ext, fd, brs, esi, remote, error, dlc, data) = line.split()
            expected.append(dict(channel=channel, time_us=int(time_us), id=int(can_id, 16), ext=ext == "1",
                                 fd=fd == "1", brs=brs == "1", esi=esi == "1", remote=remote == "1",
                                 error=error == "1", dlc=int(dlc), data=b"" if data == "-" else bytes.fromhex(data)))
    # LogReader picks the reader by the suffix (.log -> CanutilsLogReader); use both to check that path too.
    messages = list(can.LogReader(log_path))
    direct = list(can.CanutilsLogReader(log_path))
    failures = []
    if len(messages) != len(expected) or len(direct) != len(expected):
        failures.append(f"{len(messages)} / {len(direct)} messages read, {len(expected)} written")
    for n, (m, e) in enumerate(zip(messages, expected), start=1):
        def check(what, got, want):
            if got != want:
                failures.append(f"frame {n}: {what} is {got!r}, wrote {want!r}")
        check("timestamp (us)", round(m.timestamp * 1e6), e["time_us"])
        check("is_error_frame", m.is_error_frame, e["error"])
        if e["error"]:
            continue  # python-can keeps neither id nor data of an error frame
        check("channel", m.channel, e["channel"])
        check("arbitration_id", m.arbitration_id, e["id"])
        check("is_extended_id", m.is_extended_id, e["ext"])
        check("is_fd", m.is_fd, e["fd"])
        check("bitrate_switch", m.bitrate_switch, e["brs"])
        check("error_state_indicator", m.error_state_indicator, e["esi"])
        check("is_remote_frame", m.is_remote_frame, e["remote"])
        check("dlc", m.dlc, e["dlc"])
        if not e["remote"]:
            check("data", bytes(m.data), e["data"])
    for a, b in zip(messages, direct):
        if not a.equals(b):
            failures.append(f"LogReader and CanutilsLogReader disagree: {a} / {b}")
    if failures:
        print("\n".join("FAIL " + f for f in failures))
        return 1
    print(f"ok: python-can {can.__version__} read all {len(expected)} frames of {log_path} as written")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1], sys.argv[2]))
