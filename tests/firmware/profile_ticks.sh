#!/usr/bin/env bash
# Where the instructions of a bracketed tick go: runs IMAGE under QEMU with the fcount plugin's profile mode
# between two marker functions and prints the instructions per pass of each function, largest first.
#   usage: profile_ticks.sh IMAGE [BEGIN_SYMBOL END_SYMBOL [pause=SYMBOL|resume=SYMBOL ...]]
#          (default: bench_full_tick_begin/end; the codec + core figure of build_and_run.sh bench is
#          bench_codec_begin bench_codec_end pause=bench_codec_pause resume=bench_tick_begin
#          pause=bench_tick_end resume=bench_codec_resume)
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
image=${1:?usage: profile_ticks.sh IMAGE [BEGIN END]}
begin_sym=${2:-bench_full_tick_begin}
end_sym=${3:-bench_full_tick_end}
shift $(($# < 3 ? $# : 3))
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"${CC:-gcc}" -std=c11 -O2 -Wall -Wextra -Werror -shared -fPIC -o "$work/libfcount.so" "$here/plugin/fcount.c"
begin=$(arm-none-eabi-nm "$image" | awk -v n="$begin_sym" '$3==n{print "0x"$1}')
end=$(arm-none-eabi-nm "$image" | awk -v n="$end_sym" '$3==n{print "0x"$1}')
[ -n "$begin" ] && [ -n "$end" ] || { echo "profile: no $begin_sym/$end_sym in $image" >&2; exit 1; }
extra=""
for arg in "$@"; do
  addr=$(arm-none-eabi-nm "$image" | awk -v n="${arg#*=}" '$3==n{print "0x"$1}')
  [ -n "$addr" ] || { echo "profile: no ${arg#*=} in $image" >&2; exit 1; }
  extra="$extra,${arg%%=*}=$addr"
done
timeout 300 qemu-system-arm -M mps2-an386 -nographic -monitor none -serial none \
  -semihosting-config enable=on,target=native -icount shift=5,align=off,sleep=off \
  -plugin "$work/libfcount.so,begin=$begin,end=$end$extra,profile=1" -d plugin -D "$work/log" -kernel "$image" \
  >"$work/out" 2>&1 || { tail -5 "$work/out"; exit 1; }
passes=$(sed -nE 's/^fcount: .*passes=([0-9]+).*/\1/p' "$work/log")
grep '^fcount:' "$work/log"
arm-none-eabi-nm -n -C --defined-only "$image" | awk '$2 ~ /^[tTwW]$/' >"$work/syms"
# Each address to the function at or below it; sums per function, per pass.
python3 - "$work/syms" "$work/log" "$passes" <<'PY'
import bisect, sys
syms = []
for line in open(sys.argv[1]):
    parts = line.split(maxsplit=2)
    if len(parts) == 3: syms.append((int(parts[0], 16), parts[2].strip()))
addrs = [a for a, _ in syms]
total = {}
for line in open(sys.argv[2]):
    if not line.startswith("fcount-pc:"): continue
    _, pc, n = line.split()
    i = bisect.bisect_right(addrs, int(pc, 16)) - 1
    name = syms[i][1] if i >= 0 else "?"
    total[name] = total.get(name, 0) + int(n)
passes = int(sys.argv[3])
for name, n in sorted(total.items(), key=lambda kv: -kv[1])[:40]:
    print(f"{n / passes:8.0f}  {name[:150]}")
PY
