# Runs inside the VM (tests/vm/run_in_vm.sh --vivid "n_devs=2 node_types=0x1,0x1"): vivid's two instances,
# each one video capture node. No vivid is a failure, never a skip.
. /vm_lib.sh

for d in /dev/video0 /dev/video1; do
  check "vivid made $d" test -c $d
done

# `airec camera list` finds both and their YUYV 640x480.
list_finds_vivid() {
  airec camera list >/tmp/list.txt 2>&1
  rc=$?
  head -n 12 /tmp/list.txt
  [ $rc -eq 0 ] && [ "$(grep -c '^/dev/video[01]  vivid (driver vivid' /tmp/list.txt)" -eq 2 ] &&
    grep -q '^  YUYV' /tmp/list.txt && grep -q '^       640x480' /tmp/list.txt &&
    grep -q '^2 usable camera(s)' /tmp/list.txt
}
check "airec camera list finds both vivid cameras with YUYV 640x480" list_finds_vivid

# `airec camera grab`: 30 frames YUYV 640x480, the granted rate measured on the kernel timestamps, strictly
# increasing, every image different from the one before, a PPM of the right size.
grab_line() { sed -n 's/^grab: //p' /tmp/grab.txt; }
value() { grab_line | tr ' ' '\n' | sed -n "s/^$1=//p"; }
grab_captures() {
  airec camera grab /dev/video0 --width 640 --height 480 --format yuyv --frames 30 --out /tmp/frame.ppm \
    >/tmp/grab.txt 2>&1
  rc=$?
  cat /tmp/grab.txt
  granted=$(value fps_granted) measured=$(value fps_measured)
  [ $rc -eq 0 ] && [ "$(value frames)" = 30 ] && [ "$(value format)" = YUYV ] && [ "$(value width)" = 640 ] &&
    [ "$(value height)" = 480 ] && [ "$(value increasing)" = 1 ] && [ "$(value monotonic)" = 1 ] &&
    [ "$(value corrupt)" = 0 ] && [ "$(value distinct)" -ge 25 ] &&
    awk -v g="$granted" -v m="$measured" 'BEGIN { exit !(g > 0 && m > 0.9 * g && m < 1.1 * g) }'
}
check "airec camera grab: 30 YUYV 640x480 frames at the granted rate, moving, monotonic" grab_captures
ppm_is_whole() {
  # P6 header "P6\n640 480\n255\n" (15 bytes) + 640 x 480 x 3.
  [ "$(head -c 2 /tmp/frame.ppm)" = P6 ] && [ "$(wc -c </tmp/frame.ppm)" -eq $((15 + 640 * 480 * 3)) ]
}
check "grab --out wrote a whole 640x480 PPM" ppm_is_whole

# Refusals name what the camera offers (vivid has no MJPEG), exit 2.
mjpeg_refused() {
  airec camera grab /dev/video0 --format mjpeg --frames 1 >/tmp/mjpeg.txt 2>&1
  rc=$?
  cat /tmp/mjpeg.txt
  [ $rc -eq 2 ] && grep -q 'does not offer MJPEG; it offers: YUYV' /tmp/mjpeg.txt
}
check "MJPEG asked of vivid is refused naming the formats it offers" mjpeg_refused

# Two cameras capturing; the first unplugged (vivid's Disconnect control: that instance alone vanishes, as a
# UVC camera does when pulled out); the second goes on. Under timeout: a hang is a failure.
check "camera_probe: two cameras, the first unplugged, the second goes on" \
  timeout 60 camera_probe --device /dev/video0 --device /dev/video1 --frames 20 --after 15 --unplug control

# The driver unbound while streaming (every vivid instance vanishes at once: this kernel's vivid is one
# platform device, vivid.0, holding all its instances). Both lost, no crash, no hang. The first camera is
# still disconnected from the check before until its handles closed; they have (camera_probe exited).
driver=$(readlink -f /sys/class/video4linux/video1/device/driver)
pdev=$(basename "$(readlink -f /sys/class/video4linux/video1/device)")
echo "vm: video1 is $pdev of $driver"
check "camera_probe: the vivid driver unbound while both capture" \
  timeout 60 camera_probe --device /dev/video0 --device /dev/video1 --frames 10 --unplug "unbind:$driver/unbind=$pdev"
check "no video device left after the unbind" sh -c '! ls /dev/video* 2>/dev/null'

finish
