"""ctest: the Cortex-M4F image's float calibration against the host's double reference.

Passes when the image exits 0, prints status ok, and every canonical parameter is within
--tolerance of the reference in the scaled measure (mcu_image.errors: the error in counts
over the norm of that axis's row of Ka, i.e. the error in g per g the parameter causes), and
the diagonal of Ka within --tolerance relative."""

import argparse
import subprocess
import sys

sys.dont_write_bytecode = True  # keep the source tree clean
import mcu_image  # noqa: E402


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--qemu", required=True)
    parser.add_argument("--image", required=True)
    parser.add_argument("--reference", required=True)
    parser.add_argument("--tolerance", type=float, default=1e-5)
    args = parser.parse_args()

    ref_run = subprocess.run([args.reference], stdout=subprocess.PIPE, check=False)
    if ref_run.returncode != 0:
        print("the host reference failed")
        return 1
    reference = mcu_image.parse(ref_run.stdout.decode())

    status, output, mcu = mcu_image.run_image(args.qemu, args.image)
    print(output, end="")
    if status != 0 or mcu.get("status") != "ok":
        print("the image failed: exit status %d" % status)
        return 1

    failed = []
    print("%-6s %16s %20s %10s %10s" % ("", "float (M4)", "double (host)", "relative", "scaled"))
    for name, e in mcu_image.errors(mcu, reference).items():
        print("%-6s %16.9g %20.14g %10.2e %10.2e" % (name, e["mcu"], e["reference"],
                                                       e["relative"], e["scaled"]))
        diagonal = name in ("ka11", "ka22", "ka33")
        if e["scaled"] > args.tolerance or (diagonal and e["relative"] > args.tolerance):
            failed.append(name)
    insns = {p: mcu_image.instructions(mcu, mcu["ticks_" + p]) for p in ("setup", "swarm", "polish")}
    print("instructions: setup %.0f, swarm %.0f, polish %.0f, total %.0f; stack %d bytes"
          % (insns["setup"], insns["swarm"], insns["polish"], sum(insns.values()),
             mcu["stack_used"]))
    if failed:
        print("beyond %g: %s" % (args.tolerance, ", ".join(failed)))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
