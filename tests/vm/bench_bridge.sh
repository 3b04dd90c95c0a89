#!/bin/bash
# `make bench`'s VM figures: one boot of tests/vm/scripts/bridge_bench.sh (the bridge against cangw on the same
# traffic, and the full CAN FD bus rate), its figures printed, and the targets judged: p50 ratio <= 3 and
# lost = 0 at full rate. Exit 1 when a target is missed or the boot failed. Usage: bench_bridge.sh BUILD_DIR
set -uo pipefail
build=${1:?usage: bench_bridge.sh BUILD_DIR}
here=$(cd "$(dirname "$0")" && pwd)
bash "$here/fetch_kernel.sh" "$build/vm-kernel" >/dev/null || { echo "bench_bridge: no VM kernel" >&2; exit 1; }
out=$(bash "$here/run_in_vm.sh" --kernel-dir "$build/vm-kernel" --work-dir "$build/tests/vm/bench_bridge" \
  --script "$here/scripts/bridge_bench.sh" --binary "$build/tests/vm/vm_exit" --binary "$build/host/airec" \
  --binary "$build/tests/vm/bridge_probe" --file "$here/bridge_vm.toml" --timeout 150 2>&1)
rc=$?
echo "$out" | grep -E 'bridge_probe:|bridge_vs_cangw:|bridge_full_rate:|run_in_vm: (PASS|FAIL)' | sed 's/^ *vm| //'
[ $rc -eq 0 ] || { echo "bench_bridge: the boot failed" >&2; exit 1; }
status=0
ratio=$(echo "$out" | grep 'bridge_vs_cangw: cangw' | head -n 1 | sed -n 's/.* p50_ratio=\([^ ]*\).*/\1/p')
awk -v r="$ratio" 'BEGIN { exit !(r + 0 <= 3) }' || { echo "bench_bridge: p50 ratio $ratio > 3 (target missed)"; status=1; }
lost=$(echo "$out" | grep 'bridge_full_rate: states' | head -n 1 | sed -n 's/.* lost=\([0-9]*\).*/\1/p')
[ "${lost:-x}" = 0 ] || { echo "bench_bridge: full CAN FD rate: lost=$lost (target 0)"; status=1; }
exit $status
