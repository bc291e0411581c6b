#!/bin/sh
# Runs one GPIO rig scenario against a real Linux kernel's GPIO character device: Debian's
# amd64 kernel under qemu-system-x86_64 (no KVM needed) with gpio-sim, the kernel's simulated
# GPIO chip. That kernel does not enable gpio-sim, so it is built here out of tree, once, from
# the matching linux-source package against the matching headers, together with the IRQ
# simulator it needs (kernel/irq/irq_sim.c, not in that kernel either; its one use of the
# unexported irq_to_desc() becomes generic_handle_irq()). The guest's root file system is the
# host's, shared read-only over 9p, so the built binaries and the host's tools run unchanged;
# the work folder is shared writable.
#
#   gpio-run.sh SCENARIO BIN_DIR WORK_DIR CACHE_DIR
#
# Natively, when this kernel has gpio-sim and vcan and we are root, the scenarios run here
# without qemu.
#
# Exit status: the scenario's (0 = passed); 77 when no such kernel, its headers and source,
# or qemu can be had.
set -eu
scenario=$1
bin_dir=$(cd "$2" && pwd)
work_dir=$3
cache=$4
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$work_dir"
mkdir -p "$work_dir" "$cache"
work_dir=$(cd "$work_dir" && pwd)
cache=$(cd "$cache" && pwd)
skip() { echo "rig: $*"; exit 77; }

# Native: gpio-sim (configfs) and vcan in this kernel, and the right to use them.
if [ "$(id -u)" -eq 0 ] && { [ -d /sys/kernel/config/gpio-sim ] || modprobe -q gpio-sim 2>/dev/null; } &&
   [ -d /sys/kernel/config/gpio-sim ]; then
  native_if=psocal$$
  if ip link add dev "$native_if" type vcan 2>/dev/null; then
    ip link set up "$native_if"
    trap 'ip link del dev "$native_if" 2>/dev/null || true' EXIT
    echo "rig: native kernel $(uname -r), interface $native_if"
    # One CPU, and one edge per pause: gpio-sim drops an edge that arrives while the line's
    # interrupt thread is still pending, which on several CPUs the injecting shell can outrun.
    RIG_IF=$native_if RIG_BIN=$bin_dir RIG_WORK=$work_dir RIG_BURST=1 \
      taskset -c 0 sh "$here/gpio-scenarios.sh" "$scenario"
    exit $?
  fi
fi

qemu=$(command -v qemu-system-x86_64 || true)
[ -n "$qemu" ] || skip "qemu-system-x86_64 (Debian qemu-system-x86) is not installed"
busybox=$(command -v busybox || true)
[ -n "$busybox" ] || skip "busybox (Debian busybox-static) is not installed"

# The newest installed Debian kernel image whose headers are installed too.
kver=
for k in $(dpkg-query -W -f '${db:Status-Abbrev} ${Package}\n' 'linux-image-[0-9]*' 2>/dev/null |
           awk '$1 == "ii" { sub("^linux-image-", "", $2); print $2 }' | sort -V); do
  [ -f "/lib/modules/$k/build/Makefile" ] && kver=$k
done
[ -n "$kver" ] || skip "no linux-image-*-amd64 with its linux-headers package installed"
kernel=$(dpkg-query -L "linux-image-$kver" | grep "/boot/vmlinuz-$kver\$" | head -n 1)
modules=/lib/modules/$kver
series=$(echo "$kver" | cut -d. -f1-2)
source_tar=$(dpkg-query -L "linux-source-$series" 2>/dev/null | grep '\.tar\.xz$' | head -n 1 || true)
[ -n "$source_tar" ] && [ -f "$source_tar" ] || skip "linux-source-$series is not installed"
image_version=$(dpkg-query -W -f '${Version}' "linux-image-$kver")
source_version=$(dpkg-query -W -f '${Version}' "linux-source-$series")
echo "rig: kernel $kver ($image_version), source $source_version"

# (a) gpio-sim.ko with the IRQ simulator, built once into the cache.
ko=$cache/$kver/gpio-sim.ko
if [ ! -f "$ko" ]; then
  start=$(date +%s.%N)
  tmp=$cache/$kver.build.$$
  rm -rf "$tmp"
  mkdir -p "$tmp/src"
  top=$(tar -tJf "$source_tar" 2>/dev/null | head -n 1 | cut -d/ -f1)
  tar -xJf "$source_tar" -C "$tmp/src" "$top/drivers/gpio/gpio-sim.c" \
      "$top/drivers/gpio/gpiolib.h" "$top/kernel/irq/irq_sim.c"
  mkdir -p "$tmp/mod"
  cp "$tmp/src/$top/drivers/gpio/gpio-sim.c" "$tmp/mod/gpio-sim-main.c"
  cp "$tmp/src/$top/drivers/gpio/gpiolib.h" "$tmp/mod/"
  sed 's/handle_simple_irq(irq_to_desc(irqnum));/generic_handle_irq(irqnum);/' \
      "$tmp/src/$top/kernel/irq/irq_sim.c" > "$tmp/mod/irq_sim.c"
  grep -q 'generic_handle_irq(irqnum);' "$tmp/mod/irq_sim.c" ||
    { echo "rig: irq_sim.c of $source_version no longer has the expected call"; exit 1; }
  printf 'obj-m += gpio-sim.o\ngpio-sim-y := gpio-sim-main.o irq_sim.o\n' > "$tmp/mod/Kbuild"
  if ! make -s -C "$modules/build" M="$tmp/mod" modules > "$tmp/build.log" 2>&1; then
    cat "$tmp/build.log"
    echo "rig: building gpio-sim.ko failed"
    exit 1
  fi
  mkdir -p "$cache/$kver"
  mv "$tmp/mod/gpio-sim.ko" "$ko.tmp" && mv "$ko.tmp" "$ko"
  rm -rf "$tmp"
  echo "rig: built gpio-sim.ko in $(awk "BEGIN{printf \"%.1f\", $(date +%s.%N) - $start}") s"
fi

# An initramfs with busybox and the virtio and 9p modules; its init mounts the host's root.
initrd=$cache/$kver/initrd.cpio
if [ ! -f "$initrd" ]; then
  tmp=$cache/$kver.initrd.$$
  rm -rf "$tmp"
  mkdir -p "$tmp/bin" "$tmp/mod" "$tmp/proc" "$tmp/sys" "$tmp/dev" "$tmp/newroot"
  cp "$busybox" "$tmp/bin/busybox"
  for m in 9pnet_virtio 9p virtio_pci; do
    for path in $(modprobe -S "$kver" -d / --show-depends "$m" | awk '$1 == "insmod" { print $2 }'); do
      name=$(basename "$path")
      grep -qx "$name" "$tmp/mod/order" 2>/dev/null && continue
      cp "$path" "$tmp/mod/$name"
      echo "$name" >> "$tmp/mod/order"
    done
  done
  cp "$here/gpio-initramfs-init.sh" "$tmp/init"
  chmod +x "$tmp/init"
  (cd "$tmp" && find . | cpio -o -H newc --quiet > "$initrd.tmp") && mv "$initrd.tmp" "$initrd"
  rm -rf "$tmp"
fi

# (b) boot; (c) the guest's init (gpio-init.sh) runs the scenario. One CPU: gpio-sim drops an
# edge that arrives while the line's interrupt thread is still pending (the interrupt is
# masked until that thread is done), and with a second CPU the injecting shell outruns it.
start=$(date +%s.%N)
# Unknown key=value words on the kernel command line become init's environment.
timeout 300 "$qemu" -machine q35 -accel tcg -m 512M -smp 1 -nodefaults -no-reboot \
  -display none -serial stdio -monitor none \
  -kernel "$kernel" -initrd "$initrd" \
  -virtfs local,path=/,mount_tag=host,security_model=none,readonly=on,multidevs=remap,id=host \
  -virtfs local,path="$work_dir",mount_tag=work,security_model=none,id=work \
  -append "console=ttyS0 quiet panic=-1 RIG_SCENARIO=$scenario RIG_BIN=$bin_dir RIG_WORK=$work_dir RIG_HERE=$here RIG_MODULES=$modules RIG_GPIO_SIM=$ko" \
  </dev/null >"$work_dir/console.log" 2>&1 || true
end=$(date +%s.%N)
tr -d '\r' < "$work_dir/console.log" | sed -n '/RIG-BEGIN/,/RIG-END/p' | grep -v 'RIG-BEGIN\|RIG-END' || true
echo "rig: qemu boot to result $(awk "BEGIN{printf \"%.1f\", $end - $start}") s"
if [ ! -f "$work_dir/exit_code" ]; then
  echo "rig: the guest did not report a result; console:"
  tail -n 40 "$work_dir/console.log"
  exit 1
fi
exit "$(cat "$work_dir/exit_code")"
