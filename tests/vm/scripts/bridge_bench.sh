# Runs inside the VM (tests/vm/run_in_vm.sh): the bridge against the kernel's own gateway, cangw, on the same
# traffic in the same boot, measured by the same code (bridge_probe; --mirror for cangw, which forwards the
# LeaderState frames unchanged and is matched by their leader_time_us), then the full CAN FD bus rate through
# the bridge. Prints the figures as machine-readable lines; docs/vm-tests.md has what was measured.
. /vm_lib.sh

# The leader link's traffic: two arms x 1 kHz, FD 64 B, 1.5 s = 3000 states.
traffic="--rate 1000 --duration-ms 1500"
cangw -A -s vcan0 -d vcan1 -e -X
probe cangw --mirror $traffic
check "cangw: every state relayed" test $? -eq 0
cangw -F
start_bridge
probe bridge-fd64 $traffic
check "bridge: every state commanded, no violation" test $? -eq 0
stop_bridge
check "~3000 states each (>= 2950)" sh -c "[ $(field /tmp/cangw.log states) -ge 2950 ] && [ $(field /tmp/bridge-fd64.log states) -ge 2950 ]"
awk -v g50="$(field /tmp/cangw.log p50_us)" -v g99="$(field /tmp/cangw.log p99_us)" \
  -v b50="$(field /tmp/bridge-fd64.log p50_us)" -v b99="$(field /tmp/bridge-fd64.log p99_us)" \
  'BEGIN { printf "bridge_vs_cangw: cangw_p50_us=%.1f cangw_p99_us=%.1f bridge_p50_us=%.1f bridge_p99_us=%.1f p50_ratio=%.2f p99_ratio=%.2f (target <= 3)\n", g50, g99, b50, b99, b50 / g50, b99 / g99 }' \
  | tee /tmp/ratio.txt
# The target (p50 ratio <= 3) is judged by tests/vm/bench_bridge.sh (make bench), not here: under TCG a bridge
# step costs ~200 us of emulated CPU (software floating point) against cangw's in-kernel copy, so the ratio
# says more about the emulator than about the bridge (docs/vm-tests.md). It is printed; a missing figure fails.
check "ratio computed" grep -q 'p50_ratio=[0-9]' /tmp/ratio.txt

# Full CAN FD bus rate: 1/5 Mbit/s carries at most ~5,900 frames/s of 64 B (169 us worst case each,
# docs/protocol.md): both arms at 2,950/s for 2 s, and the bridge must step every one.
start_bridge
probe fullrate --rate 2950 --duration-ms 2000
# Printed, judged by bench_bridge.sh: the emulated CPU cannot step 5,900 states/s (~200 us each).
echo "bridge_full_rate: states=$(field /tmp/fullrate.log states) lost=$(field /tmp/fullrate.log lost) rate_fps=$(field /tmp/fullrate.log rate_fps) violations=$(field /tmp/fullrate.log violations) (target lost = 0 at >= 5800 fps)"
check "full rate: the probe ran" test -n "$(field /tmp/fullrate.log lost)"
stop_bridge

finish
