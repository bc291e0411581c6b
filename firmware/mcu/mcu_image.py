"""Running the Cortex-M4F image under qemu-system-arm and reading what it prints.

Shared by check_table2.py (the ctest) and footprint.py (docs/footprint.md)."""

import struct
import subprocess

# QEMU's ARM MPS2 board with the AN386 FPGA image, semihosting on, and -icount shift=0: every
# guest instruction advances virtual time by exactly 1 ns, so the image's SysTick counts
# instructions (deterministically, independent of the host's speed).
QEMU_ARGS = ["-machine", "mps2-an386", "-cpu", "cortex-m4", "-nographic", "-monitor", "none",
             "-serial", "none", "-semihosting-config", "enable=on,target=native",
             "-icount", "shift=0"]

PARAMETERS = ["ka11", "ka12", "ka13", "ka22", "ka23", "ka33", "da1", "da2", "da3"]


def run_image(qemu, image, timeout=300):
    """Runs the image; returns (exit status, its output, its `key value` pairs)."""
    done = subprocess.run([qemu, *QEMU_ARGS, "-kernel", image], stdin=subprocess.DEVNULL,
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=timeout,
                          check=False)
    output = done.stdout.decode("utf-8", "replace")
    return done.returncode, output, parse(output)


def parse(text):
    """`key value [rendering]` lines into a dict; hex float bits become floats."""
    values = {}
    for line in text.splitlines():
        fields = line.split()
        if len(fields) < 2 or ":" in fields[0]:
            continue
        key, value = fields[0], fields[1]
        if value.startswith("0x") and len(value) == 10:
            values[key] = struct.unpack("<f", struct.pack("<I", int(value, 16)))[0]
        else:
            try:
                values[key] = int(value)
            except ValueError:
                try:
                    values[key] = float(value)
                except ValueError:
                    values[key] = value
    return values


def instructions(values, ticks):
    """SysTick ticks into instructions, by the image's own spin loop (2 instructions a turn)."""
    return ticks * 2 * values["spin_iterations"] / values["ticks_spin"]


def errors(mcu, reference):
    """Each canonical parameter's error against the reference, in two measures.

    relative: |mcu - ref| / |ref|.
    scaled:   |mcu - ref| / |row i of the reference Ka|, for Ka_ik and Da_i alike: the error
              the parameter causes in axis i's output, per g of input (Ka in counts per g,
              Da in counts), which is what the calibration is for. For the diagonal it is the
              relative error to within the ~1e-3 misalignment."""
    rows = []
    for i in range(3):
        row = [reference.get("ka%d%d" % (i + 1, k + 1), 0.0) for k in range(3)]
        rows.append(sum(x * x for x in row) ** 0.5)
    result = {}
    for name in PARAMETERS:
        ref, got = reference[name], mcu[name]
        row = rows[int(name[2]) - 1]
        difference = abs(got - ref)
        result[name] = {"mcu": got, "reference": ref,
                        "relative": difference / abs(ref) if ref else float("inf"),
                        "scaled": difference / row}
    return result
