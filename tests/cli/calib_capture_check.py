#!/usr/bin/python3
"""`airec calib capture` as a user runs it: on the simulated leader in virtual time (--sim), stopped by
--max-rows as Ctrl-C would stop it and resumed by the same command without repeating a row, refused (exit 2)
when --out holds another pose set's rows; and over a real serial path in real time (`airec sim servos --pty`
with a joint calibration file), whose CSV has the --sim one's shape.

usage: calib_capture_check.py AIREC MODELS_DIR WORKDIR
"""
import os
import select
import shutil
import signal
import subprocess
import sys
import time

AIREC, MODELS, WORK = sys.argv[1], sys.argv[2], sys.argv[3]
URDF = os.path.join(MODELS, "leader_arm.urdf")
passed = 0


def fail(name, detail):
    raise SystemExit(f"FAIL {name}: {detail}")


def ok(name):
    global passed
    passed += 1
    print(f"ok   {name}")


def run(args, timeout=300):
    p = subprocess.run([AIREC] + args, capture_output=True, text=True, timeout=timeout)
    return p.returncode, p.stdout, p.stderr


def rows_of(path):
    """(header, rows) of a gravity samples CSV, comments skipped."""
    lines = [l.rstrip("\n") for l in open(path) if not l.startswith("#") and l.strip()]
    if not lines:  # created, its first bytes not written yet
        return [], []
    return lines[0].split(","), [l.split(",") for l in lines[1:]]


shutil.rmtree(WORK, ignore_errors=True)
os.makedirs(WORK)
sim_csv = os.path.join(WORK, "sim.csv")
sim = ["calib", "capture", "--urdf", URDF, "--sim", "leader", "--perturb-seed", "3", "--poses", "12",
       "--out", sim_csv]

# Stopped after 5 rows: they are on disk, the message says how to resume.
code, out, err = run(sim + ["--max-rows", "5"])
if code != 0 or "stopped after 5 new rows" not in out or "run the same command again" not in out:
    fail("max-rows", f"exit {code}\n{out}\n{err}")
if "condition number" not in out:
    fail("condition-number", out)
header, rows = rows_of(sim_csv)
if len(rows) != 5:
    fail("max-rows-file", f"{len(rows)} rows")
ok("max-rows stops after 5 rows, on disk")

# The same command completes the set without repeating a row.
code, out, err = run(sim)
if code != 0 or "resuming: 5 of 24" not in out or "captured 19 rows (24 of 24" not in out:
    fail("resume", f"exit {code}\n{out}\n{err}")
header, rows = rows_of(sim_csv)
keys = [(int(r[0]), int(r[1])) for r in rows]
if len(rows) != 24 or len(set(keys)) != 24 or set(keys) != {(p, d) for p in range(12) for d in (1, -1)}:
    fail("resume-file", f"{len(rows)} rows, {len(set(keys))} distinct")
expected = (["pose", "direction"] + [f"q_joint{j}" for j in range(1, 9)] + [f"tau_joint{j}" for j in range(1, 9)]
            + [f"temperature_joint{j}" for j in range(1, 9)])
if header != expected:
    fail("header", header)
ok("the same command resumes to 24 distinct rows")

code, out, err = run(sim)
if code != 0 or "already holds all 24 rows" not in out:
    fail("complete", f"exit {code}\n{out}\n{err}")
ok("a complete file is left alone")

# Another pose set (--seed) into the same file: refused, the file untouched.
before = open(sim_csv).read()
code, out, err = run(sim[:-2] + ["--seed", "2", "--out", sim_csv])
if code != 2 or "another pose set" not in err or open(sim_csv).read() != before:
    fail("other-seed", f"exit {code}\n{out}\n{err}")
ok("a changed --seed is refused (exit 2)")

code, out, err = run(["calib", "capture", "--urdf", URDF, "--out", os.path.join(WORK, "x.csv")])
if code != 2 or "--port" not in err:
    fail("no-transport", f"exit {code}\n{err}")
code, out, err = run(["calib", "capture", "--urdf", URDF, "--port", "/dev/nonexistent-airec", "--joints",
                      os.path.join(WORK, "none.toml"), "--out", os.path.join(WORK, "x.csv"), "--poses", "2"])
if code != 1 or "nonexistent-airec" not in err:
    fail("no-device", f"exit {code}\n{err}")
ok("no transport (exit 2), no device (exit 1)")

# After the capture: the rest posture, then torque off only when asked; a rest posture past a limit refused.
rest_csv = os.path.join(WORK, "rest.csv")
rest = ["calib", "capture", "--urdf", URDF, "--sim", "leader", "--poses", "2", "--out", rest_csv, "--max-rows", "1"]
code, out, err = run(rest + ["--rest", "0,0,0,-0.5,0,0,0,0", "--torque-off"])
if code != 0 or "moving to the rest posture" not in out or "torque off" not in out:
    fail("rest-torque-off", f"exit {code}\n{out}\n{err}")
code, out, err = run(rest + ["--rest", "0,0,0,0.5,0,0,0,0"])  # joint4's upper limit is 0.1
if code != 2 or "joint4" not in err or "outside its limits" not in err:
    fail("rest-outside", f"exit {code}\n{out}\n{err}")
ok("--rest then --torque-off; a --rest past a limit refused (exit 2)")

# SIGINT after the first row: a clean stop (exit 0), every finished row on disk, how to resume said.
int_csv = os.path.join(WORK, "sigint.csv")
p = subprocess.Popen([AIREC] + sim[:-1] + [int_csv], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
deadline = time.monotonic() + 60
while time.monotonic() < deadline and p.poll() is None:
    if os.path.exists(int_csv) and len(rows_of(int_csv)[1]) >= 1:
        break
    time.sleep(0.005)
p.send_signal(signal.SIGINT)
out, err = p.communicate(timeout=60)
if p.returncode != 0 or "stopped after" not in out or "run the same command again" not in out:
    fail("sigint", f"exit {p.returncode}\n{out}\n{err}")
n = len(rows_of(int_csv)[1])
if not 1 <= n < 24 or f"({n} of 24 in" not in out:
    fail("sigint-rows", f"{n} rows on disk\n{out}")
ok(f"SIGINT stops cleanly with {n} rows on disk")

# The real serial path: the simulated leader's servos on a pseudo-terminal, in real time.
joints = os.path.join(WORK, "leader_joints.toml")
with open(joints, "w") as f:
    f.write('format = "airec-joint-calibration-1"\narm = "left"\nside = "leader"\ncreated_utc = "2026-12-22T00:00:00Z"\n')
    for i in range(9):
        joint = '"gripper"' if i == 8 else str(i)
        f.write(f'\n[[servo]]\nname = "s{i + 1}"\nid = {i + 1}\njoint = {joint}\nzero_ticks = 2048\n'
                f'direction = 1\nmeasured_step_ticks = 1024\n')
servos = subprocess.Popen([AIREC, "sim", "servos", "--pty", "--arm", "leader", "--baud", "4000000",
                           "--return-delay-us", "0"], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
try:
    ready, _, _ = select.select([servos.stdout], [], [], 30)
    if not ready:
        fail("pty", "no pseudo-terminal path from `airec sim servos`")
    pty = servos.stdout.readline().decode().strip()
    port_csv = os.path.join(WORK, "port.csv")
    code, out, err = run(["calib", "capture", "--urdf", URDF, "--port", pty, "--baud", "4000000", "--joints",
                          joints, "--poses", "2", "--speed-rad-s", "2", "--window-s", "0.2", "--out", port_csv],
                         timeout=120)
    if code != 0 or "captured 4 rows (4 of 4" not in out:
        fail("port", f"exit {code}\n{out}\n{err}")
    port_header, port_rows = rows_of(port_csv)
    if port_header != header or len(port_rows) != 4 or {int(r[1]) for r in port_rows} != {1, -1}:
        fail("port-shape", f"{port_header} {port_rows}")
    if not any(abs(float(v)) > 0.05 for r in port_rows for v in r[10:18]):
        fail("port-torques", "no joint carries a load")
    comments = [l for l in open(port_csv) if l.startswith("# transport: serial")]
    if not comments:
        fail("port-provenance", open(port_csv).read()[:400])
    ok("--port over a pseudo-terminal: 4 rows, the --sim file's columns")
finally:
    servos.terminate()
    servos.wait(timeout=10)

print(f"{passed} passed, 0 failed")
