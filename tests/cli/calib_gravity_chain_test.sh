#!/usr/bin/env bash
# The gravity calibration joined end to end, as on the robot but on the simulated leader (its masses off the
# URDF's by seed 1, Coulomb friction in its joints, noise on Present Current): `calib capture` over the servo
# bus, `calib fit` (Ceres), `calib validate` on poses of another seed, `calib neutral`, `calib blob --calib`,
# and the leader firmware booting that blob: its homing error and SHC pull asymmetry with the fitted model
# must beat the URDF's (`sim homing`, the firmware on simulated servos).
set -u
AIREC=$1 MODELS=$2
source "$(dirname "$0")/check_lib.sh"
U="$MODELS/leader_arm.urdf"
check capture 0 'captured 200 rows' -- "$AIREC" calib capture --urdf "$U" --sim leader --perturb-seed 1 --poses 100 --out "$tmp/fit.csv"
check capture-held-out 0 'captured 40 rows' -- "$AIREC" calib capture --urdf "$U" --sim leader --perturb-seed 1 --poses 20 --seed 9 --out "$tmp/held.csv"
check fit 0 '^wrote .*left.toml' -- "$AIREC" calib fit --urdf "$U" --data "$tmp/fit.csv" --out "$tmp/left.toml" --plot "$tmp/left.svg"
"$AIREC" calib fit --urdf "$U" --data "$tmp/fit.csv" --out "$tmp/left.toml" >"$tmp/fit.txt" 2>&1
check fit-report 0 'identified 32 of 48 parameters \(this arm.s kinematics allow 32\)' -- cat "$tmp/fit.txt"
check plot 0 '<svg .*' -- head -c 200 "$tmp/left.svg"
# The fitted model predicts held-out poses to within 15 mN.m rms on every joint (the URDF's: 22-52 mN.m).
check validate 0 'urdf_rms_Nm' -- "$AIREC" calib validate --urdf "$U" --calib "$tmp/left.toml" --data "$tmp/held.csv" --max-rms-Nm 0.015
check validate-strict 1 'FAIL: a joint.s rms error is above --max-rms-Nm 0.0010' -- "$AIREC" calib validate --urdf "$U" --calib "$tmp/left.toml" --data "$tmp/held.csv" --max-rms-Nm 0.001
check neutral 0 'wrote .*left.toml \(\[neutral\]\)' -- "$AIREC" calib neutral --urdf "$U" --calib "$tmp/left.toml" --preferred -0.5,0.15,0.3,-1.2,0.2,-0.4,0.15,0.1
check blob 0 '^wrote .*left.blob: 1676 bytes' -- "$AIREC" calib blob --urdf "$U" --calib "$tmp/left.toml" --feedforward --out "$tmp/left.blob"
check show 0 '^status +ok' -- "$AIREC" calib show "$tmp/left.blob"
cp "$tmp/left.blob" "$tmp/bad.blob"; printf '\x55' | dd of="$tmp/bad.blob" bs=1 seek=300 conv=notrunc status=none
check show-corrupted 2 'CRC mismatch' -- "$AIREC" calib show "$tmp/bad.blob"
# The firmware on the simulated leader, with the URDF's model and the fitted one (feed-forward on, the
# working posture as qn): the "all" row's mean homing error (mrad) and mean asymmetry.
"$AIREC" sim homing --perturb-seed 1 --no-oracle --calib "$tmp/left.toml" --start-pairs 2 >"$tmp/homing.txt" 2>&1
check homing-ran 0 '^all ' -- cat "$tmp/homing.txt"
read -r urdf_err urdf_asym fit_err fit_asym < <(awk -F'|' '/^all /{split($2,a," "); split($3,b," "); print a[1], a[5], b[1], b[5]}' "$tmp/homing.txt")
echo "homing: URDF err ${urdf_err} mrad asym ${urdf_asym}; fitted err ${fit_err} mrad asym ${fit_asym}"
check homing-error-halved 0 'yes' -- awk -v u="$urdf_err" -v f="$fit_err" 'BEGIN{print (f < 0.5*u) ? "yes" : "no: " f " vs " u}'
check homing-asymmetry-halved 0 'yes' -- awk -v u="$urdf_asym" -v f="$fit_asym" 'BEGIN{print (f < 0.5*u) ? "yes" : "no: " f " vs " u}'
finish
