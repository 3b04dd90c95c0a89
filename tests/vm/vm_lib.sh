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

# --- airec bridge (scripts/bridge.sh, scripts/bridge_bench.sh) -------------------------------------------------
cfg=/etc/bridge_vm.toml
# field FILE NAME: the value of NAME=... on the probe's line in FILE.
field() { sed -n "s/^bridge_probe:.* $2=\([^ ]*\).*/\1/p" "$1" | head -n 1; }
# The last statistics report's line for one arm or bus: report_line left | report_line vcan0
report_line() {
  case $1 in
    left | right) grep "^bridge $1 " /tmp/bridge.err | tail -n 1 ;;
    *) grep "^bus    $1 " /tmp/bridge.err | tail -n 1 ;;
  esac
}
# The number after a word on a report line: word_after "refused" "$line"
word_after() { echo "$2" | sed -n "s/.* $1 \([0-9]*\).*/\1/p"; }

start_bridge() {
  airec bridge --config $cfg --no-keyboard "$@" 2>/tmp/bridge.err &
  bridge_pid=$!
  sleep 0.5  # sockets open, thread running
  if ! kill -0 $bridge_pid 2>/dev/null; then
    fail "the bridge did not start: $(cat /tmp/bridge.err)"
    return 1
  fi
}
stop_bridge() {
  kill -INT $bridge_pid
  wait $bridge_pid
  bridge_rc=$?
  [ $bridge_rc -eq 0 ] || fail "the bridge exited $bridge_rc: $(tail -n 5 /tmp/bridge.err)"
}
# A report now (SIGUSR1), written to /tmp/bridge.err.
take_report() {
  kill -USR1 $bridge_pid
  sleep 0.3
}
# probe LABEL ARGS...: runs bridge_probe, output in /tmp/LABEL.log; its exit status.
probe() {
  label=$1
  shift
  # Ordinary scheduling, like the bridge (bridge_vm.toml): with --fifo the probe's own receive work starved the
  # bridge by seconds under TCG.
  bridge_probe --config $cfg --label "$label" "$@" >/tmp/$label.log 2>&1
  rc=$?
  cat /tmp/$label.log
  return $rc
}
ge() { [ -n "$1" ] && awk -v a="$1" -v b="$2" 'BEGIN { exit !(a + 0 >= b + 0) }'; }
le() { [ -n "$1" ] && awk -v a="$1" -v b="$2" 'BEGIN { exit !(a + 0 <= b + 0) }'; }

