#!/usr/bin/env bash
# The STM32G474 image's proofs (docs/firmware.md, "STM32G474 port"). No emulator models the G474, so the image
# is never run here; what can be proven without silicon is proven on the linked ELF:
#   1. it builds in the firmware-m4 preset (same toolchain and compile rules as the emulated board), with an
#      ELF and a raw BIN;
#   2. its link line carries the heap guard (every allocator --wrap'ed to an undefined symbol), and the symbol
#      scan finds no allocator, no exception support, no RTTI (check_symbols.sh);
#   3. the vector table starts the flash: initial SP = top of the reserved stack, reset vector = Reset_Handler
#      (Thumb), 16 + 102 entries;
#   4. flash and RAM are within the project's budget (64 KiB / 16 KiB, the linker script's regions);
#   5. the worst-case stack (tools/stack_report) is within the budget and the linker's reserve.
#   usage: check_stm32g474.sh [STACK_REPORT_TOOL]
#   environment: AIREC_FW_JOBS (build parallelism, default 2), AIREC_FW_BUILD_DIR (default build/firmware-m4)
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
src=$(cd "$here/../.." && pwd)
build=${AIREC_FW_BUILD_DIR:-$src/build/firmware-m4}
target=airec_leader_stm32g474
image=$build/firmware/$target.elf
binary=$build/firmware/$target.bin
ci_dir=$build/firmware/CMakeFiles/$target.dir
jobs=${AIREC_FW_JOBS:-2}
tool=${1:-}

# Budgets (2026-12-12), the same as the emulated board's: the G474 has 512 KiB flash / 128 KiB RAM.
flash_budget=65536
ram_budget=16384
stack_budget=4096
flash_base=$((16#08000000))
ram_base=$((16#20000000))
heap_guard=(malloc free calloc realloc _malloc_r _free_r _calloc_r _realloc_r
            _Znwj _Znaj _ZdlPv _ZdaPv _ZdlPvj _ZdaPvj)

for t in cmake ninja arm-none-eabi-g++ arm-none-eabi-nm arm-none-eabi-size arm-none-eabi-objdump; do
  command -v "$t" >/dev/null 2>&1 || { echo "stm32g474: missing $t (scripts/install-deps.sh)" >&2; exit 1; }
done
status=0
fail() { echo "FAIL: $*"; status=1; }

# 1. Build.
cd "$src"
cmake --preset firmware-m4 -B "$build" >/dev/null
if ! log=$(cmake --build "$build" --target "$target" -j "$jobs" 2>&1); then
  tail -30 <<<"$log"; echo "FAIL: the $target build failed"; exit 1
fi
grep -E '^ +(FLASH|RAM):' <<<"$log" || true
[ -f "$image" ] || { echo "FAIL: no image at $image"; exit 1; }
[ -s "$binary" ] || fail "no raw image at $binary"
echo "ok: built $image and $(basename "$binary") ($(stat -c %s "$binary") bytes)"

# 2. Heap guard on the link line, then the symbol scan.
link_line=$(ninja -C "$build" -t commands "firmware/$target.elf" | tail -1)
missing=()
for sym in "${heap_guard[@]}"; do grep -q -- "--wrap=$sym\b" <<<"$link_line" || missing+=("$sym"); done
if [ ${#missing[@]} -eq 0 ]; then
  echo "ok: linked with --wrap on all ${#heap_guard[@]} allocator entry points"
else
  fail "the link line lacks --wrap for: ${missing[*]}"
fi
"$here/check_symbols.sh" "$image" || status=1

# 3. The vector table.
sym_addr() { arm-none-eabi-nm "$image" | awk -v s="$1" '$3==s {print $1}'; }
# objdump -s rows: address, then up to four 32-bit words as bytes in memory order (little-endian).
vectors=$(arm-none-eabi-objdump -s -j .isr_vector "$image" | awk '/^ [0-9a-f]+ / {print $2; print $3}')
le_word() { local w=$1; echo "${w:6:2}${w:4:2}${w:2:2}${w:0:2}"; }
vector_start=$(arm-none-eabi-objdump -h "$image" | awk '$2==".isr_vector" {print $4; exit}')
vector_bytes=$(arm-none-eabi-size -A "$image" | awk '$1==".isr_vector" {print $2}')
initial_sp=$(le_word "$(sed -n 1p <<<"$vectors")")
reset_vector=$(le_word "$(sed -n 2p <<<"$vectors")")
stack_end=$(sym_addr __stack_end__)
reset_handler=$(sym_addr Reset_Handler)
[ $((16#$vector_start)) -eq $flash_base ] || fail "the vector table is at 0x$vector_start, not at 0x08000000"
[ "$vector_bytes" -eq $((4 * (16 + 102))) ] || fail "the vector table has $((vector_bytes / 4)) entries, not 118"
[ $((16#$initial_sp)) -eq $((16#$stack_end)) ] || fail "initial SP 0x$initial_sp is not __stack_end__"
[ $((16#$reset_vector)) -eq $((16#$reset_handler | 1)) ] || fail "reset vector 0x$reset_vector is not Reset_Handler"
echo "vector table: 0x$vector_start, $((vector_bytes / 4)) entries, SP 0x$initial_sp, reset 0x$reset_vector"

# 4. Size, per section (sysv format): below RAM is flash; in RAM is RAM; .data is both (its initial values
#    are copied from flash). The NOLOAD stack reserve and .noinit count as RAM.
table=$(arm-none-eabi-size -A "$image" |
        awk '$1 ~ /^\./ && $2 > 0 && $1 !~ /^\.(debug|comment|ARM\.attributes)/')
awk '{printf "  %-12s %6d bytes at 0x%08x\n", $1, $2, $3}' <<<"$table"
flash=$(awk -v r=$ram_base '$3 < r || $1 == ".data" {s += $2} END {print s + 0}' <<<"$table")
ram=$(awk -v r=$ram_base '$3 >= r && $3 + $2 > e {e = $3 + $2} END {print (e ? e - r : 0)}' <<<"$table")
reserve=$(( 16#$(sym_addr __stack_end__) - 16#$(sym_addr __stack_start__) ))
printf 'flash: %d bytes of %d (%d %%)\n' "$flash" "$flash_budget" $((100 * flash / flash_budget))
printf 'RAM:   %d bytes of %d (%d %%), of which %d are the stack (and 32 its MPU guard)\n' \
  "$ram" "$ram_budget" $((100 * ram / ram_budget)) "$reserve"
[ "$flash" -le "$flash_budget" ] && [ "$ram" -le "$ram_budget" ] || fail "over the flash or RAM budget"
bin_bytes=$(stat -c %s "$binary")
[ "$bin_bytes" -eq "$flash" ] || fail "the BIN ($bin_bytes bytes) is not the flash image ($flash bytes)"

# 4b. The calibration page (stm32g474.ld): at 0x08010000, 4 KiB, and no loadable byte of the image in it,
#     so programming the ELF or the BIN never erases the blob.
calib_start=$((16#$(sym_addr __calibration_start__)))
calib_end=$((16#$(sym_addr __calibration_end__)))
[ $calib_start -eq $((0x08010000)) ] && [ $((calib_end - calib_start)) -eq 4096 ] ||
  fail "the calibration page is not 0x08010000 + 4 KiB"
image_end=$(awk -v r=$ram_base '$3 < r && $3 + $2 > e {e = $3 + $2} END {print e + 0}' <<<"$table")
data_load=$((16#$(sym_addr __data_load__)))
data_bytes=$(awk '$1 == ".data" {print $2}' <<<"$table")
last_flash_byte=$(( image_end > data_load + data_bytes ? image_end : data_load + data_bytes ))
[ $last_flash_byte -le $calib_start ] || fail "the image reaches into the calibration page"
printf 'calibration page: 0x%08x, %d bytes; the image ends at 0x%08x\n' $calib_start $((calib_end - calib_start)) \
  $last_flash_byte

# 5. Worst-case stack.
if [ -z "$tool" ]; then
  tool=$build/host-tools/airec_fw_stack_report
  mkdir -p "$(dirname "$tool")"
  "${CXX:-g++}" -std=c++20 -O2 -Wall -Wextra -Werror -o "$tool" "$here/tools/stack_report.cpp"
fi
"$tool" --elf "$image" --ci-dir "$ci_dir" --objdump arm-none-eabi-objdump --budget "$stack_budget" \
  --reserve "$reserve" --function control_period --function 4tickEv || status=1

if [ $status -eq 0 ]; then
  echo "STM32G474 CHECK OK (built, heap-free, fits, stack bounded; never run: no emulator, no silicon)"
else
  echo "STM32G474 CHECK FAIL"
fi
exit $status
