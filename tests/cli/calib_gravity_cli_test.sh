#!/usr/bin/env bash
# `airec calib fit|validate` on bad input, as a user meets it: a NaN, a missing or unknown column, a current
# column without a torque constant, data that cannot identify the arm -> file, line and column or the parameters
# named, exit 2, and no calibration written. (The whole chain, capture to firmware blob, is calib_gravity_chain.)
set -u
AIREC=$1 MODELS=$2
source "$(dirname "$0")/check_lib.sh"
U="$MODELS/leader_arm.urdf"
head='pose,direction,q_joint1,q_joint2,q_joint3,q_joint4,q_joint5,q_joint6,q_joint7,q_joint8,tau_joint1,tau_joint2,tau_joint3,tau_joint4,tau_joint5,tau_joint6,tau_joint7,tau_joint8'
row() { echo "$1,$2,0.1,0.2,0.3,-0.4,0.5,0.6,0.7,0.8,0.01,0.2,0.1,-0.1,0.01,0.02,0.01,0.001"; }
{ echo "$head"; row 0 1; row 0 -1; } >"$tmp/two.csv"
check degenerate 2 'identify .* of the .* parameter combinations.*not identified: ' -- "$AIREC" calib fit --urdf "$U" --data "$tmp/two.csv" --out "$tmp/c.toml"
check degenerate-no-file 0 'absent' -- bash -c "[ ! -e '$tmp/c.toml' ] && echo absent"
{ echo "$head"; row 0 1; echo "1,1,0.1,nan,0.3,-0.4,0.5,0.6,0.7,0.8,0.01,0.2,0.1,-0.1,0.01,0.02,0.01,0.001"; } >"$tmp/nan.csv"
check nan 2 'nan.csv:3:4: .nan. is not a finite number' -- "$AIREC" calib fit --urdf "$U" --data "$tmp/nan.csv" --out "$tmp/c.toml"
{ echo "${head/,tau_joint8/}"; } >"$tmp/missing.csv"
check missing-column 2 'missing.csv:1: the header has no column tau_joint8' -- "$AIREC" calib fit --urdf "$U" --data "$tmp/missing.csv" --out "$tmp/c.toml"
{ echo "$head,tau_joint9"; } >"$tmp/unknown.csv"
check unknown-column 2 "unknown.csv:1:19: column 'tau_joint9' names no joint of the arm" -- "$AIREC" calib fit --urdf "$U" --data "$tmp/unknown.csv" --out "$tmp/c.toml"
{ echo "${head//tau_/current_}"; row 0 1; row 0 -1; } >"$tmp/current.csv"
check current-needs-constant 2 'current_joint1.* is a current in A: give each joint.s torque constant' -- "$AIREC" calib fit --urdf "$U" --data "$tmp/current.csv" --out "$tmp/c.toml"
check current-with-constant 2 'identify' -- "$AIREC" calib fit --urdf "$U" --data "$tmp/current.csv" --torque-constant-Nm-per-A 1.2 --out "$tmp/c.toml"
{ echo "$head"; row 0 1; row 1 2; } >"$tmp/dir.csv"
check direction 2 'dir.csv:3:2: direction .2. is not \+1 or -1' -- "$AIREC" calib fit --urdf "$U" --data "$tmp/dir.csv" --out "$tmp/c.toml"
{ echo "$head"; row 0 1; row 0 1; } >"$tmp/dup.csv"
check duplicate 2 'dup.csv:3:1: pose 0 direction 1 again \(first on line 2\)' -- "$AIREC" calib fit --urdf "$U" --data "$tmp/dup.csv" --out "$tmp/c.toml"
check no-file 2 'no-such.csv: cannot open' -- "$AIREC" calib fit --urdf "$U" --data "$tmp/no-such.csv" --out "$tmp/c.toml"
check validate-no-calib 2 'no-such.toml' -- "$AIREC" calib validate --urdf "$U" --calib "$tmp/no-such.toml" --data "$tmp/two.csv"
check prior-range 2 "prior-fraction 20 is outside 0.01..10" -- "$AIREC" calib fit --urdf "$U" --data "$tmp/two.csv" --out "$tmp/c.toml" --prior-fraction 20
finish
