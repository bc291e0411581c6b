#!/usr/bin/env python3
"""Runs clang-tidy over the project sources of a compile_commands.json.

Usage: clang_tidy.py CLANG_TIDY BUILD_DIR SOURCE_DIR FOLDER... [--jobs N]

Checks every translation unit whose source lies under one of the FOLDERs (relative to
SOURCE_DIR), once each: a source compiled into two targets is checked with the first target's
command. Headers under SOURCE_DIR's core/, firmware/ and hal/ are checked where they are
included. The check set is the .clang-tidy of SOURCE_DIR. Exits 1 on any finding.
"""
import json
import os
import re
import resource
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor


def main(argv):
    jobs = 1
    if "--jobs" in argv:
        i = argv.index("--jobs")
        jobs = int(argv[i + 1])
        del argv[i:i + 2]
    if len(argv) < 5:
        print(__doc__, file=sys.stderr)
        return 2
    clang_tidy, build_dir, source_dir = argv[1], argv[2], os.path.realpath(argv[3])
    folders = [os.path.join(source_dir, f.strip("/")) + "/" for f in argv[4:]]
    with open(os.path.join(build_dir, "compile_commands.json")) as f:
        database = json.load(f)
    chosen, seen = [], set()
    for entry in database:
        path = os.path.realpath(os.path.join(entry["directory"], entry["file"]))
        if path in seen or not any(path.startswith(folder) for folder in folders):
            continue
        seen.add(path)
        chosen.append(dict(entry, file=path))
    if not chosen:
        print("no translation unit under " + " ".join(argv[4:]), file=sys.stderr)
        return 2
    # Lint is not timing-sensitive; the rig's emulators beside it are.
    os.nice(10)
    header_filter = "^" + re.escape(source_dir) + "/(core|firmware|hal)/"
    with tempfile.TemporaryDirectory() as scratch:
        with open(os.path.join(scratch, "compile_commands.json"), "w") as f:
            json.dump(chosen, f)
        # gcc's -Wconversion leaves out signedness, clang's covers it: -Wno-sign-conversion keeps
        # one rule for both (as cmake/warnings.cmake does for the clang builds).
        base = [clang_tidy, "-p", scratch, "--quiet", "--header-filter=" + header_filter,
                "--config-file=" + os.path.join(source_dir, ".clang-tidy"),
                "--extra-arg=-Wno-sign-conversion", "--extra-arg=-Wno-unknown-warning-option"]

        def run(entry):
            result = subprocess.run(base + [entry["file"]], stdout=subprocess.PIPE,
                                    stderr=subprocess.STDOUT, text=True)
            return entry["file"], result.returncode, result.stdout

        failed = 0
        with ThreadPoolExecutor(max_workers=jobs) as pool:
            for path, code, output in pool.map(run, chosen):
                name = os.path.relpath(path, source_dir)
                # clang-tidy prints "N warnings generated." and the count of suppressed ones
                # on stderr even with --quiet; only findings and errors are shown.
                lines = [l for l in output.splitlines()
                         if not re.match(r"^\d+ (warnings?|errors?)( and \d+ errors?)? generated\.$", l)]
                if code != 0 or any(": warning: " in l or ": error: " in l for l in lines):
                    failed += 1
                    print("\n".join(lines))
                    print("clang-tidy: findings in " + name, flush=True)
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    print("clang-tidy: %d of %d translation units with findings (%.0f s CPU)"
          % (failed, len(chosen), usage.ru_utime + usage.ru_stime))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
