# Runs inside the VM (tests/vm/run_in_vm.sh): latency and loss through CAN relays, vcan0 -> relay -> vcan1.
# A new relay is one line: probe_relay LABEL "start" "stop" [probe arguments]; a process relay uses
# "spawn COMMAND..." / "stop_spawned", e.g. for the bridge once it exists:
#   probe_relay bridge "spawn airec bridge --config /etc/airec-bridge.toml" "stop_spawned" --fd --count 2000 --rate 2000
. /vm_lib.sh

gw_classic="cangw -A -s vcan0 -d vcan1 -e"
gw_fd="cangw -A -s vcan0 -d vcan1 -e -X"

# The leader link's rate (two arms at 1 kHz): no frame may be lost.
probe_relay cangw-classic-2kfps "$gw_classic" "cangw -F" --count 2000 --rate 2000
probe_relay cangw-fd64-2kfps "$gw_fd" "cangw -F" --fd --count 2000 --rate 2000
# As fast as the emulated CPU sends: the figures are printed, loss is reported but allowed.
probe_relay cangw-classic-max "$gw_classic" "cangw -F" --count 20000 --rate 0 --allow-loss
probe_relay cangw-fd64-max "$gw_fd" "cangw -F" --fd --count 20000 --rate 0 --allow-loss

# The probe must see what a bad relay does: one that forwards nothing, and one that forwards only id 0x100 of
# the 64 ids it cycles through (640 frames: 10 arrive, 630 lost). Both runs must fail, with those counts.
probe_must_fail() {
  expected=$1
  shift
  if can_relay_probe --drain-ms 200 "$@" >/tmp/probe.log 2>&1; then
    cat /tmp/probe.log
    return 1
  fi
  cat /tmp/probe.log
  grep -q "$expected" /tmp/probe.log
}
check "probe fails without a relay" probe_must_fail "n=100 sent=100 lost=100 " --label none --count 100
cangw -A -s vcan0 -d vcan1 -e -f 100:7FF
check "probe counts a lossy relay's losses" probe_must_fail "n=640 sent=640 lost=630 " --label lossy --count 640
cangw -F

finish
