#!/bin/bash
# Boots a throwaway x86_64 VM (QEMU, software emulation) with a Debian kernel that has SocketCAN, runs one test
# script in it against real CAN_RAW sockets, and passes only if the VM said so. See docs/vm-tests.md.
#
# Usage: run_in_vm.sh --kernel-dir DIR --work-dir DIR --script FILE [--binary PATH]... [--timeout SECONDS]
#   --kernel-dir  what fetch_kernel.sh prepared (vmlinuz, modules/*.ko)
#   --work-dir    scratch space for the initramfs and the serial log (recreated)
#   --script      the test script run as /test.sh inside the VM (sh, busybox); it sources /vm_lib.sh
#   --binary      a host executable copied to /usr/bin with every library `ldd` lists (repeatable)
#   --file        a data file (a config) copied to /etc/ under its own name (repeatable)
#   --timeout     wall-clock limit for the whole boot (default 120)
#   --vivid PARAMS  also load the virtual camera driver vivid (and the media modules before it, in the order
#                 fetch_kernel.sh checked: modules/v4l2.order) with these module parameters, e.g.
#                 "n_devs=2 node_types=0x1,0x1"; without it no media module is loaded (the CAN boots as before)
#
# Inside the VM: the CAN modules are loaded; vcan0 and vcan1 are CAN FD virtual buses (MTU 72), vcan2 is classic
# (MTU 16); cansend, candump, cangen, cangw, canplayer, log2asc are on the PATH. The script passes by exiting 0.
# Pass = QEMU's exit status is 33 (isa-debug-exit written with 16 by /init after the script exited 0) AND the
# serial log has the PASS marker. A kernel panic or an /init that dies makes QEMU exit 0 or time out: a failure.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
kernel_dir="" work_dir="" script="" timeout_s=120 vivid_params="" load_vivid=0
binaries=()
files=()
while [ $# -gt 0 ]; do
  case $1 in
    --kernel-dir) kernel_dir=$2; shift 2 ;;
    --work-dir) work_dir=$2; shift 2 ;;
    --script) script=$2; shift 2 ;;
    --binary) binaries+=("$2"); shift 2 ;;
    --file) files+=("$2"); shift 2 ;;
    --timeout) timeout_s=$2; shift 2 ;;
    --vivid) vivid_params=$2; load_vivid=1; shift 2 ;;
    *) echo "run_in_vm: unknown argument $1" >&2; exit 2 ;;
  esac
done
fail() { echo "run_in_vm: FAIL: $*" >&2; exit 1; }
[ -n "$kernel_dir" ] && [ -n "$work_dir" ] && [ -n "$script" ] || fail "--kernel-dir, --work-dir and --script are required"
[ -f "$kernel_dir/vmlinuz" ] || fail "no kernel in $kernel_dir (run tests/vm/fetch_kernel.sh $kernel_dir)"
[ -f "$script" ] || fail "no test script $script"
for tool in qemu-system-x86_64 cpio gzip; do
  command -v $tool >/dev/null || fail "$tool is not installed (scripts/install-deps.sh installs it)"
done
# busybox-static installs /bin/busybox; the VM has no libraries for a dynamic one.
busybox=/bin/busybox
[ -x "$busybox" ] && ! ldd "$busybox" >/dev/null 2>&1 || fail "busybox-static is not installed (/bin/busybox, static)"

start_ms=$(($(date +%s%N) / 1000000))
elapsed() {
  local ms=$(($(date +%s%N) / 1000000 - start_ms))
  printf '%d.%d' $((ms / 1000)) $((ms % 1000 / 100))
}

rm -rf "$work_dir"
root="$work_dir/root"
mkdir -p "$root"/{bin,sbin,proc,sys,dev,tmp,usr/bin,lib/modules}
cp "$busybox" "$root/bin/busybox"
# A link named busybox pointing at itself makes /init fail with ELOOP: skip that name.
for applet in $("$root/bin/busybox" --list); do
  [ "$applet" = busybox ] || ln -sf busybox "$root/bin/$applet"
done
cp "$kernel_dir"/modules/*.ko "$root/lib/modules/"
if [ $load_vivid -eq 1 ]; then
  [ -f "$kernel_dir/modules/v4l2.order" ] && [ -f "$kernel_dir/modules/vivid.ko" ] ||
    fail "no vivid in $kernel_dir (an older cache: rerun tests/vm/fetch_kernel.sh $kernel_dir)"
  cp "$kernel_dir/modules/v4l2.order" "$root/lib/modules/"
  printf '%s\n' "$vivid_params" >"$root/lib/modules/vivid.params"
fi

# Copies an executable and the shared libraries it loads (ldd prints absolute paths; the loader too).
copy_with_libraries() {
  local exe=$1
  [ -x "$exe" ] || fail "cannot copy $exe into the VM: not an executable"
  cp -L "$exe" "$root/usr/bin/"
  for lib in $(ldd "$exe" 2>/dev/null | grep -o '/[^ )]*' || true); do
    [ -e "$root$lib" ] && continue
    mkdir -p "$root$(dirname "$lib")"
    cp -L "$lib" "$root$lib"
  done
}
for tool in cansend candump cangen cangw canplayer log2asc; do
  path=$(command -v $tool) || fail "$tool is not installed (can-utils)"
  copy_with_libraries "$path"
done
for b in "${binaries[@]}"; do copy_with_libraries "$b"; done
mkdir -p "$root/etc"
for f in "${files[@]}"; do
  [ -f "$f" ] || fail "cannot copy $f into the VM: no such file"
  cp "$f" "$root/etc/"
done

cp "$script" "$root/test.sh"
cp "$here/vm_lib.sh" "$root/vm_lib.sh"
cat >"$root/init" <<'EOI'
#!/bin/sh
export PATH=/usr/bin:/bin HOME=/tmp
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
mount -t tmpfs tmp /tmp
echo "vm: booted in $(cut -d' ' -f1 /proc/uptime) s (guest clock)"
for m in can can-raw can-gw can-dev vcan vxcan; do
  insmod /lib/modules/$m.ko || echo "vm: insmod $m failed"
done
for i in vcan0 vcan1 vcan2; do ip link add dev $i type vcan; done
# vcan starts with MTU 72 (CAN FD) on this kernel: set both explicitly, vcan2 to 16 (classic CAN only).
ip link set vcan0 mtu 72 && ip link set vcan1 mtu 72 && ip link set vcan2 mtu 16
for i in vcan0 vcan1 vcan2; do ip link set $i up; done
# The virtual camera (run_in_vm.sh --vivid): the media modules in dependency order, vivid with its parameters.
if [ -f /lib/modules/vivid.params ]; then
  for m in $(cat /lib/modules/v4l2.order); do
    if [ "$m" = vivid ]; then
      insmod /lib/modules/vivid.ko $(cat /lib/modules/vivid.params) || echo "vm: insmod vivid failed"
    else
      insmod /lib/modules/$m.ko || echo "vm: insmod $m failed"
    fi
  done
fi
cd /tmp
if sh /test.sh; then
  echo "AIREC_VM_RESULT PASS"
  vm_exit 16
else
  echo "AIREC_VM_RESULT FAIL (test script exited $?)"
  vm_exit 17
fi
poweroff -f
EOI
chmod +x "$root/init"
(cd "$root" && find . | cpio -o -H newc --quiet | gzip -1) >"$work_dir/initramfs.gz"
echo "run_in_vm: initramfs $(du -k "$work_dir/initramfs.gz" | cut -f1) KiB built in $(elapsed) s; booting (timeout ${timeout_s} s)"

log="$work_dir/serial.log"
# The initramfs unpacks into the rootfs, which the kernel caps at half the memory: airec links MuJoCo's offscreen
# renderer (libOSMesa and its libLLVM, ~180 MB unpacked) since `airec sim teleop` renders the cameras, so 512 MB
# ("Initramfs unpacking failed: write error") is too little.
vm_memory_mb=1024
set +e
timeout --kill-after=5 "$timeout_s" qemu-system-x86_64 -accel tcg -m "$vm_memory_mb" -smp 1 -nodefaults -display none \
  -serial "file:$log" -no-reboot -device isa-debug-exit,iobase=0xf4,iosize=0x04 \
  -kernel "$kernel_dir/vmlinuz" -initrd "$work_dir/initramfs.gz" -append "console=ttyS0 quiet panic=-1"
rc=$?
set -e
echo "run_in_vm: QEMU exited $rc after $(elapsed) s; serial log $log"
# The test output, without the kernel's boot messages.
grep -v '^\[ *[0-9.]*\]' "$log" | sed 's/^/  vm| /' || true
if [ $rc -eq 33 ] && grep -q '^AIREC_VM_RESULT PASS' "$log"; then
  echo "run_in_vm: PASS"
  exit 0
fi
case $rc in
  124|137) reason="the VM did not finish within ${timeout_s} s" ;;
  35) reason="the test script failed" ;;
  0) reason="the VM stopped without a verdict (kernel panic, or /init died)" ;;
  *) reason="QEMU exited $rc" ;;
esac
echo "run_in_vm: FAIL: $reason; the serial log's tail:" >&2
tail -n 40 "$log" >&2 || true
exit 1
