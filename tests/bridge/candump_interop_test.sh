#!/bin/bash
# The bridge's candump logs, read by independent tools: python-can (every field of every frame) and can-utils'
# log2asc (every line accepted and converted). Usage: candump_interop_test.sh WRITER PYTHON3 SCRIPT_DIR
set -u
writer=$1 python=$2 dir=$3
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail=0
"$writer" "$tmp/bridge.log" "$tmp/expected.txt" || { echo "FAIL: the writer tool failed"; exit 1; }
frames=$(wc -l <"$tmp/expected.txt")
fd_frames=$(awk '$5 == 1' "$tmp/expected.txt" | wc -l)
echo "--- the log"; cat "$tmp/bridge.log"

echo "--- python-can ($python)"
"$python" "$dir/read_candump_with_python_can.py" "$tmp/bridge.log" "$tmp/expected.txt" || fail=1

echo "--- log2asc"
if ! command -v log2asc >/dev/null; then
  echo "FAIL: log2asc missing (Debian: apt-get install can-utils)"; exit 1
fi
log2asc -I "$tmp/bridge.log" -O "$tmp/bridge.asc" can0 slcan1 || { echo "FAIL: log2asc exit $?"; fail=1; }
cat "$tmp/bridge.asc"
# log2asc silently skips lines it cannot parse: count what it converted.
converted=$(grep -cE ' (Rx|Tx) |ErrorFrame' "$tmp/bridge.asc")
converted_fd=$(grep -c 'CANFD' "$tmp/bridge.asc")
[ "$converted" = "$frames" ] || { echo "FAIL: log2asc converted $converted of $frames frames"; fail=1; }
[ "$converted_fd" = "$fd_frames" ] || { echo "FAIL: log2asc saw $converted_fd CAN FD frames, wrote $fd_frames"; fail=1; }
grep -q '1ABCDEF5x' "$tmp/bridge.asc" || { echo "FAIL: log2asc lost the extended id 1ABCDEF5"; fail=1; }
[ $fail = 0 ] && echo "ok: log2asc converted all $frames frames ($fd_frames CAN FD)"
exit $fail
