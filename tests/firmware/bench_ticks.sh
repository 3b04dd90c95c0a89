#!/usr/bin/env bash
# For `make bench`: builds the firmware images if needed and prints, on the emulated Cortex-M4F, counted by a
# QEMU TCG plugin (not cycles), the instructions of one control tick's LeaderCore<float>::step, of one tick's
# codec + core (Fast Sync Read decode, core step, Sync Write encode) and of one whole tick (also validation and the
# host-link encode; docs/firmware.md "Instructions per tick"):
#   instructions per tick: N (target ≤ 5000)
#   instructions per tick, codec + SHC + gravity: N (target ≤ 5000: ...)
#   instructions per whole tick: N (target ≤ 5000: ...)
#     ... the rest of the whole tick (outside codec + core), over N ticks: min, mean, max
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
"$here/build_and_run.sh" build >/dev/null
exec "$here/build_and_run.sh" bench
