#!/usr/bin/env bash
# The gravity calibration file as the commands that read it take it (docs/calibration.md, "Gravity calibration
# file"): model gravity --calib prints the calibrated tau_g, calib neutral writes [neutral], calib blob --calib
# takes gravity, neutral posture and SHC limits from it, sim teleop and bridge --calib take it per leader; each
# refuses a calibration made for another URDF, or a bad file with file:line, exit 2.
set -u
AIREC=$1 MODELS=$2 SAMPLES=$3 CONFIG=$4
source "$(dirname "$0")/check_lib.sh"
LEFT="$MODELS/leader_arm.urdf" RIGHT="$MODELS/leader_arm_right.urdf"
# The sample (the left leader's URDF values, with a [neutral]); link 3 three times heavier (its mass, not its first moment); one without [neutral].
cp "$SAMPLES/gravity_calibration.toml" "$tmp/c.toml"
sed 's/^mass_kg = 0.132 /mass_kg = 0.396 /' "$tmp/c.toml" >"$tmp/heavy.toml"
sed '/^# Written by `airec calib neutral`/,$d' "$tmp/c.toml" >"$tmp/bare.toml"
sed 's/^robot = "airec_leader_arm"/robot = "another_arm"/' "$tmp/c.toml" >"$tmp/other.toml"
sed '0,/^mass_kg = /s/^mass_kg = .*/mass_kg = nan/' "$tmp/c.toml" >"$tmp/nan.toml"
Q=0,0.5,0,-1.2,0,0,0,0

# model gravity
check gravity-calibrated 0 '^# tau_g from the calibrated model in .*heavy.toml' -- "$AIREC" model gravity --urdf "$LEFT" --calib "$tmp/heavy.toml" --q $Q
check gravity-nominal 0 "^# tau_g from the URDF's nominal masses" -- "$AIREC" model gravity --urdf "$LEFT" --q $Q
check gravity-json 0 '"model": "calibrated: ' -- "$AIREC" model gravity --urdf "$LEFT" --calib "$tmp/heavy.toml" --q $Q --json
nominal=$("$AIREC" model gravity --urdf "$LEFT" --q $Q | awk '$1=="joint2"{print $2}')
same=$("$AIREC" model gravity --urdf "$LEFT" --calib "$tmp/c.toml" --q $Q | awk '$1=="joint2"{print $2}')
heavy=$("$AIREC" model gravity --urdf "$LEFT" --calib "$tmp/heavy.toml" --q $Q | awk '$1=="joint2"{print $2}')
if [ "$nominal" = "$same" ] && awk -v n="$nominal" -v h="$heavy" 'BEGIN{exit !((h-n)*(h-n) > 1e-4)}'; then
  echo "ok   gravity-uses-the-file ($nominal, URDF values $same, link 3 heavier $heavy N.m)"; passed=$((passed+1))
else echo "FAIL gravity-uses-the-file: nominal $nominal, same $same, heavy $heavy"; fail=$((fail+1)); fi
check gravity-other-urdf 2 'this calibration is for robot "airec_leader_arm", the URDF is robot "airec_leader_arm_right"' -- "$AIREC" model gravity --urdf "$RIGHT" --calib "$tmp/c.toml" --q $Q
check gravity-bad-file 2 'nan.toml:[0-9]+: link\[0\]\.mass_kg: must be finite' -- "$AIREC" model gravity --urdf "$LEFT" --calib "$tmp/nan.toml" --q $Q

# calib neutral
cp "$tmp/bare.toml" "$tmp/n.toml"
check neutral-writes 0 '^wrote .*n2.toml \(\[neutral\]\)' -- "$AIREC" calib neutral --urdf "$LEFT" --calib "$tmp/n.toml" --out "$tmp/n2.toml"
check neutral-table 0 '^q8 +joint8 ' -- "$AIREC" calib neutral --urdf "$LEFT" --calib "$tmp/n.toml" --out "$tmp/n3.toml"
if grep -q '^\[neutral\]' "$tmp/n2.toml" && ! grep -q '^\[neutral\]' "$tmp/n.toml"; then
  echo "ok   neutral-out-leaves-the-input"; passed=$((passed+1))
else echo "FAIL neutral-out-leaves-the-input"; fail=$((fail+1)); fi
check neutral-in-place 0 "wrote $tmp/n.toml" -- "$AIREC" calib neutral --urdf "$LEFT" --calib "$tmp/n.toml" --preferred=-0.5,0.15,0.3,-1.2,0.2,-0.4,0.15,0.1
check neutral-in-place-has-it 0 '^preferred_rad = \[-0.5, 0.15, 0.3, -1.2' -- cat "$tmp/n.toml"
check neutral-bad-count 2 'preferred posture has 3 value\(s\) but the arm has 8 joints' -- "$AIREC" calib neutral --urdf "$LEFT" --calib "$tmp/bare.toml" --preferred 0,0,0
check neutral-bad-value 2 "value 2 of --preferred \('x'\) is not a finite number" -- "$AIREC" calib neutral --urdf "$LEFT" --calib "$tmp/bare.toml" --preferred 0,x,0,0,0,0,0,0
check neutral-bad-lambda 2 'lambda must be finite and >= 0' -- "$AIREC" calib neutral --urdf "$LEFT" --calib "$tmp/bare.toml" --lambda -1
check neutral-other-urdf 2 'this calibration is for robot' -- "$AIREC" calib neutral --urdf "$RIGHT" --calib "$tmp/bare.toml"

# calib blob --calib
check blob-calib 0 'neutral posture and SHC limits from its \[neutral\]' -- "$AIREC" calib blob --urdf "$LEFT" --calib "$tmp/heavy.toml" --serial 3 --out "$tmp/h.blob"
check blob-calib-mass 0 '^q3 .* 0\.1320 +0\.3960 ' -- "$AIREC" calib show "$tmp/h.blob"
q8=$(sed -n 's/^q_rad = \[.*, \([-0-9.e]*\)\].*/\1/p' "$tmp/c.toml")
check blob-calib-neutral 0 "^q8 +joint8 .* $(printf '%+.4f' "$q8") " -- "$AIREC" calib show "$tmp/h.blob"
"$AIREC" calib blob --urdf "$LEFT" --calib "$tmp/heavy.toml" --neutral 0,0,0,0,0,0,0,0 --out "$tmp/g.blob" >/dev/null 2>&1
check blob-given-neutral 0 '^q8 +joint8 .* \+0\.0000 .* 0\.2050 ' -- "$AIREC" calib show "$tmp/g.blob"
check blob-no-neutral 2 'has no \[neutral\]: run `airec calib neutral` on it, or give --neutral' -- "$AIREC" calib blob --urdf "$LEFT" --calib "$tmp/bare.toml" --out "$tmp/x.blob"
check blob-other-urdf 2 'this calibration is for robot' -- "$AIREC" calib blob --urdf "$RIGHT" --calib "$tmp/c.toml" --out "$tmp/x.blob"
check blob-needs-neutral 2 '--neutral is required \(or --calib' -- "$AIREC" calib blob --urdf "$LEFT" --out "$tmp/x.blob"

# sim teleop --calib, bridge --calib
check teleop-calib 0 'tracking' -- "$AIREC" sim teleop --calib "$tmp/heavy.toml" --episodes 1 --episode-steps 20
check teleop-other 2 'fits neither leader' -- "$AIREC" sim teleop --calib "$tmp/other.toml" --episodes 1
check teleop-twice 2 'are both for the left leader' -- "$AIREC" sim teleop --calib "$tmp/c.toml" --calib "$tmp/heavy.toml"
check bridge-other 2 'fits neither leader' -- "$AIREC" bridge --config "$CONFIG/bridge.toml" --calib "$tmp/other.toml" --duration 0.1
check bridge-no-neutral 2 "leader's calibration has no \[neutral\]" -- "$AIREC" bridge --config "$CONFIG/bridge.toml" --calib "$tmp/bare.toml" --duration 0.1
finish
