#!/usr/bin/env bash
# `airec sim leader` as a user runs it: it runs, it shows SHC's effect, it refuses bad options.
set -u
AIREC=$1
source "$(dirname "$0")/check_lib.sh"
check compare 0 'across-run joint variance with SHC is [0-9.]+ % of that without' -- "$AIREC" sim leader --runs 2 --seconds 2
check json 0 '"with SHC": \{"variance_rad2": \[' -- "$AIREC" sim leader --runs 2 --seconds 1 --shc on --json
check slow-bus-overruns 0 'overruns' -- "$AIREC" sim leader --runs 2 --seconds 0.5 --shc on --return-delay-us 500
check bad-runs 2 'runs must be 2..50' -- "$AIREC" sim leader --runs 1
check bad-delay 2 'must be even' -- "$AIREC" sim leader --return-delay-us 3
check bad-shc 2 'shc' -- "$AIREC" sim leader --shc maybe
# `airec sim homing`: the URDF model and the oracle, per joint, on a perturbed arm (short runs: the table's
# numbers are tests/hil/homing_hil_test.cpp's business).
check homing 0 'oracle \(exact LSQ fit\)' -- "$AIREC" sim homing --perturb-seed 1 --start-pairs 1 --settle-s 1
check homing-neutral 0 "each model's gravity-neutral posture" -- "$AIREC" sim homing --perturb-seed 2 --start-pairs 1 \
  --settle-s 1 --no-feedforward --model-gravity-neutral --neutral 0,0,0,0,0,0,0,0
"$AIREC" calib blob --urdf "$(dirname "$0")/../../models/leader_arm.urdf" --neutral -0.5,0.15,0.3,-1.2,0.2,-0.4,0.15,0.1 \
  --feedforward --out "$tmp/leader.blob" >/dev/null
check homing-blob 0 '\| blob .*leader.blob' -- "$AIREC" sim homing --perturb-seed 1 --no-oracle --start-pairs 1 --settle-s 1 \
  --calib-blob "$tmp/leader.blob"
check homing-seed-0 2 'perturb-seed must be > 0' -- "$AIREC" sim homing --perturb-seed 0
check homing-bad-neutral 2 'needs 8 angles' -- "$AIREC" sim homing --perturb-seed 1 --neutral 0,0
check homing-bad-blob 2 'cannot open' -- "$AIREC" sim homing --perturb-seed 1 --no-oracle --calib-blob /nonexistent.blob
# The slow bus must show its overruns, not hide them (Sync Read: every servo waits its Return Delay).
out=$("$AIREC" sim leader --runs 2 --seconds 0.5 --shc on --return-delay-us 500 --read sync)
if grep -qE 'max tick [0-9]{4,} us, [1-9][0-9]* overruns' <<<"$out"; then echo "ok   overruns-counted"; passed=$((passed+1))
else echo "FAIL overruns-counted"; echo "$out"; fail=$((fail+1)); fi
finish
