# Runs inside the VM (tests/vm/run_in_vm.sh): vcan0/vcan1 CAN FD, vcan2 classic.
. /vm_lib.sh

check "SocketCanChannel on real SocketCAN" airec_socketcan_vm_test --gtest_brief=1
check "the CanPort contract on SocketCAN (tests/hal_contract)" airec_hal_contract_vm_tests --gtest_brief=1

# The kernel's own gateway as the reference relay: every frame cangen puts on vcan0 must come out on vcan1,
# classic frames through a classic rule and FD frames through an FD rule (-X), counts equal.
cangw_forwards_everything() {
  frames=$1
  shift
  candump -n "$frames" -T 3000 vcan1 >/tmp/gw_out.log &
  dump=$!
  sleep 0.3
  cangen vcan0 -n "$frames" -g 1 -I 100 "$@"
  wait $dump
  seen=$(wc -l </tmp/gw_out.log)
  echo "vm: cangw ($*): $frames in, $seen out"
  [ "$seen" -eq "$frames" ]
}
cangw -A -s vcan0 -d vcan1 -e
cangw -A -s vcan0 -d vcan1 -e -X
check "cangw classic frames" cangw_forwards_everything 500 -L 8
check "cangw FD frames, 64 B with BRS" cangw_forwards_everything 500 -f -b -L 64
cangw -L
cangw -F

finish
