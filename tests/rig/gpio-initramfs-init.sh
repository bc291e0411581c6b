#!/bin/busybox sh
# init of the GPIO rig's initramfs: loads virtio and 9p, mounts the host's root file system
# (shared read-only by qemu as "host") and hands over to the rig's init on it.
/bin/busybox mkdir -p /sbin /usr/bin /usr/sbin
/bin/busybox --install -s
mount -t proc proc /proc
mount -t sysfs sysfs /sys
mount -t devtmpfs devtmpfs /dev
for m in $(cat /mod/order); do insmod "/mod/$m" || echo "rig: insmod $m failed"; done
if ! mount -t 9p -o trans=virtio,version=9p2000.L,msize=262144,ro host /newroot; then
  echo "rig: cannot mount the host's root over 9p"
  poweroff -f
fi
umount /proc /sys /dev
exec switch_root /newroot /bin/sh "$RIG_HERE/gpio-init.sh"
