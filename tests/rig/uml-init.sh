#!/bin/sh
# init (PID 1) of the User-Mode Linux rig: mounts, loads CAN modules (slcan too), creates vcan0,
# runs the scenario (of RIG_SCRIPT, scenarios.sh by default), leaves its exit code in the work
# folder and powers off.
export PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin
mount -t proc proc /proc
mount -t sysfs sysfs /sys
mount -t tmpfs tmpfs /run
mount -t tmpfs tmpfs /dev/shm 2>/dev/null
# The MCU scenarios need ptys (qemu-system-arm's UART for slcand): the guest gets a /dev of its
# own (the host's, seen through hostfs, has no working ptmx here) with the nodes they use.
if [ "${RIG_SCRIPT:-}" = mcu-scenarios.sh ]; then
  mount -t tmpfs -o mode=0755 tmpfs /dev
  mknod -m 666 /dev/null c 1 3; mknod -m 666 /dev/zero c 1 5
  mknod -m 666 /dev/random c 1 8; mknod -m 666 /dev/urandom c 1 9
  mknod -m 666 /dev/tty c 5 0
  mkdir /dev/pts /dev/shm
  mount -t devpts -o newinstance,ptmxmode=0666 devpts /dev/pts
  ln -s pts/ptmx /dev/ptmx
fi
for m in net/can/can.ko net/can/can-raw.ko drivers/net/can/dev/can-dev.ko drivers/net/can/vcan.ko \
         net/sched/sch_tbf.ko drivers/net/can/slcan/slcan.ko; do
  busybox insmod "$RIG_MODULES/kernel/$m" || echo "rig: insmod $m failed"
done
ip link set up lo
ip link add dev vcan0 type vcan && ip link set up vcan0
echo RIG-BEGIN
RIG_IF=vcan0 sh "$RIG_HERE/${RIG_SCRIPT:-scenarios.sh}" "$RIG_SCENARIO" > "$RIG_WORK/scenario.log" 2>&1
rc=$?
cat "$RIG_WORK/scenario.log"
echo RIG-END
echo "$rc" > "$RIG_WORK/exit_code"
sync
busybox poweroff -f
