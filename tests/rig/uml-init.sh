#!/bin/sh
# init (PID 1) of the User-Mode Linux rig: mounts, loads CAN modules, creates vcan0, runs the
# scenario, leaves its exit code in the work folder and powers off.
export PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin
mount -t proc proc /proc
mount -t sysfs sysfs /sys
mount -t tmpfs tmpfs /run
mount -t tmpfs tmpfs /dev/shm 2>/dev/null
for m in net/can/can.ko net/can/can-raw.ko drivers/net/can/dev/can-dev.ko drivers/net/can/vcan.ko \
         net/sched/sch_tbf.ko; do
  busybox insmod "$RIG_MODULES/kernel/$m" || echo "rig: insmod $m failed"
done
ip link set up lo
ip link add dev vcan0 type vcan && ip link set up vcan0
echo RIG-BEGIN
RIG_IF=vcan0 sh "$RIG_HERE/scenarios.sh" "$RIG_SCENARIO" > "$RIG_WORK/scenario.log" 2>&1
rc=$?
cat "$RIG_WORK/scenario.log"
echo RIG-END
echo "$rc" > "$RIG_WORK/exit_code"
sync
busybox poweroff -f
