#!/bin/sh
# The MCU rig (mcu-scenarios.sh) as ctest runs it:
#   mcu-run.sh CHECK_APP QEMU IMAGE FRONTEND_LOG BIN_DIR WORK_DIR [SEED_FLASH]
# boots User-Mode Linux with the scenario (run.sh), the unit's flash a copy of SEED_FLASH
# (two records; ctest's mcu.app_seed leaves it), or of one seeded here on the host
# (check_app.py seed) when that is not given or not there. Exit 77 (skipped) without the image.
set -eu
check_app=$1 qemu=$2 image=$3 frontend=$4 bin_dir=$5 work=$6 seed=${7:-}
if [ ! -f "$image" ]; then
  echo "rig: no MCU image $image (built by ctest -R mcu.app.build)"
  exit 77
fi
if [ -z "$seed" ] || [ ! -f "$seed" ]; then
  python3 "$check_app" --qemu "$qemu" --image "$image" --frontend-log "$frontend" \
    --work "$work/seed" seed
  seed=$work/seed/flash.bin
fi
RIG_SCRIPT=mcu-scenarios.sh RIG_MCU_IMAGE=$image RIG_MCU_FLASH=$seed \
  exec sh "$(dirname "$0")/run.sh" unit "$bin_dir" "$work/uml"
