# Runs inside the VM (tests/vm/run_in_vm.sh --vivid "n_devs=2 node_types=0x1,0x1"): `airec bridge --record` on
# real SocketCAN and real V4L2 — the leaders and the follower played by bridge_probe on vcan0/vcan1, vivid's two
# cameras recorded as head and left_wrist — and the head camera unplugged mid-episode (vivid's Disconnect, as a
# UVC camera pulled out). The episode is still saved whole: every sample, marked (camera_lost_head = 1), the
# head's images black from the unplug on and counted as missing, the left_wrist camera and the joints going on.
. /vm_lib.sh

for d in /dev/video0 /dev/video1; do check "vivid made $d" test -c $d; done
start_bridge --record /tmp/ds --camera head=/dev/video0 --camera left_wrist=/dev/video1 --episode-steps 150 \
  --record-episodes 1 --image-size 48x64
# 5 s of both arms at 250 Hz; the episode (150 samples at 50 Hz, 3 s) starts with the bridge.
probe relay --rate 250 --duration-ms 5000 --follower-pose echo >/dev/null &
probe_pid=$!
# Mid-episode: after the status line of its first second (the bridge's start under TCG takes seconds).
waited=0
while ! grep -q 'recording episode 0: 1.0 s' /tmp/bridge.err && [ $waited -lt 100 ]; do sleep 0.1; waited=$((waited + 1)); done
check "the head camera unplugged mid-episode" camera_probe --disconnect /dev/video0
wait $probe_pid
stop_bridge
cat /tmp/bridge.err
check "the bridge said the camera was lost and went on" grep -q 'camera head lost .*recording goes on without it' /tmp/bridge.err
check "the episode was saved with all its samples" grep -q 'saved /tmp/ds/episode_0.hdf5 (all samples in): 150 samples' /tmp/bridge.err
airec dataset info /tmp/ds/episode_0.hdf5 >/tmp/info.txt 2>&1
cat /tmp/info.txt
figure() { sed -n "s/^ *$1 *\([-0-9.e+]*\).*/\1/p" /tmp/info.txt | head -n 1; }
check "the episode is marked: camera_lost_head = 1" test "$(figure camera_lost_head)" = 1
check "the other camera was not lost" test "$(figure camera_lost_left_wrist)" = 0
# After the unplug the ring keeps the camera's last frame, ever older: counted as late (beyond the bound).
head_gone=$(( $(figure camera_frames_late_head) + $(figure camera_frames_missing_head) ))
wrist_gone=$(( $(figure camera_frames_late_left_wrist) + $(figure camera_frames_missing_left_wrist) ))
check "head images black from the unplug on: 20..130 of 150 ($head_gone)" sh -c "[ $head_gone -ge 20 ] && [ $head_gone -le 130 ]"
check "left_wrist images went on: <= 5 of 150 late or missing ($wrist_gone)" le "$wrist_gone" 5
check "airec dataset check: the ACT layout" sh -c 'airec dataset check /tmp/ds | tee /dev/stderr | grep -q "^valid"'
finish
