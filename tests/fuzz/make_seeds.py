#!/usr/bin/env python3
"""Writes the seed corpora of tests/fuzz/corpus from real traffic and files: a candump -l log
and a column recording from psocal-sim, the shipped psocald.json, frames of that log for the
codec, and action scripts for the application and storage targets (their byte layouts are
those the harnesses read). Usage: make_seeds.py PSOCAL_SIM_BINARY SOURCE_DIR"""
import hashlib
import os
import struct
import subprocess
import sys
import tempfile

sim, source = sys.argv[1], sys.argv[2]
corpus = os.path.join(source, "tests", "fuzz", "corpus")


def put(target, data):
    os.makedirs(os.path.join(corpus, target), exist_ok=True)
    name = hashlib.sha1(data).hexdigest()
    with open(os.path.join(corpus, target, name), "wb") as f:
        f.write(data)


with tempfile.TemporaryDirectory() as tmp:
    log = os.path.join(tmp, "fw.log")
    subprocess.run([sim, "firmware", "--node", "3", "--log", log, "--json"], check=True,
                   stdout=subprocess.DEVNULL)
    stream = os.path.join(tmp, "s.txt")
    subprocess.run([sim, "stream", "--out", stream, "--seed", "2"], check=True,
                   stdout=subprocess.DEVNULL)
    lines = open(log).read().splitlines()
    rows = open(stream).read().splitlines()

# candump: the node byte, then log excerpts (the start, the commands and answers, a late part).
others = [l for l in lines if "#" in l and l.split()[2][:2] != "10"]
put("candump", b"\x03" + "\n".join(lines[:200]).encode() + b"\n")
put("candump", b"\x03" + "\n".join(others[:300] + lines[5000:5100]).encode() + b"\n")
put("candump", b"\x03" + "\n".join(lines[-150:]).encode() + b"\n")

# recording: header and a stretch of samples; the same with a column map and commas.
put("recording", "\n".join(rows[:300]).encode() + b"\n")
data_rows = [r for r in rows if not r.startswith("#")]
put("recording", ("map t,x,y,z\n" + "\n".join(r.replace(" ", ",") for r in data_rows[:200])).encode())
put("recording", ("map t,_,z,y,x\n" + "\n".join(
    f"{r.split()[0]} 0 {r.split()[3]} {r.split()[2]} {r.split()[1]}" for r in data_rows[100:250])).encode())

# daemon_config: the shipped file.
put("daemon_config", open(os.path.join(source, "firmware", "linux", "dist", "psocald.json"), "rb").read())

# codec: the first frames of each identifier in the log (identifier, length, payload), as the harness reads it.
seen = {}
for l in lines:
    ident, payload = l.split()[2].split("#")
    seen[ident] = seen.get(ident, 0) + 1
    if seen[ident] > 3:  # a few of each identifier
        continue
    body = bytes.fromhex(payload)
    put("codec", struct.pack("<HB", int(ident, 16), len(body)) + body.ljust(8, b"\0"))

# calibrator: the schedule's poses, as plausible counts (flags 0), and with hostile ones.
put("calibrator", bytes([0, 12]) + bytes(24 * 2) + bytes([30, 30, 1, 2, 3, 4]))
put("calibrator", bytes([4, 14]) + bytes(28 * 2) + bytes([30, 30, 1, 2, 3, 4]))
put("calibrator", bytes([2, 12]) + bytes([2, 0, 0x80] * 36) + bytes([30, 30, 0, 0, 0, 0]))

# storage: slots erased or holding plausible records, then store / revert / erase / reboot.
plausible_record = bytes([0]) + bytes(6 * 3 + 3 * 3 + 2 + 2)  # raw=0: near-nominal fields
STORE, REVERT, ERASE, REBOOT = 0, 1, 2, 3
def op(code, mode=0, at=0, record=b""):
    return bytes([code, mode, at]) + record
put("storage", bytes([0, 0]) + op(STORE, record=plausible_record) + op(REBOOT) +
    op(STORE, record=plausible_record) + op(REVERT) + op(REBOOT) + op(ERASE) + op(REBOOT))
put("storage", bytes([1]) + plausible_record + bytes(4) + bytes([0]) +
    op(STORE, 2, 70, plausible_record) + op(REBOOT, 1) + op(STORE, record=plausible_record) +
    op(REBOOT))
put("storage", bytes([1]) + plausible_record + bytes([5, 0, 0, 0]) + bytes([1]) +
    plausible_record + bytes([6, 0, 0, 0]) + op(REVERT, 2, 9) + op(REBOOT) + op(ERASE, 1) + op(REBOOT))

# app: actions of the harness (app_fuzz.cpp): 0 = 1 + (arg >> 4) gates at schedule pose
# arg % 12; 6 = clock step; 7 = interlock; 8 = authorise; 9 = storage faults; 10 = reboot;
# 11 = operator command (0 start, 1 commit, 2 abort, 3 read, 4 revert, 5 reset).
def poses():
    out = b""
    for k in range(12):
        out += bytes([0, 0xF0 | k])
    return out + bytes([0, 0xF0]) + bytes([6, 10, 0]) * 60
self_calibration = bytes([0]) + poses()
commanded = bytes([11, 0]) + poses()
put("app", self_calibration)
put("app", self_calibration + commanded + bytes([7, 11, 1, 7, 10, 0]) + bytes([6, 0x10, 0x27]))
put("app", self_calibration + commanded + bytes([8, 11, 1]) + commanded + bytes([8, 11, 1]) +
    bytes([8, 11, 4, 10, 0, 7, 11, 5, 10, 0]))
put("app", self_calibration + bytes([9, 2, 40]) + commanded + bytes([7, 11, 1, 9, 0, 11, 1, 10, 0]))
put("app", self_calibration + bytes([9, 4, 10, 0, 9, 0]) + commanded + bytes([7, 11, 1, 10, 0]))
# Crafted slots (docs/firmware.md's layout; fill_slots adds the CRC): the previous record at
# counter 5, the active one half the counter range above it, so a revert writes counter 6
# (one above the active one would not be newer). Reads fail while the revert is written:
# its write lands unverified, and the boot after it must find counter 6.
def record(counter, scale):
    ka = [scale, -262.0, -692.0, scale + 3000.0, -268.0, scale + 3900.0]  # upper triangle
    return (struct.pack("<IHHII", 0x31435350, 2, 148, counter, 0) + struct.pack("<6d", *ka) +
            struct.pack("<3d", -3083.2, 11723.0, 6015.5) + struct.pack("<9f", *[20.0] * 9) +
            struct.pack("<ff", 150.0, 12.0) + bytes([0, 12, 0, 0]) +
            struct.pack("<ff", float("nan"), float("nan")) + bytes(4))
put("app", bytes([3]) + record(5, 5.6392e5) + record(0x80000004, 5.6410e5) +
    bytes([9, 4, 7, 11, 4]) + bytes([6, 10, 0]) * 4 + bytes([9, 0, 7, 10, 0]))

# slcan: the lines the host side writes to the unit's UART (slcand's set-up "C", "S6", "O",
# then frames of the log as "tiiildd.."), as raw-byte actions of the harness (slcan_fuzz.cpp:
# action 0, a length, bytes with the top bit set pass unchanged); then receive() calls
# (action 3), a send (4) and a flush (6).
def slcan_line(candump_line):
    ident, payload = candump_line.split()[2].split("#")
    return "t%03X%d%s\r" % (int(ident, 16), len(payload) // 2, payload.upper())
def raw(text):
    out = b""
    data = text.encode()
    for i in range(0, len(data), 47):
        part = data[i:i + 47]
        out += bytes([0, len(part)]) + bytes(b | 0x80 for b in part)
    return out
receive = bytes([3, 19])
setup = raw("C\rS6\rO\r") + receive
frames = "".join(slcan_line(l) for l in lines[:40])
put("slcan", setup + b"".join(raw(frames[i:i + 47]) + receive for i in range(0, len(frames), 47)))
put("slcan", setup + raw("V\rN\rF\rZ0\r") + receive + raw("".join(slcan_line(l) for l in others[:30])) +
    receive * 8 + bytes([4, 1, 0x03, 0x01, 8]) + bytes(range(8)) + bytes([6]) + raw("C\r") + receive)
put("slcan", raw(frames[:200]) + receive * 4 + setup + raw(frames[:200].lower()) + receive * 8)
# The same frames as checked lines (action 2: identifier, length, data, style bits: lower-case
# hex, a timestamp, \r\n), each of which must decode to its frame.
def checked(candump_line, style):
    ident, payload = candump_line.split()[2].split("#")
    body = bytes.fromhex(payload)
    return bytes([2]) + struct.pack("<HB", int(ident, 16), len(body)) + body + bytes([style, 0x34, 0x12])
put("slcan", setup + b"".join(checked(l, i % 8) for i, l in enumerate(lines[:24] + others[:24])))
