# Sourced by the test scripts inside the VM (sh, busybox). Each check prints one line and records a failure;
# a script ends with `finish`, whose status run_in_vm.sh turns into the verdict.
failures=0

pass() { echo "vm-check PASS: $*"; }
fail() { echo "vm-check FAIL: $*"; failures=$((failures + 1)); }
finish() {
  if [ $failures -eq 0 ]; then echo "vm: all checks passed"; return 0; fi
  echo "vm: $failures check(s) failed"
  return 1
}

# Runs a command, naming it in the log; a non-zero status is a failed check.
check() {
  label=$1
  shift
  echo "vm: running $label: $*"
  if "$@"; then pass "$label"; else fail "$label (exit $?)"; fi
}

# Starts a long-running command in the background (a relay process such as `airec bridge ...`);
# stop_spawned ends it. For relays that are kernel configuration (cangw), start/stop are ordinary commands.
spawn() {
  "$@" &
  spawned_pid=$!
}
stop_spawned() {
  [ -n "${spawned_pid:-}" ] && kill "$spawned_pid" 2>/dev/null && wait "$spawned_pid" 2>/dev/null
  spawned_pid=""
  return 0
}

# Measures one relay: probe_relay LABEL START STOP [can_relay_probe arguments...]
# START and STOP are shell commands (eval'd): e.g. "cangw -A -s vcan0 -d vcan1 -e" / "cangw -F", or
# "spawn airec bridge --config /etc/bridge.toml" / "stop_spawned". The probe's verdict is the check's.
probe_relay() {
  label=$1 start=$2 stop=$3
  shift 3
  echo "vm: relay $label: $start"
  if ! eval "$start"; then fail "relay $label: could not start"; return; fi
  sleep 0.2  # let a relay process open its sockets before the first frame
  if can_relay_probe --label "$label" "$@"; then pass "relay $label"; else fail "relay $label"; fi
  eval "$stop"
}
