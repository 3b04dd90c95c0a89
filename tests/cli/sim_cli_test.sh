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
# The slow bus must show its overruns, not hide them (Sync Read: every servo waits its Return Delay).
out=$("$AIREC" sim leader --runs 2 --seconds 0.5 --shc on --return-delay-us 500 --read sync)
if grep -qE 'max tick [0-9]{4,} us, [1-9][0-9]* overruns' <<<"$out"; then echo "ok   overruns-counted"; passed=$((passed+1))
else echo "FAIL overruns-counted"; echo "$out"; fail=$((fail+1)); fi
finish
