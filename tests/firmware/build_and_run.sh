#!/usr/bin/env bash
# The firmware proofs, one step per subcommand (tests/firmware/CMakeLists.txt runs each as a ctest test):
#
#   build               configure + build the firmware-m4 preset (build/firmware-m4)
#   heap-guard          prove the guards bite: the canary that allocates must fail to link, and the symbol scan
#                       must flag the canary linked without the guard
#   symbols             scan the image: no heap, no exception support, no RTTI
#   size                flash and RAM of the image against the budget (64 KiB / 16 KiB)
#   stack [TOOL]        worst-case stack from -fstack-usage / -fcallgraph-info along the call graph (budget 4 KiB)
#   run                 run the self-checking image in qemu-system-arm -M mps2-an386: exit 0 and the PASS marker
#   failure-paths       the board's watchdog expiry, hard-fault handler and MPU stack guard end a run with
#                       their exit codes
#   bench               instructions per control tick, QEMU TCG plugin: the core step (self-test image), the
#                       codec + core of one tick and the whole tick with the host-link encode (tick-bench image)
#   all                 every step above, in order
#
# Environment: AIREC_FW_JOBS (build parallelism, default 2), QEMU_TIMEOUT_S (default 120), AIREC_FW_IMAGE (the
# image that symbols, size and stack check; default the self-test image; closed_loop.sh passes its own).
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
src=$(cd "$here/../.." && pwd)
build=$src/build/firmware-m4
image=${AIREC_FW_IMAGE:-$build/firmware/airec_leader_selftest.elf}
ci_dir=$(dirname "$image")/CMakeFiles/$(basename "$image" .elf).dir
jobs=${AIREC_FW_JOBS:-2}
qemu_timeout=${QEMU_TIMEOUT_S:-120}

# Budgets (2026-12-12): the STM32G474 has 512 KiB flash / 128 KiB RAM; these leave room for the calibration
# blob, the Dynamixel codec and the host link. The linker script's regions are the same numbers.
flash_budget=65536
ram_budget=16384
stack_budget=4096
ticks_instruction_budget=5000

# The emulator command of docs/firmware.md with -icount added. shift=5: virtual time advances 2^5 ns per instruction
# (31.25 M instructions/s, near the AN386's 25 MHz at about one instruction per cycle), so timing figures are
# deterministic and independent of the host's load; sleep=off: WFI jumps to the next timer deadline, so the
# 7 s of simulated control run in well under a second.
qemu_cmd=(qemu-system-arm -M mps2-an386 -nographic -monitor none -serial none
          -semihosting-config enable=on,target=native -icount shift=5,align=off,sleep=off)

need() {
  local missing=()
  for tool in "$@"; do command -v "$tool" >/dev/null 2>&1 || missing+=("$tool"); done
  if [ ${#missing[@]} -gt 0 ]; then
    echo "firmware: missing ${missing[*]}; run scripts/install-deps.sh (gcc-arm-none-eabi," \
         "libnewlib-arm-none-eabi, libstdc++-arm-none-eabi-newlib, qemu-system-arm)" >&2
    exit 1
  fi
}

# The usable stack: __stack_end__ - __stack_start__ (the .stack section also holds the 32-byte MPU guard).
stack_reserve_bytes() {
  local start end
  start=$(arm-none-eabi-nm "$image" | awk '$3=="__stack_start__"{print $1}')
  end=$(arm-none-eabi-nm "$image" | awk '$3=="__stack_end__"{print $1}')
  echo $((16#$end - 16#$start))
}

need_image() {
  [ -f "$image" ] || { echo "firmware: no image at $image; run '$0 build' first" >&2; exit 1; }
}

step_build() {
  need cmake ninja arm-none-eabi-g++ arm-none-eabi-size
  cd "$src"
  cmake --preset firmware-m4 >/dev/null
  cmake --build --preset firmware-m4 -j "$jobs"
  need_image
  echo "BUILD OK $image"
}

step_heap_guard() {
  need cmake arm-none-eabi-nm
  need_image
  local log status=0
  log=$(mktemp)
  # 1. With the firmware's link flags, every allocator call is an undefined __wrap_ symbol.
  if cmake --build "$build" --target airec_fw_heap_canary >"$log" 2>&1; then
    echo "FAIL: the allocating canary linked despite --wrap"; status=1
  else
    for sym in __wrap_malloc __wrap_free __wrap__Znwj __wrap__ZdlPvj; do
      if grep -q "undefined reference to \`$sym'" "$log"; then
        echo "ok: link refused, undefined reference to $sym"
      else
        echo "FAIL: the canary's link failure does not name $sym:"; tail -20 "$log"; status=1
      fi
    done
  fi
  # 2. Without the guard it links, and the symbol scan must catch every kind of forbidden symbol.
  if ! cmake --build "$build" --target airec_fw_heap_canary_unguarded >"$log" 2>&1; then
    echo "FAIL: the unguarded canary did not link:"; tail -20 "$log"; status=1
  elif "$here/check_symbols.sh" "$build/firmware/airec_fw_heap_canary_unguarded.elf" >"$log" 2>&1; then
    echo "FAIL: the symbol scan passed an image with malloc, new, throw and typeinfo"; status=1
  else
    for sym in malloc _sbrk _Znwj __cxa_throw _ZTI4Base; do
      if grep -q "^  $sym " "$log"; then echo "ok: scan flags $sym"; else echo "FAIL: scan missed $sym"; status=1; fi
    done
  fi
  rm -f "$log"
  [ $status -eq 0 ] && echo "HEAP GUARD OK" || echo "HEAP GUARD FAIL"
  return $status
}

step_symbols() {
  need arm-none-eabi-nm
  need_image
  "$here/check_symbols.sh" "$image"
}

step_size() {
  need arm-none-eabi-size
  need_image
  # Per section (sysv format): what sits below the RAM base is flash; what sits in RAM is RAM, and .data is
  # both (its initial values are copied from flash at reset). The NOLOAD stack reserve counts as RAM.
  local table flash ram stack
  table=$(arm-none-eabi-size -A "$image" | awk '$1 ~ /^\./ && $2 > 0 && $1 !~ /^\.(debug|comment|ARM\.attributes)/')
  awk '{printf "  %-12s %6d bytes at 0x%08x\n", $1, $2, $3}' <<<"$table"
  flash=$(awk '$3 < 536870912 || $1 == ".data" {s += $2} END {print s + 0}' <<<"$table")
  # RAM as the linker counts it: from the start of RAM to the end of its last section (alignment gaps included).
  ram=$(awk '$3 >= 536870912 && $3 + $2 > e {e = $3 + $2} END {print (e ? e - 536870912 : 0)}' <<<"$table")
  stack=$(stack_reserve_bytes)
  printf 'flash: %d bytes of %d (%d %%)\n' "$flash" "$flash_budget" $((100 * flash / flash_budget))
  printf 'RAM:   %d bytes of %d (%d %%), of which %d are the stack (and 32 its MPU guard)\n' \
    "$ram" "$ram_budget" $((100 * ram / ram_budget)) "$stack"
  if [ "$flash" -le "$flash_budget" ] && [ "$ram" -le "$ram_budget" ]; then echo "SIZE OK"; else echo "SIZE FAIL"; return 1; fi
}

step_stack() {
  need arm-none-eabi-objdump
  need_image
  local tool=${1:-}
  if [ -z "$tool" ]; then
    tool=$build/host-tools/airec_fw_stack_report
    mkdir -p "$(dirname "$tool")"
    "${CXX:-g++}" -std=c++20 -O2 -Wall -Wextra -Werror -o "$tool" "$here/tools/stack_report.cpp"
  fi
  local reserve
  reserve=$(stack_reserve_bytes)
  "$tool" --elf "$image" --ci-dir "$ci_dir" --objdump arm-none-eabi-objdump --budget "$stack_budget" \
    --reserve "$reserve" --function 4tickEv
}

step_run() {
  need qemu-system-arm timeout
  need_image
  local log rc=0
  log=$(mktemp)
  timeout "$qemu_timeout" "${qemu_cmd[@]}" -kernel "$image" >"$log" 2>&1 || rc=$?
  cat "$log"
  local status=0
  [ $rc -eq 0 ] || { echo "RUN FAIL: qemu exit status $rc (124: timeout, 3: watchdog, 98: hard fault)"; status=1; }
  grep -q '^AIREC FIRMWARE SELFTEST PASS$' "$log" || { echo "RUN FAIL: no PASS marker"; status=1; }
  ! grep -q '^FAIL ' "$log" || { echo "RUN FAIL: a check failed"; status=1; }
  # Under -icount the loop's timing is deterministic: no tick may overrun or miss its deadline.
  if grep '^INFO loop' "$log" | grep -qv 'overruns=0 missed=0'; then echo "RUN FAIL: overrun or missed deadline"; status=1; fi
  # And on instruction time each SysTick wait ends at exactly the next tick: ten waits, ten ticks, none
  # between them (the image itself also runs on QEMU's host-clock time, which under load delivers missed
  # ticks late and back to back, so it checks only that every wait ended at a tick; selftest_main.cpp).
  grep -q '^INFO SysTick: 10 waits, 10 ticks counted, 0 between waits, at most 1 in one wait$' "$log" ||
    { echo "RUN FAIL: on -icount time the SysTick waits did not see exactly one tick each"; status=1; }
  rm -f "$log"
  [ $status -eq 0 ] && echo "RUN OK (qemu exit 0, PASS marker)"
  return $status
}

step_failure_paths() {
  need qemu-system-arm timeout
  local status=0 kind code marker log rc
  for kind in watchdog hardfault stackguard; do
    case $kind in
      watchdog) code=3; marker='WATCHDOG EXPIRED' ;;
      hardfault) code=98; marker='HARD FAULT: .* cfsr=0x02000000' ;;   # UFSR DIVBYZERO
      stackguard) code=98; marker='HARD FAULT: stack overflow' ;;
    esac
    log=$(mktemp)
    rc=0
    timeout "$qemu_timeout" "${qemu_cmd[@]}" -kernel "$build/firmware/airec_fw_${kind}_canary.elf" >"$log" 2>&1 || rc=$?
    cat "$log"
    if [ $rc -eq $code ] && grep -q "^$marker" "$log"; then
      echo "ok: $kind canary ended with exit $rc and '$marker'"
    else
      echo "FAIL: $kind canary: exit $rc (want $code), or no line starting '$marker'"
      status=1
    fi
    rm -f "$log"
  done
  [ $status -eq 0 ] && echo "FAILURE PATHS OK" || echo "FAILURE PATHS FAIL"
  return $status
}

# Instructions between two marker functions of an image, over every pass: prints "passes min mean max". The
# image must also pass its own checks (exit 0 and its marker line).
# count_between IMAGE BEGIN END PASS_MARKER PLUGIN [pause=SYMBOL|resume=SYMBOL ...]
count_between() {
  local img=$1 begin_sym=$2 end_sym=$3 marker=$4 plugin=$5
  shift 5
  local begin end log out rc=0 line extra="" arg addr
  begin=$(arm-none-eabi-nm "$img" | awk -v n="$begin_sym" '$3==n{print "0x"$1}')
  end=$(arm-none-eabi-nm "$img" | awk -v n="$end_sym" '$3==n{print "0x"$1}')
  [ -n "$begin" ] && [ -n "$end" ] || { echo "BENCH FAIL: no $begin_sym/$end_sym in $img" >&2; return 1; }
  for arg in "$@"; do  # pause=/resume= markers by symbol, to the plugin by address
    addr=$(arm-none-eabi-nm "$img" | awk -v n="${arg#*=}" '$3==n{print "0x"$1}')
    [ -n "$addr" ] || { echo "BENCH FAIL: no ${arg#*=} in $img" >&2; return 1; }
    extra="$extra,${arg%%=*}=$addr"
  done
  log=$(mktemp)
  out=$(mktemp)
  timeout "$qemu_timeout" "${qemu_cmd[@]}" -plugin "$plugin,begin=$begin,end=$end$extra" -d plugin -D "$log" \
    -kernel "$img" >"$out" 2>&1 || rc=$?
  line=$(grep '^fcount:' "$log" || true)
  rm -f "$log"
  if [ $rc -ne 0 ] || [ -z "$line" ] || ! grep -q "^$marker\$" "$out"; then
    echo "BENCH FAIL: $(basename "$img"): qemu exit $rc, plugin said: ${line:-nothing}" >&2; tail -5 "$out" >&2
    rm -f "$out"; return 1
  fi
  rm -f "$out"
  sed -E 's/.*passes=([0-9]+) min=([0-9]+) mean=([0-9]+) max=([0-9]+).*/\1 \2 \3 \4/' <<<"$line"
}

# Three figures (docs/firmware.md, "Instructions per tick"):
#  - the core step alone, LeaderCore<float>::step, in the self-test image (the figure since the first
#    firmware; held to the issue's 5000);
#  - the issue's "codec + SHC + gravity" of one tick in the tick-bench image: the Fast Sync Read decode of the
#    nine servos' combined reply (with the conversion to rad; the leader's read since 2026-12-12), the core step and the Sync Write encode, between bench_codec_begin
#    and bench_codec_end without the validation and the current checks between them (the plugin's pause= and
#    resume= markers). Met since 2026-12-12 (max 4888), so held to the issue's 5000 like the core step;
#  - the whole tick in the tick-bench image: the above plus validation, stage watchdog, loop accounting,
#    clock reads and the LeaderState encode, against the same 5000 target (issue 10, item 8). Met since
#    2026-12-21 (max 4975 after docs/firmware.md items 27-36; 5556 after items 19-26, 6259 before them, 7041
#    before the encode lost its roundf calls and memsets), so held to the issue's 5000 like the other two
#    (until then a regression ceiling, 6,100). Counts are exact under -icount (two runs give the same
#    figures): the 25 instructions below the target are for code, not for noise, and a change that adds
#    work to this tick (the CAN receive calls in HostLink::after_tick, the boot path) must pay for itself;
#  - the rest of the whole tick, the part outside codec + core (validation, current checks, stage watchdog,
#    loop accounting, clock reads, the host link's LeaderState encode): the whole-tick bracket with the codec
#    and core pieces paused, so that each stage's share is printed, not inferred.
whole_tick_ceiling=$ticks_instruction_budget
codec_core_ceiling=$ticks_instruction_budget
step_bench() {
  need qemu-system-arm arm-none-eabi-nm timeout "${CC:-gcc}"
  need_image
  local bench_image=$build/firmware/airec_leader_tick_bench.elf
  [ -f "$bench_image" ] || { echo "firmware: no image at $bench_image; run '$0 build' first" >&2; exit 1; }
  local plugin=$build/plugin/libfcount.so
  mkdir -p "$(dirname "$plugin")"
  "${CC:-gcc}" -std=c11 -O2 -Wall -Wextra -Werror -shared -fPIC -o "$plugin" "$here/plugin/fcount.c"
  local core full core_in_bench codec
  core=$(count_between "$image" bench_tick_begin bench_tick_end "AIREC FIRMWARE SELFTEST PASS" "$plugin") || return 1
  full=$(count_between "$bench_image" bench_full_tick_begin bench_full_tick_end "AIREC TICK BENCH PASS" "$plugin") ||
    return 1
  core_in_bench=$(count_between "$bench_image" bench_tick_begin bench_tick_end "AIREC TICK BENCH PASS" "$plugin") ||
    return 1
  codec=$(count_between "$bench_image" bench_codec_begin bench_codec_end "AIREC TICK BENCH PASS" "$plugin" \
            pause=bench_codec_pause resume=bench_tick_begin pause=bench_tick_end resume=bench_codec_resume) ||
    return 1
  local rest
  rest=$(count_between "$bench_image" bench_full_tick_begin bench_full_tick_end "AIREC TICK BENCH PASS" "$plugin" \
           pause=bench_codec_begin resume=bench_codec_pause pause=bench_tick_begin resume=bench_tick_end \
           pause=bench_codec_resume resume=bench_codec_end) || return 1
  local passes min mean max fpasses fmin fmean fmax bpasses bmin bmean bmax cpasses cmin cmean cmax
  local rpasses rmin rmean rmax
  read -r passes min mean max <<<"$core"
  read -r fpasses fmin fmean fmax <<<"$full"
  read -r bpasses bmin bmean bmax <<<"$core_in_bench"
  read -r cpasses cmin cmean cmax <<<"$codec"
  read -r rpasses rmin rmean rmax <<<"$rest"
  echo "instructions per tick: $max (target ≤ $ticks_instruction_budget)"
  echo "  one LeaderCore<float>::step (gravity + SHC + Goal Current, 8 joints) over $passes ticks of the self-test:" \
       "min $min, mean $mean, max $max"
  local verdict="target NOT met"
  [ "$cmax" -le "$ticks_instruction_budget" ] && verdict="target met"
  echo "instructions per tick, codec + SHC + gravity: $cmax (target ≤ $ticks_instruction_budget: $verdict;" \
       "regression ceiling $codec_core_ceiling)"
  echo "  Fast Sync Read decode of 9 servos + core step + Sync Write encode of one tick, over $cpasses ticks of the" \
       "tick bench: min $cmin, mean $cmean, max $cmax"
  verdict="target NOT met"
  [ "$fmax" -le "$ticks_instruction_budget" ] && verdict="target met"
  echo "instructions per whole tick: $fmax (target ≤ $ticks_instruction_budget: $verdict; regression ceiling" \
       "$whole_tick_ceiling)"
  echo "  Fast Sync Read decode of 9 servos + validation + core step + Sync Write encode + LeaderState encode, over" \
       "$fpasses ticks of the tick bench: min $fmin, mean $fmean, max $fmax; of which the core step min $bmin," \
       "mean $bmean, max $bmax"
  echo "  the rest of the whole tick (validation, current checks, watchdog, loop accounting, clock reads," \
       "LeaderState encode), over $rpasses ticks: min $rmin, mean $rmean, max $rmax"
  echo "  instructions counted by a QEMU TCG plugin, not cycles"
  if [ "$passes" -gt 0 ] && [ "$max" -le "$ticks_instruction_budget" ] && [ "$fpasses" -gt 0 ] &&
     [ "$fmax" -le "$whole_tick_ceiling" ] && [ "$bpasses" -eq "$fpasses" ] && [ "$cpasses" -eq "$fpasses" ] && [ "$rpasses" -eq "$fpasses" ] &&
     [ "$cmax" -le "$codec_core_ceiling" ]; then
    echo "BENCH OK"
  else
    echo "BENCH FAIL"; return 1
  fi
}

case "${1:-}" in
  build) step_build ;;
  heap-guard) step_heap_guard ;;
  symbols) step_symbols ;;
  size) step_size ;;
  stack) step_stack "${2:-}" ;;
  run) step_run ;;
  failure-paths) step_failure_paths ;;
  bench) step_bench ;;
  all) step_build && step_heap_guard && step_symbols && step_size && step_stack && step_run && step_failure_paths && step_bench ;;
  *) sed -n '2,17p' "$0" >&2; exit 2 ;;
esac
