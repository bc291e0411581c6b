#!/usr/bin/env python3
"""ctest of the unit image (psocal-mcu-app) under qemu-system-arm, driven over its SLCAN UART.

  check_app.py --qemu Q --image ELF --frontend-log BIN --work DIR scenario
    unit        garbage on the serial line, power-up self-calibration, power cycle with the
                record self-checked (and the temperature frame following the MPS2 stand-in's
                file), CAN-triggered recalibration, commit refused then allowed by
                challenge-response, read_parameters, revert, abort, a flash that refuses to
                erase, factory reset
    seed        a flash with records 1 and 2 (two power-up self-calibrations, the second
                forced by the strap, of the aged sensor), left as DIR/flash.bin for the rig
    powerloss   seeds a flash as `seed` does (or takes the one --seeded names), then
                N trials: power lost at a random flash operation (erase part or program unit)
                of a commit, or the emulator SIGKILLed at a random moment of it; the next boot
                must have the previous record or the new one active, never neither; the
                trials are independent and run on --parallel emulators at once (default 2),
                each with a work directory, flash image and UART socket of its own
Exit status 0 when every check passed. Prints `rig:`-style lines and the measured figures."""

import argparse
import os
import random
import shutil
import struct
import subprocess
import sys
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from mcu_unit import Unit  # noqa: E402

KEY = bytes(range(32))
failures = 0


def check(what, condition):
    global failures
    print(("ok   " if condition else "FAIL ") + what, flush=True)
    if not condition:
        failures += 1
    return condition


def make_logs(frontend_log, work, node):
    poses = os.path.join(work, "poses.log")
    aged = os.path.join(work, "aged.log")
    # 1.5 s at each pose, 0.5 s turns: 2400 frames, half the rig's, for a quicker test.
    quick = ["--dwell", "1.5", "--turn", "0.5"]
    subprocess.run([frontend_log, "-n", str(node), "-i", "can0", "-o", poses, *quick],
                   check=True)
    subprocess.run([frontend_log, "-n", str(node), "-i", "can0", "-o", aged, *quick,
                    "--scale-change", "0.01"], check=True)
    return poses, aged


def boot(options, work, args=()):
    key_file = os.path.join(work, "device.key")
    if not os.path.exists(key_file):
        with open(key_file, "w") as f:
            f.write(KEY.hex() + "\n")
    unit = Unit(options.qemu, options.image, work, key_file=key_file, args=args).start()
    return unit, unit.report("boot", timeout=15)


def self_calibrate(unit, poses):
    mark = unit.mark()
    unit.replay(poses)
    return unit.report("state", lambda v: v["to"] == 1 and v["record"] > 0, timeout=90,
                       since=mark)


def scenario_unit(options, work, poses, aged):
    unit, booted = boot(options, work)
    check("blank flash: boots into a self-calibration (collecting), no record",
          booted is not None and booted["state"] == 2 and booted["record"] == 0)
    check("the device key and the entropy source are there", booted and booted["key"] == 32
          and booted["entropy"] == 1)

    # Garbage on the line, before and after opening the channel.
    before = len(unit.replies)
    unit.send(0x203, bytes(8))  # a frame while closed
    replies = unit.wait_replies(before + 1)
    check("a frame while the channel is closed is refused (BEL)", replies[before:] == [b"\a"])
    check("C, S6, O answered CR", unit.open_channel()[before + 1:] == [b"\r"] * 3)
    before = len(unit.replies)
    garbage = [b"t12\r", b"Q\r", b"x" * 50 + b"\r", b"T12345678100\r", b"r1230\r",
               b"t1238GG\r", b"\x00\xff\x10\x80\r", b"Z1\r"]
    unit.write(b"".join(garbage))
    replies = unit.wait_replies(before + len(garbage))
    check("each garbage line refused with BEL", replies[before:] == [b"\a"] * len(garbage))
    ack = unit.command("status", 1)
    check("the unit still answers commands after the garbage", ack is not None and ack[0] == 0)
    mark = unit.mark()
    counters = unit.report("slcan", lambda v: v["refused"] >= len(garbage) + 1, timeout=5,
                           since=mark)
    check("garbage counted: bad syntax, unknown, overlong, unsupported, while closed",
          counters is not None and counters["bad_syntax"] >= 2 and counters["unknown"] >= 3
          and counters["overlong"] == 1 and counters["unsupported"] == 2
          and counters["while_closed"] == 1)

    t0 = time.monotonic()
    stored = self_calibrate(unit, poses)
    check("power-up self-calibration stored as record 1", stored is not None
          and stored["record"] == 1)
    print("self-calibration: %.1f s" % (time.monotonic() - t0))
    calibration = unit.last("calibration")
    if calibration:
        print("calibration: %d polls, %d instructions" % (calibration["polls"],
                                                           calibration["instructions"]))
    unit.kill()

    # This power-on has the MPS2 temperature stand-in: a host file of millidegrees C.
    chip = os.path.join(work, "chip-temperature")
    with open(chip, "w") as f:
        f.write("23450\n")
    unit, booted = boot(options, work, ["temperature=" + chip])
    check("power cycle: record 1 active at boot, calibrated, idle, with a temperature sensor",
          booted is not None and booted["record"] == 1 and booted["calibrated"] == 1
          and booted["state"] == 1 and booted["temperature"] == 1)
    first = unit.report("first_output", timeout=5)
    check("first calibrated output reported", first is not None)
    if first:
        print("power-up to first calibrated output: %d instructions" % first["instructions"])
    unit.open_channel()
    beat = unit.heartbeat()
    check("heartbeat: idle, calibration valid, record 1",
          beat is not None and beat["state"] == "idle" and beat["flags"] & 1 and beat["record"] == 1)
    reading = unit.temperature()
    check("temperature frame (0x60n): 23.45 C read from the stand-in, state ok",
          reading is not None and reading["celsius"] == 23.45 and reading["state"] == 0)
    with open(chip + ".new", "w") as f:
        f.write("-5250\n")
    os.replace(chip + ".new", chip)
    # The unit re-reads the file at each reading (1 Hz): the next different one.
    reading = unit.temperature(lambda d: d[0:2] != struct.pack("<h", 2345), timeout=5)
    check("... and it follows the stand-in: -5.25 C", reading is not None
          and reading["celsius"] == -5.25 and reading["state"] == 0)

    ack = unit.command("start", 2)
    check("start_calibration acknowledged", ack is not None and ack[0] == 0)
    mark = unit.mark()
    unit.replay(aged)
    waiting = unit.report("state", lambda v: v["to"] == 4, timeout=90, since=mark)
    check("CAN-triggered recalibration awaits commit", waiting is not None)
    ack = unit.command("commit", 3)
    check("commit without unlock refused (not_authorised)", ack is not None and ack[0] == 4)
    pending = unit.results(4, pending=True)
    check("the pending result read back (ten result frames)", pending is not None)
    mark = unit.mark()
    ack = unit.authorised("commit", 5, KEY, subject=pending or bytes(80))
    check("commit by challenge-response bound to that result (HMAC-SHA-256 by the host): ok",
          ack is not None and ack[0] == 0)
    stored = unit.report("state", lambda v: v["to"] == 1 and v["record"] == 2, timeout=5,
                         since=mark)
    check("record 2 active after the commit", stored is not None)
    since = unit.frame_mark()
    ack = unit.command("read_parameters", 7)
    time.sleep(0.5)
    items = {ident for _, ident, _ in unit.frames[since:] if 0x400 <= ident < 0x4A0}
    check("read_parameters: ten result frames", ack is not None and ack[0] == 0
          and len(items) == 10)
    unit.kill()

    unit, booted = boot(options, work)
    check("power cycle: record 2 active, record 1 previous",
          booted is not None and booted["record"] == 2 and booted["previous"] == 1)
    unit.open_channel()
    mark = unit.mark()
    ack = unit.authorised("revert", 8, KEY)
    check("revert by challenge-response: ok", ack is not None and ack[0] == 0)
    beat = unit.heartbeat(since=unit.frame_mark())
    check("after revert the record counter moved on (record 3, the old calibration)",
          beat is not None and beat["record"] == 3)

    ack = unit.command("start", 11)
    ack = unit.command("abort", 12)
    check("abort of a started calibration: ok", ack is not None and ack[0] == 0)
    beat = unit.heartbeat(since=unit.frame_mark())
    check("after abort: idle with record 3", beat is not None and beat["state"] == "idle"
          and beat["record"] == 3)
    unit.kill()

    unit, booted = boot(options, work, ["flashfail=1"])
    unit.open_channel()
    ack = unit.authorised("factory_reset", 13, KEY)
    check("a flash that refuses to erase: factory_reset answered storage_error",
          ack is not None and ack[0] == 8)
    beat = unit.heartbeat(since=unit.frame_mark())
    check("... and the active record stays in use", beat is not None and beat["flags"] & 1
          and beat["record"] == 3)
    unit.kill()

    unit, booted = boot(options, work)
    unit.open_channel()
    ack = unit.authorised("factory_reset", 16, KEY)
    check("factory_reset by challenge-response: ok", ack is not None and ack[0] == 0)
    unit.kill()
    unit, booted = boot(options, work)
    check("after factory reset the unit boots with no record (self-calibration)",
          booted is not None and booted["record"] == 0 and booted["state"] == 2)
    polls = unit.last("polls")
    unit.kill()
    return polls


def scenario_seed(options, work, poses, aged):
    # Two power-up self-calibrations, the second forced by the strap and of the aged sensor,
    # so records 1 and 2 hold different calibrations.
    for record, args, log in ((1, [], poses), (2, ["strap=1"], aged)):
        unit, booted = boot(options, work, args)
        unit.open_channel()
        stored = self_calibrate(unit, log)
        check("setup: record %d" % record, stored is not None and stored["record"] == record)
        unit.kill()


def powerloss_trial(options, work, poses, template, trial, at, delay):
    """One trial in its own work directory (its flash image, UART socket and key); returns
    (outcome, its line)."""
    shutil.copy(template, os.path.join(work, "flash.bin"))
    injected = delay is None
    args = ["strap=1"] + (["powerloss=%d" % at] if injected else [])
    unit, booted = boot(options, work, args)
    unit.open_channel()
    mark = unit.mark()
    unit.replay(poses)
    if injected:
        lost = unit.report("powerloss", timeout=90, since=mark)
        unit.wait_exit(5)
        how = "at flash operation %d (%s)" % (at, lost["word"] if lost else "?")
        tested = lost is not None
    else:
        solving = unit.report("state", lambda v: v["to"] == 3, timeout=90, since=mark)
        # The solve is a few hundred ms; the commit's erase 250 ms after it.
        time.sleep(delay)
        how = "SIGKILL %.2f s after the solve began" % delay
        tested = solving is not None
        if solving is None:
            how += " (solve not seen)"
    # A trial whose loss did not come during the commit (no powerloss report, no solve seen)
    # tested nothing: it is counted apart ("untested") and fails the test.
    unit.kill()
    unit, booted = boot(options, work)
    record = booted["record"] if booted else -1
    outcome = "previous" if record == 2 else "new" if record == 3 else "lost"
    if not tested:
        outcome = "untested"
    unit.kill()
    return outcome, "trial %2d: power lost %s -> boot: record %d active (%s)" % (
        trial + 1, how, record, outcome)


def scenario_powerloss(options, work, poses, aged):
    rng = random.Random(options.seed)
    # The commit under test (record 3) erases and programs the slot of record 1 while
    # record 2 is active: the seed's flash (made here, or by the seed scenario before).
    template = os.path.join(work, "flash-template.bin")
    if options.seeded:
        shutil.copy(options.seeded, template)
    else:
        scenario_seed(options, work, poses, aged)
        shutil.copy(os.path.join(work, "flash.bin"), template)
    operations = 64 + 37  # erase parts and program units of one commit (148-byte record)
    # Each trial's loss, drawn up front so a seed gives the same trials however many
    # emulators run them: every fourth trial a real SIGKILL at a random moment (a delay),
    # the others power lost at a random flash operation.
    plans = []
    for trial in range(options.trials):
        at = rng.randint(1, operations)
        delay = rng.uniform(0.0, 1.5) if trial % 4 == 3 else None
        plans.append((trial, at, delay))
    # The trials are independent: `--parallel` emulators run them at once, each in a work
    # directory of its own.
    workers = max(1, options.parallel)
    queue = list(plans)
    lock = threading.Lock()
    results = {}

    def worker(index):
        own = os.path.join(work, "trials-%d" % index)
        os.makedirs(own, exist_ok=True)
        while True:
            with lock:
                if not queue:
                    return
                trial, at, delay = queue.pop(0)
            try:
                results[trial] = powerloss_trial(options, own, poses, template, trial, at,
                                                 delay)
            except Exception as error:  # noqa: BLE001 -- reported as a lost trial
                results[trial] = ("lost", "trial %2d: error %r" % (trial + 1, error))
            with lock:
                print(results[trial][1], flush=True)

    threads = [threading.Thread(target=worker, args=(i,)) for i in range(workers)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    outcomes = {"previous": 0, "new": 0, "lost": 0, "untested": 0}
    for trial in range(options.trials):
        outcomes[results.get(trial, ("lost", ""))[0]] += 1
    check("%d power losses during a commit: the previous record never lost (%s)"
          % (options.trials, ", ".join("%s %d" % kv for kv in outcomes.items())),
          outcomes["lost"] == 0 and outcomes["untested"] == 0
          and len(results) == options.trials)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--qemu", required=True)
    parser.add_argument("--image", required=True)
    parser.add_argument("--frontend-log", required=True)
    parser.add_argument("--work", required=True)
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--seed", type=int, default=12)
    parser.add_argument("--seeded", help="powerloss: start from this flash of records 1 and "
                        "2 (left by the seed scenario) instead of seeding one")
    parser.add_argument("--parallel", type=int, default=2,
                        help="power-loss trials run by this many emulators at once")
    parser.add_argument("scenario", choices=["unit", "seed", "powerloss"])
    options = parser.parse_args()
    shutil.rmtree(options.work, ignore_errors=True)
    os.makedirs(options.work)
    poses, aged = make_logs(options.frontend_log, options.work, 3)
    t0 = time.monotonic()
    scenario = {"unit": scenario_unit, "seed": scenario_seed,
                "powerloss": scenario_powerloss}[options.scenario]
    scenario(options, options.work, poses, aged)
    print("%s: %.1f s, %d failure(s)" % (options.scenario, time.monotonic() - t0, failures))
    return 0 if failures == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
