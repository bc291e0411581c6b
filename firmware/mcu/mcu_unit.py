"""The psocal unit image (psocal-mcu-app) under qemu-system-arm, driven over its UART.

The UART is on a Unix socket (or a pty for slcand); this module is the host's side of the
Lawicel SLCAN line (as slcand would be) plus the few psocal CAN messages the tests need, and
it collects the image's semihosting reports (`key value` lines). Shared by check_app.py (the
ctest) and footprint.py. The CAN protocol here is written from docs/can-protocol.md; HMAC is
Python's own, independent of the image's mbedTLS."""

import hashlib
import hmac
import os
import re
import socket
import struct
import subprocess
import threading
import time

QEMU_ARGS = ["-machine", "mps2-an386", "-cpu", "cortex-m4", "-nographic", "-monitor", "none",
             "-icount", "shift=0,sleep=on"]

COMMAND, ACK, STATUS, HEARTBEAT = 0x200, 0x210, 0x300, 0x310
AUTH_CHALLENGE, AUTH_RESPONSE, RESULT, TEMPERATURE = 0x220, 0x230, 0x400, 0x600
OPCODES = {"start": 1, "abort": 2, "status": 3, "read_parameters": 4, "commit": 5,
           "revert": 6, "factory_reset": 7, "auth_challenge": 8}
STATES = ["boot", "idle", "collecting", "solving", "awaiting_commit", "storing", "fault"]


def parse_report(line):
    """`name key value key value ...` into (name, {key: int or str})."""
    fields = line.split()
    if not fields:
        return None, {}
    values = {}
    i = 1
    while i + 1 < len(fields):
        value = fields[i + 1]
        values[fields[i]] = int(value) if re.fullmatch(r"-?\d+", value) else value
        i += 2
    if len(fields) % 2 == 0:  # a trailing word without value (powerloss ... erasing)
        values["word"] = fields[-1]
    return fields[0], values


class Unit:
    """One power-on of the image: start() boots it, kill() is a power loss."""

    def __init__(self, qemu, image, work, node=3, key_file=None, args=()):
        self.qemu, self.image, self.work, self.node = qemu, image, work, node
        self.flash = os.path.join(work, "flash.bin")
        self.key_file = key_file
        self.args = list(args)
        self.reports = []
        self.frames = []
        self.replies = []
        self.lock = threading.Condition()
        self.process = None
        self.sock = None

    # ---- power ----
    def start(self, serial=None):
        words = ["psocal", "flash=" + self.flash, "node=%d" % self.node]
        if self.key_file:
            words.append("key=" + self.key_file)
        words += self.args
        semihosting = "enable=on,target=native," + ",".join("arg=" + w for w in words)
        self.socket_path = os.path.join(self.work, "uart.sock")
        if os.path.exists(self.socket_path):
            os.unlink(self.socket_path)
        serial = serial or "unix:%s,server=on,wait=on" % self.socket_path
        self.process = subprocess.Popen(
            [self.qemu, *QEMU_ARGS, "-serial", serial, "-semihosting-config", semihosting,
             "-kernel", self.image],
            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        threading.Thread(target=self._read_console, daemon=True).start()
        if serial.startswith("unix:"):
            for _ in range(200):
                try:
                    self.sock = socket.socket(socket.AF_UNIX)
                    self.sock.connect(self.socket_path)
                    break
                except OSError:
                    self.sock = None
                    time.sleep(0.02)
            if self.sock is None:
                raise RuntimeError("no UART socket from qemu")
            threading.Thread(target=self._read_uart, daemon=True).start()
        return self

    def kill(self):
        if self.process and self.process.poll() is None:
            self.process.kill()
        if self.process:
            self.process.wait()
        if self.sock:
            self.sock.close()
            self.sock = None

    def wait_exit(self, timeout):
        try:
            return self.process.wait(timeout)
        except subprocess.TimeoutExpired:
            return None

    # ---- what the image prints ----
    def _read_console(self):
        for raw in self.process.stdout:
            line = raw.decode("utf-8", "replace").strip()
            name, values = parse_report(line)
            with self.lock:
                self.reports.append((time.monotonic(), name, values, line))
                self.lock.notify_all()

    def report(self, name, predicate=lambda v: True, timeout=10.0, since=0):
        """The first report `name` (from index `since`) whose values satisfy predicate."""
        end = time.monotonic() + timeout
        with self.lock:
            while True:
                for _, n, values, _ in self.reports[since:]:
                    if n == name and predicate(values):
                        return values
                left = end - time.monotonic()
                if left <= 0 or (self.process.poll() is not None and not self._console_open()):
                    return None
                self.lock.wait(min(left, 0.2))

    def _console_open(self):
        return not self.process.stdout.closed

    def last(self, name):
        with self.lock:
            for _, n, values, _ in reversed(self.reports):
                if n == name:
                    return values
        return None

    def mark(self):
        with self.lock:
            return len(self.reports)

    # ---- the SLCAN line ----
    def _read_uart(self):
        buffer = b""
        while True:
            try:
                data = self.sock.recv(4096)
            except OSError:
                return
            if not data:
                return
            buffer += data
            while True:
                cut = [i for i in (buffer.find(b"\r"), buffer.find(b"\a")) if i >= 0]
                if not cut:
                    break
                i = min(cut)
                line, end, buffer = buffer[:i], buffer[i:i + 1], buffer[i + 1:]
                with self.lock:
                    if line.startswith(b"t") and end == b"\r":
                        frame = self._parse_frame(line)
                        if frame:
                            self.frames.append((time.monotonic(), *frame))
                    else:
                        self.replies.append(line + end)
                    self.lock.notify_all()

    @staticmethod
    def _parse_frame(line):
        try:
            ident = int(line[1:4], 16)
            length = int(line[4:5], 16)
            data = bytes.fromhex(line[5:5 + 2 * length].decode())
            return ident, data
        except ValueError:
            return None

    def write(self, data):
        self.sock.sendall(data)

    def open_channel(self):
        with self.lock:
            before = len(self.replies)
        self.write(b"C\rS6\rO\r")  # what slcand -o -c -s6 sends
        return self.wait_replies(before + 3)

    def wait_replies(self, count, timeout=5.0):
        end = time.monotonic() + timeout
        with self.lock:
            while len(self.replies) < count and time.monotonic() < end:
                self.lock.wait(0.1)
            return list(self.replies)

    def send(self, ident, data):
        self.write(b"t%03X%d%s\r" % (ident, len(data), data.hex().upper().encode()))

    def frame(self, ident, predicate=lambda d: True, timeout=10.0, since=0):
        end = time.monotonic() + timeout
        with self.lock:
            while True:
                for _, i, d in self.frames[since:]:
                    if i == ident and predicate(d):
                        return d
                left = end - time.monotonic()
                if left <= 0:
                    return None
                self.lock.wait(min(left, 0.2))

    def frame_mark(self):
        with self.lock:
            return len(self.frames)

    # ---- psocal commands ----
    def command(self, name, tag, args=b"", timeout=10.0):
        """Sends a command; returns its ack (code, detail) or None."""
        since = self.frame_mark()
        payload = bytes([OPCODES[name], tag]) + args.ljust(6, b"\0")
        self.send(COMMAND + self.node, payload)
        ack = self.frame(ACK + self.node, lambda d: d[0] == OPCODES[name] and d[1] == tag,
                         timeout, since)
        if ack is None:
            return None
        return ack[2], struct.unpack("<I", ack[3:7])[0]

    def heartbeat(self, timeout=5.0, since=None):
        since = self.frame_mark() if since is None else since
        d = self.frame(HEARTBEAT + self.node, timeout=timeout, since=since)
        if d is None:
            return None
        return {"state": STATES[d[0]] if d[0] < len(STATES) else d[0], "flags": d[1],
                "record": struct.unpack("<H", d[6:8])[0]}

    def temperature(self, predicate=lambda d: True, timeout=5.0):
        """The next temperature frame (0x60n, docs/can-protocol.md) whose data satisfies
        predicate: {"celsius", "min", "max", "state", "flags"}, or None."""
        d = self.frame(TEMPERATURE + self.node, predicate, timeout, since=self.frame_mark())
        if d is None:
            return None
        celsius, low, high = (v / 100.0 for v in struct.unpack("<hhh", d[0:6]))
        return {"celsius": celsius, "min": low, "max": high, "state": d[6], "flags": d[7]}

    def results(self, tag, pending=False, timeout=5.0):
        """The data bytes of result frames 0..9 (read_parameters; arg0 = 1: the pending
        result), concatenated: what a commit's authorisation is bound to. None if any is
        missing."""
        since = self.frame_mark()
        ack = self.command("read_parameters", tag, bytes([1 if pending else 0]), timeout)
        if ack is None or ack[0] != 0:
            return None
        items = []
        for item in range(10):
            data = self.frame(RESULT + 16 * item + self.node, timeout=timeout, since=since)
            if data is None:
                return None
            items.append(data)
        return b"".join(items)

    def authorised(self, name, tag, key, args=b"", subject=bytes(80), unit_id=0,
                   timeout=15.0):
        """Runs command `name` by challenge-response (docs/can-protocol.md, Authorisation):
        a challenge bound to it, HMAC-SHA-256 over the 115-byte authorisation message, the
        response; returns the bound command's ack (code, detail) or None."""
        bound = bytes([OPCODES[name]]) + args.ljust(5, b"\0")[:5]
        since = self.frame_mark()
        ack = self.command("auth_challenge", tag, bound)
        if ack is None or ack[0] != 0:
            return ack
        challenge = self.frame(AUTH_CHALLENGE + self.node, lambda d: d[0] == tag,
                               since=since)
        if challenge is None:
            return None
        message = (b"psocal-auth-2" + bytes([self.node]) + struct.pack("<I", unit_id) +
                   challenge[1:8] + bound + struct.pack("<I", ack[1]) + subject)
        response = hmac.new(key, message, hashlib.sha256).digest()[:7]
        reply_tag = (tag + 1) & 0xFF
        since = self.frame_mark()
        self.send(AUTH_RESPONSE + self.node, bytes([reply_tag]) + response)
        answer = self.frame(ACK + self.node,
                            lambda d: d[0] == OPCODES[name] and d[1] == reply_tag,
                            timeout, since)
        if answer is None:
            return None
        return answer[2], struct.unpack("<I", answer[3:7])[0]

    def replay(self, log, rate=300.0, chunk=10):
        """The front-end's pulse frames of a candump log at `rate` frames per second (the
        emulated UART takes bytes as fast as they come, unlike a real one at its baud rate)."""
        lines = []
        with open(log) as f:
            for text in f:
                m = re.search(r"\s([0-9A-Fa-f]{3})#([0-9A-Fa-f]*)\s*$", text)
                if m:
                    data = bytes.fromhex(m.group(2))
                    lines.append(b"t%s%d%s\r" % (m.group(1).upper().encode(), len(data),
                                                 m.group(2).upper().encode()))
        start = time.monotonic()
        for i in range(0, len(lines), chunk):
            due = start + i / rate
            pause = due - time.monotonic()
            if pause > 0:
                time.sleep(pause)
            try:
                self.write(b"".join(lines[i:i + chunk]))
            except (BrokenPipeError, ConnectionResetError):
                return i, time.monotonic() - start  # the unit lost power (a power-loss trial)
        return len(lines), time.monotonic() - start
