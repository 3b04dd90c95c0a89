#!/usr/bin/env bash
# Records a small dataset with the real recorder and reads it with h5py as ACT's loader does.
# Usage: act_loader_test.sh RECORD_TEST_EPISODES PYTHON3
set -eu
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
"$1" "$tmp/ds" 3 30 0 0 48 64 >/dev/null
"$2" "$(dirname "$0")/act_loader_check.py" "$tmp/ds" 3 30
