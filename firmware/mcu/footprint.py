"""Writes docs/footprint.md from measurements of the Cortex-M4F image (`make footprint`).

Every figure in the file comes from a command this script runs:
  - flash and static RAM: arm-none-eabi-size of the image, of its baseline (the same program
    without the calibration) and of the core library; the image's linker map split by origin;
  - stack: the worst path through the call graph GCC writes with -fcallgraph-info=su (frames
    from -fstack-usage), and the high-water mark the image measures on its painted stack;
  - instructions: the image's SysTick readings around setup, swarm and polish under QEMU's
    -icount shift=0, converted with its own spin loop of known length.
"""

import argparse
import datetime
import glob
import os
import re
import subprocess
import sys

sys.dont_write_bytecode = True  # keep the source tree clean
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mcu_image  # noqa: E402

CLOCK_HZ = 168e6
FLASH_BUDGET = 64 * 1024
RAM_BUDGET = 16 * 1024
INSTRUCTION_BUDGET = 5e6
# Cortex-M4 exception entry with the FPU context (lazy stacking reserves it): 8 core words,
# 16 s-registers, FPSCR and a reserved word.
EXCEPTION_FRAME = 26 * 4


def run(command):
    return subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          check=True).stdout.decode()


def berkeley(size_tool, path):
    """text, data, bss of an image (arm-none-eabi-size, Berkeley format)."""
    line = run([size_tool, path]).splitlines()[1].split()
    return int(line[0]), int(line[1]), int(line[2])


def library_totals(size_tool, path):
    out = run([size_tool, "-t", path]).splitlines()
    total = [l for l in out if "(TOTALS)" in l][0].split()
    return int(total[0]), int(total[1]), int(total[2]), len(out) - 2


def map_input_sections(map_path):
    """(output section, bytes, source object) of every input section the linker map places in
    a flash or RAM output section."""
    flash_sections = {".vectors", ".text", ".ARM.exidx", ".ARM.extab", ".init_array"}
    output = None
    in_map = False
    entry = re.compile(r"^\s+(\S+)?\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+(\S.*)$")
    with open(map_path) as f:
        for line in f:
            if line.startswith("Linker script and memory map"):
                in_map = True
                continue
            if not in_map:
                continue
            head = re.match(r"^(\.[A-Za-z_.]+)\s", line) or re.match(r"^(\.[A-Za-z_.]+)$", line)
            if head:
                output = head.group(1)
                continue
            if output not in flash_sections | {".data", ".bss"}:
                continue
            stripped = line.rstrip("\n")
            if re.match(r"^ \.\S+$", stripped):
                continue
            m = entry.match(stripped)
            if not m or m.group(4).startswith("*") or "0x" in m.group(4):
                continue
            kind = "flash" if output in flash_sections else output
            yield kind, int(m.group(3), 16), m.group(4)


def map_by_origin(map_path):
    """Bytes of flash and of RAM the image's input sections take, by where they come from."""
    origins = {}
    for kind, size, source in map_input_sections(map_path):
        if "libpsocal_core.a" in source:
            origin = "core (libpsocal_core.a)"
        elif re.search(r"lib(c_nano|m|gcc|stdc\+\+_nano|supc\+\+_nano|c|stdc\+\+|supc\+\+)\.a",
                       source):
            origin = "C and compiler runtime (newlib-nano, libm, libgcc)"
        else:
            origin = "application (main.cpp, startup.c)"
        o = origins.setdefault(origin, {"flash": 0, "ram": 0})
        if kind in ("flash", ".data"):
            o["flash"] += size
        if kind in (".data", ".bss"):
            o["ram"] += size
    return origins


def largest_symbols(nm_tool, image, count):
    rows = []
    for line in run([nm_tool, "-S", "--size-sort", "-C", "-r", image]).splitlines():
        fields = line.split(" ", 3)
        if len(fields) == 4:
            rows.append((int(fields[1], 16), fields[2], fields[3]))
    return rows[:count]


# ---- Stack: worst path through GCC's call graph. ----

def read_callgraph(build_dir, object_dirs):
    nodes, labels, edges = {}, {}, {}
    node_re = re.compile(r'^node: \{ title: "([^"]+)" label: "([^"]*)"')
    edge_re = re.compile(r'^edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')
    files = []
    for d in object_dirs:
        files += glob.glob(os.path.join(build_dir, d, "**", "*.ci"), recursive=True)
    for path in files:
        with open(path) as f:
            for line in f:
                m = node_re.match(line)
                if m:
                    title, label = m.group(1), m.group(2)
                    parts = label.split("\\n")
                    frame = re.search(r"(\d+) bytes \((\w[\w,]*)\)", label)
                    if frame or title not in nodes:
                        nodes[title] = (int(frame.group(1)), frame.group(2)) if frame else None
                        labels[title] = parts[0]
                    continue
                m = edge_re.match(line)
                if m:
                    edges.setdefault(m.group(1), set()).add(m.group(2))
    # A function defined in one file is titled "<file>:<symbol>" there and called by its bare
    # symbol from other files; inline functions appear in several files: keep the largest frame.
    by_symbol = {}
    for title, frame in nodes.items():
        if frame is None:
            continue
        symbol = title.rsplit(":", 1)[-1]
        if symbol not in by_symbol or frame[0] > nodes[by_symbol[symbol]][0]:
            by_symbol[symbol] = title
    resolved = {}
    for source, targets in edges.items():
        resolved[source] = set()
        for target in targets:
            if nodes.get(target) is None:
                symbol = target.rsplit(":", 1)[-1]
                # Complete-object constructors and destructors (C1, D1) are aliases of the
                # base-object ones (C2, D2) that the call graph lists.
                alias = re.sub(r"([CD])1E", r"\g<1>2E", symbol)
                target = by_symbol.get(symbol, by_symbol.get(alias, target))
            resolved[source].add(target)
    return nodes, labels, resolved, len(files)


def worst_stack(nodes, labels, edges, root, indirect_targets):
    memo, unknown, dynamic, recursive = {}, set(), set(), set()

    def depth(name, active):
        if name == "__indirect_call":
            best = (0, [])
            for target in indirect_targets:
                best = max(best, depth(target, active), key=lambda x: x[0])
            return best
        if name in memo:
            return memo[name]
        if name in active:
            recursive.add(name)
            return (0, [])
        frame = nodes.get(name)
        if frame is None:
            unknown.add(labels.get(name, name).rsplit(":", 1)[-1])
            return (0, [name + " (no frame: library code)"])
        own, kind = frame
        if kind != "static":
            dynamic.add(name)
        best = (0, [])
        for callee in edges.get(name, ()):
            best = max(best, depth(callee, active | {name}), key=lambda x: x[0])
        result = (own + best[0], [labels.get(name, name) + "  [%d B]" % own] + best[1])
        memo[name] = result
        return result

    total, path = depth(root, frozenset())
    return total, path, unknown, dynamic, recursive


def short(label):
    label = re.sub(r" \[with [^\]]*\]", "", label)
    frame = re.search(r"  \[\d+ B\]$", label)
    if frame:
        return short(label[:frame.start()]) + frame.group(0)
    label = re.sub(r"\([^()]*\)( const)?", "()", label)
    return label if len(label) < 90 else label[:87] + "..."


def main():
    p = argparse.ArgumentParser()
    for a in ("size", "objdump", "qemu", "image", "baseline", "core-library", "build-dir",
              "compiler", "flags", "build-type", "output"):
        p.add_argument("--" + a, required=True)
    p.add_argument("--thermal", default="",
                   help="psocal-mcu-thermal: the thermal model's refit of a commit, timed alone")
    p.add_argument("--reference", default="",
                   help="the host's double reference (psocal-mcu-reference), for the error table")
    args = p.parse_args()
    nm_tool = re.sub(r"size$", "nm", args.size)

    image = berkeley(args.size, args.image)
    base = berkeley(args.size, args.baseline)
    core = library_totals(args.size, args.core_library)
    origins = map_by_origin(args.image + ".map")
    symbols = largest_symbols(nm_tool, args.image, 12)

    status, output, run_values = mcu_image.run_image(args.qemu, args.image)
    if status != 0 or run_values.get("status") != "ok":
        print(output)
        sys.exit("footprint: the image failed (exit status %d)" % status)
    base_status, base_output, base_values = mcu_image.run_image(args.qemu, args.baseline)
    if base_status != 0:
        print(base_output)
        sys.exit("footprint: the baseline image failed")
    thermal = None
    if args.thermal:
        t_status, t_output, thermal = mcu_image.run_image(args.qemu, args.thermal)
        if t_status != 0:
            print(t_output)
            sys.exit("footprint: the thermal refit image failed (exit status %d)" % t_status)
    insns = {k: mcu_image.instructions(run_values, run_values["ticks_" + k])
             for k in ("setup", "swarm", "polish")}
    per_tick = 2 * run_values["spin_iterations"] / run_values["ticks_spin"]
    total_insns = sum(insns.values())

    nodes, labels, edges, ci_files = read_callgraph(
        args.build_dir, ["core", os.path.join("firmware", "mcu", "CMakeFiles",
                                              "psocal-mcu-table2.dir")])
    indirect = [t for t, l in labels.items()
                if re.search(r"Calibrator<Scalar>::Cost::(evaluate|dimension)\(.*Scalar = float",
                             l) or "_GLOBAL__sub_I" in t]
    stack_main, path, unknown, dynamic, recursive = worst_stack(
        nodes, labels, edges, "reset_continue", indirect)
    handlers = [t for t in labels if re.search(r"_Handler$", t) and t != "Reset_Handler"]
    handler_depth = max((worst_stack(nodes, labels, edges, h, [])[0] for h in handlers),
                        default=0)
    stack_static = stack_main + EXCEPTION_FRAME + handler_depth

    flash_image = image[0] + image[1]
    ram_image = image[1] + image[2]
    flash_base = base[0] + base[1]
    ram_base = base[1] + base[2]

    def kib(n):
        return "%d B (%.1f KiB)" % (n, n / 1024)

    out = []
    w = out.append
    w("# Footprint of the Cortex-M4F calibration image")
    w("")
    w("Generated by `make footprint` (firmware/mcu/footprint.py) from the output of the commands")
    w("named below; do not edit by hand. %s, %s build, flags `%s`."
      % (args.compiler, args.build_type, " ".join(args.flags.split())))
    w("")
    w("The image (`firmware/mcu/`, target `psocal-mcu-table2` of the cortex-m4f preset) runs one")
    w("complete `Calibrator<float>` calibration of the seed paper's Table 2 scenario (twelve")
    w("noise-free poses `N_j = Ka u_j + Da`, held in flash) on QEMU's `mps2-an386` machine (ARM MPS2")
    w("board, AN386 FPGA image, Cortex-M4 with FPv4-SP), prints the canonical result over semihosting")
    w("and exits with its status. `ctest -R mcu` in the host preset builds it, runs it and checks it")
    w("against the host's double result.")
    w("")
    w("## Summary")
    w("")
    w("| what | measured | target |")
    w("|---|---:|---:|")
    w("| flash, whole image (text + data) | %s | %s |" % (kib(flash_image), kib(FLASH_BUDGET)))
    w("| static RAM, whole image (data + bss), swarm included | %s | %s |"
      % (kib(ram_image), kib(RAM_BUDGET)))
    w("| heap | 0 (no allocator linked; the link fails otherwise) | 0 |")
    w("| stack, measured high-water mark | %d B |  |" % run_values["stack_used"])
    w("| stack, worst path of the call graph + one exception | %d B |  |" % stack_static)
    w("| instructions, one full 12-pose calibration | %.0f | %.0f |" % (total_insns, INSTRUCTION_BUDGET))
    w("| time at 168 MHz, 1 cycle per instruction | %.1f ms |  |" % (total_insns / CLOCK_HZ * 1e3))
    w("")
    w("## Flash and static RAM")
    w("")
    w("`arm-none-eabi-size` (Berkeley): text is code and constants, data is initialised RAM")
    w("(its initial values are in flash too), bss is zeroed RAM. Flash = text + data; static")
    w("RAM = data + bss; the stack (%d B reserved by `mps2_an386.ld`) is not included."
      % run_values["stack_size"])
    w("")
    w("| image | text | data | bss | flash | static RAM |")
    w("|---|---:|---:|---:|---:|---:|")
    w("| `psocal-mcu-table2` (calibration) | %d | %d | %d | %d | %d |"
      % (image + (flash_image, ram_image)))
    w("| `psocal-mcu-baseline` (same program, no calibration) | %d | %d | %d | %d | %d |"
      % (base + (flash_base, ram_base)))
    w("| difference: what the float calibration costs | %d | %d | %d | %d | %d |"
      % (image[0] - base[0], image[1] - base[1], image[2] - base[2], flash_image - flash_base,
         ram_image - ram_base))
    w("| `libpsocal_core.a`, all %d objects (float and double, before --gc-sections) | %d | %d | %d | %d | %d |"
      % (core[3], core[0], core[1], core[2], core[0] + core[1], core[1] + core[2]))
    w("")
    w("The image's sections by origin (its linker map, `psocal-mcu-table2.elf.map`); the core's")
    w("share is what `--gc-sections` keeps of it (the float calibration only):")
    w("")
    w("| origin | flash | static RAM |")
    w("|---|---:|---:|")
    for origin in sorted(origins):
        w("| %s | %d | %d |" % (origin, origins[origin]["flash"], origins[origin]["ram"]))
    w("")
    w("Largest symbols (`arm-none-eabi-nm -S --size-sort -C`):")
    w("")
    w("| bytes | type | symbol |")
    w("|---:|---|---|")
    for size, kind, name in symbols:
        w("| %d | %s | `%s` |" % (size, kind, short(name)))
    w("")
    w("## Heap")
    w("")
    w("None, proved at link time: every allocator entry point (malloc, free, calloc, realloc,")
    w("memalign and their reentrant `_r` forms, every operator new and delete) is wrapped with")
    w("`--wrap`, so a reference fails the link; the image links no system-call stubs, so `_sbrk`")
    w("is undefined too; and `tests/bench/check_no_heap.cmake` scans the linked image's symbols and")
    w("fails the build if any allocator is defined or referenced.")
    w("")
    w("## Stack")
    w("")
    w("Two figures:")
    w("")
    w("- **Measured**: the reset handler fills the stack with a pattern before `main`; after the")
    w("  calibration the image reports how much of it was overwritten: **%d B** for this run"
      % run_values["stack_used"])
    w("  (the baseline image, without the calibration: %d B)." % base_values["stack_used"])
    w("- **Static bound**: GCC's `-fstack-usage` frames on its `-fcallgraph-info=su` call graph")
    w("  (%d `.ci` files: the core and the image), worst path from `reset_continue`: **%d B**, plus"
      % (ci_files, stack_main))
    w("  one exception (%d B frame with the FPU context, and the deepest handler, %d B): **%d B**."
      % (EXCEPTION_FRAME, handler_depth, stack_static))
    w("")
    w("Worst path (frame bytes of each function):")
    w("")
    w("```")
    for step in path:
        w(short(step))
    w("```")
    w("")
    w("Limits of the static bound: indirect calls are resolved to the image's only indirect")
    w("targets (`Calibrator<float>::Cost::evaluate` / `dimension`, the swarm's `Objective`, and the")
    w("static constructors run by the reset handler); functions of newlib-nano, libm and libgcc")
    w("have no `.su` file and count 0 (%s); "
      % (", ".join(sorted(short(u) for u in unknown)) or "none reached"))
    w("frames that are not static: %s; recursion: %s."
      % (", ".join(sorted(short(labels.get(d, d)) for d in dynamic)) or "none",
         ", ".join(sorted(recursive)) or "none"))
    w("")
    w("## Instructions")
    w("")
    w("QEMU does not model the DWT cycle counter, and Debian's QEMU ships no instruction-counting")
    w("plugin. The image therefore runs under `-icount shift=0`, where every guest instruction")
    w("advances QEMU's virtual clock by exactly 1 ns, and reads SysTick (processor clock, free")
    w("running, wraps counted by its interrupt) around each phase. The conversion is measured, not")
    w("assumed: the image first times a loop of exactly %d instructions (`subs; bne`, %d turns),"
      % (2 * run_values["spin_iterations"], run_values["spin_iterations"]))
    w("which takes %d ticks: %.3f instructions per tick (SysTick at the board's 25 MHz)."
      % (run_values["ticks_spin"], per_tick))
    w("The count is deterministic (it does not depend on the host) and exact to one tick,")
    w("%.0f instructions, per phase." % per_tick)
    w("")
    w("| phase | instructions | at 168 MHz, 1 cycle/instruction |")
    w("|---|---:|---:|")
    labels_phase = {"setup": "setup (`CalibrationProblem::set`, `Calibrator::start`)",
                    "swarm": "swarm (%d iterations of %d particles; ends with the gauge and the polish's start)"
                             % (run_values["swarm_iterations"], 20),
                    "polish": "polish (%d Levenberg-Marquardt iterations; canonical gauge)"
                              % run_values["polish_iterations"]}
    for k in ("setup", "swarm", "polish"):
        w("| %s | %.0f | %.2f ms |" % (labels_phase[k], insns[k], insns[k] / CLOCK_HZ * 1e3))
    w("| **total** (%d cost evaluations) | **%.0f** | **%.2f ms** |"
      % (run_values["evaluations"], total_insns, total_insns / CLOCK_HZ * 1e3))
    w("")
    w("Instructions are not cycles: on a Cortex-M4 loads and taken branches take 2-3 cycles,")
    w("`vdiv.f32` and `vsqrt.f32` 14, and flash wait states add more on a real part (an STM32F4 at")
    w("168 MHz hides most behind its ART accelerator). At 1.5 cycles per instruction the total is")
    w("%.1f ms. QEMU's instruction count includes every instruction the CPU executes in the"
      % (total_insns * 1.5 / CLOCK_HZ * 1e3))
    w("phase, the SysTick wrap interrupt included (it fires once per %d ticks)." % (1 << 24))
    w("")
    if thermal is not None:
        refit = mcu_image.instructions(thermal, thermal["ticks_extend"])
        step_max = mcu_image.instructions(thermal, thermal["ticks_step_max"])
        steps_total = mcu_image.instructions(thermal, thermal["ticks_steps_total"])
        t_per_tick = 2 * thermal["spin_iterations"] / thermal["ticks_spin"]
        if thermal.get("stepped_identical") != 1:
            sys.exit("footprint: the stepped refit's model differs from extend()'s")
        w("## The thermal model's refit")
        w("")
        w("`psocal-mcu-thermal` (the same `main.cpp` with `PSOCAL_MCU_THERMAL_REFIT`) times the")
        w("refit a commit makes when a thermal model is stored: a calibration added to a stored")
        w("model of seven and the model fitted again to the %d, with the held-out choice of each"
          % thermal["points"])
        w("parameter's order (the scale's order chosen: %d), in double on the single-precision FPU"
          % thermal["order_ka11"])
        w("(libgcc's soft double). Once in one call (`firmware::extend`), and as the unit runs it:")
        w("`ThermalStore::begin_refit` places the point in the store's copy of the record (in the")
        w("commit's poll), `step_refit` fits a step a poll (`ThermalFit`: one point's share of one")
        w("order of one parameter), checks the result in a step of its own, and `store_fitted`")
        w("seals it for the write. The stepped model is compared with `extend()`'s bit for bit")
        w("(identical: %s). Measured as above (%.3f instructions a tick):"
          % ("yes" if thermal["stepped_identical"] == 1 else "no", t_per_tick))
        w("")
        w("| work | instructions | at 168 MHz, 1 cycle/instruction | polls of the 50000 bound |")
        w("|---|---:|---:|---:|")
        w("| `extend()` in one call: %d points, orders 0..3 by leave-one-out | %.0f | %.2f ms | %.0f |"
          % (thermal["points"], refit, refit / CLOCK_HZ * 1e3, refit / 50000.0))
        w("| stepped: all %d steps (begin, fit, check, seal) | %.0f | %.2f ms | %d polls |"
          % (thermal["steps"] + 2, steps_total, steps_total / CLOCK_HZ * 1e3, thermal["steps"] + 2))
        w("| stepped: the longest step | %.0f | %.3f ms | %.2f |"
          % (step_max, step_max / CLOCK_HZ * 1e3, step_max / 50000.0))
        w("")
        longest = {thermal["steps"] - 1: "the check of the fitted record (its decode and `check()`)",
                   0: "the begin (the point placed)",
                   thermal["steps"] + 1: "the seal (the record's CRC)"}.get(
                       thermal["step_max_at"], "a step of the fit (step %d)" % thermal["step_max_at"])
        w("The steps re-read the points from the record's bytes each time, which is what the")
        w("stepped total adds to the one-shot fit; the longest step is %s. Stack measured %d B."
          % (longest, thermal["stack_used"]))
        w("")
    w("## Result of the run")
    w("")
    w("Canonical parameters printed by the image (float, exact bits decoded):")
    w("")
    w("| parameter | float (Cortex-M4) |")
    w("|---|---:|")
    for name in mcu_image.PARAMETERS:
        w("| %s | %.9g |" % (name, run_values[name]))
    w("")
    w("Errors against the host's double calibration of the same (float) counts, with the same")
    w("seed and configuration (`psocal-mcu-reference`). Two measures: *relative*, |float - double|")
    w("/ |double|; and *scaled*, |float - double| over the norm of that axis's row of Ka, for Ka_ik")
    w("and Da_i alike: the error the parameter causes in axis i's output, in g per g of input,")
    w("which is what a calibration is for. The off-diagonal terms are about 1e-3 of the diagonal,")
    w("so float's resolution of the residual (about 6e-8 of the diagonal) is already 6e-5 of them:")
    w("relative 1e-5 on them is out of float's reach, and the test (`ctest -R mcu.table2`,")
    w("`firmware/mcu/check_table2.py`) holds every parameter to 1e-5 scaled and the diagonal to")
    w("1e-5 relative.")
    w("")
    reference = None
    if args.reference:
        ref_run = subprocess.run([args.reference], stdout=subprocess.PIPE, check=True)
        reference = mcu_image.parse(ref_run.stdout.decode())
    if reference:
        errs = mcu_image.errors(run_values, reference)
        w("| parameter | float (Cortex-M4) | double (host) | relative | scaled |")
        w("|---|---:|---:|---:|---:|")
        for name in mcu_image.PARAMETERS:
            e = errs[name]
            w("| %s | %.9g | %.14g | %.1e | %.1e |"
              % (name, e["mcu"], e["reference"], e["relative"], e["scaled"]))
        w("")
        w("Worst: %.1e scaled, %.1e relative on the diagonal, %.1e relative on Da, %.1e relative"
          % (max(e["scaled"] for e in errs.values()),
             max(errs[n]["relative"] for n in ("ka11", "ka22", "ka33")),
             max(errs[n]["relative"] for n in ("da1", "da2", "da3")),
             max(errs[n]["relative"] for n in ("ka12", "ka13", "ka23"))))
        w("on the off-diagonal terms. The double run took %d swarm and %d polish iterations, the"
          % (reference["swarm_iterations"], reference["polish_iterations"]))
        w("float run %d and %d." % (run_values["swarm_iterations"], run_values["polish_iterations"]))
    else:
        w("| parameter | float (Cortex-M4) |")
        w("|---|---:|")
        for name in mcu_image.PARAMETERS:
            w("| %s | %.9g |" % (name, run_values[name]))
        w("")
        w("(Run through `make footprint` for the comparison with the double reference.)")
    w("")
    with open(args.output, "w") as f:
        f.write("\n".join(out))
    print("wrote %s" % args.output)
    print("\n".join(out[:20]))


if __name__ == "__main__":
    main()
