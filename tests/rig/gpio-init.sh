#!/bin/sh
# init (PID 1) of the GPIO rig's qemu guest, on the host's root shared read-only: mounts,
# loads configfs, gpio-sim and the CAN modules, creates vcan0, runs the scenario, leaves its
# exit code in the work folder (shared writable) and powers off.
export PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin
mount -t proc proc /proc
mount -t sysfs sysfs /sys
mount -t devtmpfs devtmpfs /dev
mount -t tmpfs tmpfs /run
mount -t 9p -o trans=virtio,version=9p2000.L,msize=262144 work "$RIG_WORK"
for m in kernel/fs/configfs/configfs.ko kernel/net/can/can.ko kernel/net/can/can-raw.ko \
         kernel/drivers/net/can/dev/can-dev.ko kernel/drivers/net/can/vcan.ko "$RIG_GPIO_SIM"; do
  case $m in /*) path=$m ;; *) path=$RIG_MODULES/$m ;; esac
  busybox insmod "$path" || echo "rig: insmod $m failed"
done
mount -t configfs configfs /sys/kernel/config
ip link set up lo
ip link add dev vcan0 type vcan && ip link set up vcan0
echo RIG-BEGIN
RIG_IF=vcan0 sh "$RIG_HERE/gpio-scenarios.sh" "$RIG_SCENARIO" > "$RIG_WORK/scenario.log" 2>&1
rc=$?
cat "$RIG_WORK/scenario.log"
echo RIG-END
echo "$rc" > "$RIG_WORK/exit_code"
sync
umount "$RIG_WORK"
busybox poweroff -f
