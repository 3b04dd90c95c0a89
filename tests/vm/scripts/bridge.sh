# Runs inside the VM (tests/vm/run_in_vm.sh): `airec bridge` on real SocketCAN, vcan0 (leaders) -> vcan1
# (follower), played and measured by bridge_probe, with can-utils as independent clients. docs/vm-tests.md.
# Each scenario starts a fresh bridge: the probe's leader sequence numbers restart at 1, which a bridge that
# saw a previous run would rightly refuse as old.
. /vm_lib.sh

# --- a. relay correctness ---------------------------------------------------------------------------------
# candump listens to the follower bus as an independent client: FollowerCommand ids 0x200 and 0x220 only.
candump -L -T 2500 vcan1,200:7DF >/tmp/candump.log &
candump_pid=$!
start_bridge
# Two arms x 500 Hz for 2 s (the emulated CPU cannot carry the bridge, the probe and candump at 2 x 1 kHz
# without falling behind now and then: vm_bridge_bench measures that rate), a follower that follows (it
# reports the last command as its pose; before the
# first command, its start pose 0.1 rad from the leader's). Two reports frame a 1 s window well inside the
# traffic for b's rate check.
probe relay --rate 500 --duration-ms 2000 --follower-pose echo &
probe_pid=$!
sleep 0.6
take_report
sleep 0.9
take_report
wait $probe_pid
check "a: 2000 states, every one commanded, no violation (probe exit)" test $? -eq 0
# The probe sends on a wall-clock schedule: starved on the emulated CPU it may end a few slots short.
check "a: ~2000 states sent (>= 1950)" ge "$(field /tmp/relay.log states)" 1950
check "a: lost = 0" test "$(field /tmp/relay.log lost)" -eq 0
check "a: violations = 0" test "$(field /tmp/relay.log violations)" -eq 0
check "a: command sequence without gaps" test "$(field /tmp/relay.log seq_gaps)" -eq 0
check "a: both arms disengaged -> engaging -> engaged" test "$(field /tmp/relay.log transitions)" = "L:0>1>2,R:0>1>2"
check "a: the ramp starts from the follower's pose (<= 1 LSB + 0.3 rad/s x 1 ms)" \
  le "$(field /tmp/relay.log ramp_start_offset_rad)" 0.0005
check "a: the follower reached the leader (last command within 0.01 rad)" \
  le "$(field /tmp/relay.log final_error_rad)" 0.01

# --- b. counters for clean traffic (the window between the two reports above) -----------------------------
for arm in left right; do
  line=$(report_line $arm)
  echo "vm: report: $line"
  rate=$(echo "$line" | sed -n 's/.* cmd *\([0-9]*\)\/s.*/\1/p')
  # One command per state (500/s) and a hold step in each 2 ms between states (>1.5 periods): 1000/s.
  check "b: $arm command rate ~1000/s ($rate)" sh -c "[ ${rate:-0} -ge 900 ] && [ ${rate:-0} -le 1100 ]"
  check "b: $arm missed 0" test "$(word_after missed "$line")" -eq 0
  check "b: $arm refused 0" test "$(word_after refused "$line")" -eq 0
done
stop_bridge
# candump ends 2.5 s after the stopped bridge's last frame (-T), flushing all it got.
wait $candump_pid
# Commands that carry a leader timestamp (bytes 4-7, candump's hex digits 9-16 after "##<flags>"), distinct:
# exactly the states the probe matched, seen by a client that is not the probe.
awk '{ split($3, p, "##"); t = substr(p[2], 10, 8); if (t != "00000000") seen[$3 ~ /^200/ ? "L" t : "R" t] = 1 }
     END { n = 0; for (k in seen) n++; print n }' /tmp/candump.log >/tmp/candump.count
echo "vm: candump saw $(wc -l </tmp/candump.log) FollowerCommand frames, $(cat /tmp/candump.count) with a leader time"
check "a: candump counts the same commanded states as the probe" test "$(cat /tmp/candump.count)" -eq "$(field /tmp/relay.log commands)"
check "a: candump saw at least the probe's commands" ge "$(wc -l </tmp/candump.log)" "$(field /tmp/relay.log all_commands)"

# --- f. log + replay ----------------------------------------------------------------------------------------
# A session with a log: under TCG the log writer's formatting costs as much CPU as the bridge, so the leaders
# send at 250 Hz here (2 kHz with the log: the bridge fell 80 ms behind). An e-stop, its reset and an engage
# in it, so the replay goes through every state.
start_bridge --log /tmp/bridge.log
probe logged --rate 250 --duration-ms 1500 --follower-pose echo &
probe_pid=$!
sleep 0.8
cansend vcan0 001#E5010000
sleep 0.2
cansend vcan0 001#E5000000
sleep 0.1
cansend vcan0 002#B7010300
wait $probe_pid
check "f: the logged session: every state commanded, no violation" test $? -eq 0
stop_bridge
check "f: the log exists and is not empty" test -s /tmp/bridge.log
echo "vm: log: $(wc -l </tmp/bridge.log) lines; $(head -n 1 /tmp/bridge.log)"
check "f: the log has the e-stop, its reset and the engage from vcan0" \
  sh -c "grep -q ' vcan0 001#E501' /tmp/bridge.log && grep -q ' vcan0 001#E500' /tmp/bridge.log && grep -q ' vcan0 002#B701' /tmp/bridge.log"
check "f: log2asc reads the log" sh -c "log2asc -I /tmp/bridge.log -O /tmp/bridge.asc vcan0 vcan1 raw && test -s /tmp/bridge.asc"
# canplayer plays the follower bus's frames of the log's first 1000 lines back onto vcan1 (vcan1=vcan1: only
# that interface; -t: 1 ms apart instead of the recorded times) while candump counts them.
head -n 1000 /tmp/bridge.log >/tmp/bridge-head.log
log_vcan1=$(grep -c ' vcan1 ' /tmp/bridge-head.log)
# candump ends by itself after that many frames (or 3 s without one), so none is lost to a kill.
# A 4 MiB socket buffer: canplayer -t sends the frames back to back, faster than an emulated candump reads.
candump -L -r 4194304 -n "$log_vcan1" -T 3000 vcan1 >/tmp/replayed.log &
candump_pid=$!
sleep 0.2
check "f: canplayer plays the log's follower frames" canplayer -t -I /tmp/bridge-head.log vcan1=vcan1
wait $candump_pid
echo "vm: log has $log_vcan1 vcan1 frames, candump saw $(wc -l </tmp/replayed.log) played"
check "f: every vcan1 frame of the log was played" test "$(wc -l </tmp/replayed.log)" -eq "$log_vcan1"
airec bridge --config $cfg --replay /tmp/bridge.log >/tmp/replay.out 2>&1
replay_rc=$?
cat /tmp/replay.out
check "f: replay exits 0" test $replay_rc -eq 0
check "f: replay says identical" grep -q 'identical' /tmp/replay.out

# --- b. injected bad frames; c. error frames ------------------------------------------------------------------
start_bridge
# Per arm, halfway: a LeaderState with version 2 and one repeating the last sequence number. The probe fails
# if either got a command.
probe bad --rate 500 --duration-ms 1000 --bad-at-ms 500
check "b: bad states sent, none commanded, nothing else lost" test $? -eq 0
check "b: 4 bad states sent" test "$(field /tmp/bad.log bad_sent)" -eq 4
# cansend as an independent client: a left state with a wrong version byte (02), which must not count as a
# state the validator saw.
cansend vcan0 100##102$(printf '%0126d' 0)
take_report
for arm in left right; do
  line=$(report_line $arm)
  echo "vm: report: $line"
  check "b: $arm refused counts the duplicate (1)" test "$(word_after refused "$line")" -eq 1
  check "b: $arm missed 0" test "$(word_after missed "$line")" -eq 0
done
# The wrong-version frames (the probe's, and cansend's for the left arm) are counted as undecodable.
check "b: left undecodable counts both version-2 frames" test "$(word_after undecodable "$(report_line left)")" -eq 2
check "b: right undecodable counts its version-2 frame" test "$(word_after undecodable "$(report_line right)")" -eq 1
# c. Error frames (vcan carries them to every socket whose error mask matches, docs/vm-tests.md): an RX
# warning, then passive, from the controller (CAN_ERR_CRTL, data[1]); then bus-off; then restarted.
cansend vcan0 20000004#0004000000000000
take_report
line=$(report_line vcan0)
echo "vm: report: $line"
check "c: error-frames >= 1 after a controller warning" ge "$(word_after error-frames "$line")" 1
check "c: bus state error-warning" sh -c "echo '$line' | grep -q ' error-warning '"
cansend vcan0 20000004#0010000000000000
take_report
line=$(report_line vcan0)
check "c: bus state error-passive" sh -c "echo '$line' | grep -q ' error-passive '"
cansend vcan0 20000040#0000000000000000
take_report
line=$(report_line vcan0)
echo "vm: report: $line"
check "c: bus-off counted" test "$(word_after bus-off "$line")" -eq 1
check "c: bus state bus-off" sh -c "echo '$line' | grep -q ' bus-off  *rx'"
cansend vcan0 20000100#0000000000000000
take_report
line=$(report_line vcan0)
echo "vm: report: $line"
check "c: restarted: bus state error-active again" sh -c "echo '$line' | grep -q ' error-active '"
check "c: 4 error frames" test "$(word_after error-frames "$line")" -eq 4
check "c: 1 restart counted" test "$(word_after restarts "$line")" -eq 1
stop_bridge

# --- d. the watchdog hold ---------------------------------------------------------------------------------------
start_bridge
# A follower that follows (it reports the last command as its pose). The leaders go silent for 150 ms at 1.2 s (3 x the VM config's stale timeout).
probe stale --rate 500 --duration-ms 2000 --follower-pose echo --gap-at-ms 1200 --gap-ms 150
check "d: no state lost, no violation across the hold (no jump)" test $? -eq 0
t=$(field /tmp/stale.log transitions)
case $t in "L:0>1>2"*"3>1"*",R:0>1>2"*"3>1"*) seen=yes ;; *) seen=no ;; esac
check "d: engaged -> stale hold (3) -> engaging (1, the ramp), both arms ($t)" test $seen = yes
check "d: hold commands kept coming (>= 2 arms x 50 in the gap)" ge "$(field /tmp/stale.log hold_commands)" 100
check "d: the targets hold in stale hold (< 0.005 rad)" le "$(field /tmp/stale.log hold_motion_rad)" 0.005
take_report
for arm in left right; do
  check "d: the $arm report counts the stale event" ge "$(word_after stale "$(report_line $arm)")" 1
done
stop_bridge

# --- e. e-stop ---------------------------------------------------------------------------------------------------
start_bridge
probe estop --rate 500 --duration-ms 3000 --follower-pose echo &
probe_pid=$!
sleep 1.4
cansend vcan0 001#E5010000
sleep 0.5
cansend vcan0 001#E5000000
sleep 0.4
cansend vcan0 002#B7010300
wait $probe_pid
check "e: no state lost, no violation (probe exit)" test $? -eq 0
t=$(field /tmp/estop.log transitions)
case $t in "L:0>1"*">4>0>1"*",R:0>1"*">4>0>1"*) seen=yes ;; *) seen=no ;; esac
check "e: e-stop (4), reset -> disengaged (0), engage -> ramp (1), both arms ($t)" test $seen = yes
check "e: targets frozen in e-stop (< 0.005 rad)" le "$(field /tmp/estop.log estop_motion_rad)" 0.005
check "e: the e-stop and its reset are forwarded on vcan1" test "$(field /tmp/estop.log estop_frames_out)" -eq 2
stop_bridge

finish
