#!/usr/bin/env python3
"""A piconet follower written from acl/PROTOCOL.md alone (standard library
only, plus C's libm through ctypes), to hold the document to the code: a
lockstep run with it must give the trace piconet's own follower gives, byte
for byte (doc_follower_test.py checks that). Section numbers below are those
of acl/PROTOCOL.md; where this file needs something the document does not
say, the document has a hole: fix the document, then this file.

    doc_follower.py --name NAME --connect tcp://HOST:PORT [--out DIR]
                    [--connect-timeout S] [--leader-timeout S] [--key FILE]
    doc_follower.py --check-vectors PROTOCOL.md

With --key, the follower authenticates the leader and every frame as the
section "Authentication" says (Python's hmac and hashlib). --check-vectors
recomputes that section's test vectors and exits 0 when they match.

Exit codes as piconet's follower (section 9): 0 cancel received, 1 local
error, 3 refused, 4 leader lost / not understood / step out of order, 5 could
not connect, 6 SIGINT or SIGTERM.
"""

import argparse
import ctypes
import hashlib
import hmac
import ctypes.util
import math
import os
import re
import select
import signal
import socket
import struct
import sys
import time
from decimal import Decimal

EXIT_OK, EXIT_ERROR, EXIT_REFUSED, EXIT_LEADER_LOST, EXIT_CONNECT, EXIT_INTERRUPTED = 0, 1, 3, 4, 5, 6

# --------------------------------------------------------------------------
# Section 6: the C library's functions, called with doubles

_libm = ctypes.CDLL(ctypes.util.find_library("m") or "libm.so.6")
for _name, _arity in (("sin", 1), ("cos", 1), ("atan2", 2), ("hypot", 2), ("fmod", 2)):
    getattr(_libm, _name).restype = ctypes.c_double
    getattr(_libm, _name).argtypes = [ctypes.c_double] * _arity
sin, cos, atan2, hypot, fmod = _libm.sin, _libm.cos, _libm.atan2, _libm.hypot, _libm.fmod
sqrt = math.sqrt  # correctly rounded everywhere (6)

PI = 3.141592653589793
TWO_PI = 2.0 * PI


def wrap(a):
    """6.2: to (-pi, pi], untouched when inside."""
    if a > -PI and a <= PI:
        return a
    w = fmod(a + PI, TWO_PI)
    if w <= 0:
        w = w + TWO_PI
    return w - PI


def bearing_error(phi_d, phi):
    """6.5: the SBC bearing error, with the half-turn rule."""
    e = wrap(phi_d - phi)
    if e <= -3.141592652589793:
        e = e + 6.283185307179586
    return e


def sinc(a):
    """6.7"""
    if abs(a) < 1e-4:
        a2 = a * a
        return 1 - a2 / 6 + a2 * a2 / 120
    return sin(a) / a


def integrate(pose, u, dt):
    """6.7: the exact arc over dt with u = (v, omega) held."""
    x, y, theta = pose
    v, omega = u
    phi = omega * dt
    chord = v * dt * sinc(0.5 * phi)
    mean_heading = theta + 0.5 * phi
    return (x + chord * cos(mean_heading), y + chord * sin(mean_heading), wrap(theta + phi))


def castor(pose, d):
    x, y, theta = pose
    return (x + d * cos(theta), y + d * sin(theta))


def relative(follower, leader, d):
    """6.4: (l, phi, gamma) of the follower's castor point seen from `leader`."""
    px, py = castor(follower, d)
    xl, yl, thl = leader
    dx = px - xl
    dy = py - yl
    l = hypot(dx, dy)
    phi = wrap(atan2(dy, dx) - thl)
    gamma = wrap(thl + phi - follower[2])
    return l, phi, gamma


def sbc(leader, follower, l_d, phi_d, d, k_1, k_2):
    """6.5; leader = (pose, (v, omega))."""
    (lpose, (v_l, omega_l)) = leader
    l, phi, gamma = relative(follower, lpose, d)
    e_phi = bearing_error(phi_d, phi)
    A = k_1 * (l_d - l) + v_l * cos(phi)
    B = l * k_2 * e_phi - v_l * sin(phi) + l * omega_l
    c = cos(gamma)
    s = sin(gamma)
    return (A * c - B * s, (A * s + B * c) / d)


def ssc(robot_1, robot_2, follower, l_1d, l_2d, d, min_sin, k_1, k_2):
    """6.5"""
    (p1, (v_1, _)), (p2, (v_2, _)) = robot_1, robot_2
    l_1, phi_1, gamma_1 = relative(follower, p1, d)
    l_2, phi_2, gamma_2 = relative(follower, p2, d)
    A_1 = k_1 * (l_1d - l_1) + v_1 * cos(phi_1)
    A_2 = k_2 * (l_2d - l_2) + v_2 * cos(phi_2)
    det = sin(gamma_2 - gamma_1)
    if abs(det) < min_sin:
        det = min_sin if det >= 0 else -min_sin
    v = (A_1 * sin(gamma_2) - A_2 * sin(gamma_1)) / det
    omega = (A_2 * cos(gamma_1) - A_1 * cos(gamma_2)) / (d * det)
    return (v, omega)


def clamp(x, lo, hi):
    return lo if x < lo else hi if x > hi else x


def limit(u, v_max, omega_max):
    """6.6"""
    v, omega = u
    if v_max is None and omega_max is None:
        return u
    s = 1
    if v_max is not None and abs(v) > v_max:
        s = v_max / abs(v)
    if omega_max is not None and abs(omega) > omega_max:
        s = min(s, omega_max / abs(omega))
    if s == 1:
        return u
    av, aw = s * v, s * omega
    if v_max is not None:
        av = clamp(av, -v_max, v_max)
    if omega_max is not None:
        aw = clamp(aw, -omega_max, omega_max)
    return (av, aw)


def ssc_formation_point(r1, r2, l_1d, l_2d, H, phi_1d):
    """6.9: the SSC formation point R."""
    x_1, y_1, theta_1 = r1
    x_2, y_2, _ = r2
    Hx, Hy = H
    D = hypot(x_1 - x_2, y_1 - y_2)
    if not (D > 0):
        direction = theta_1
        if phi_1d is not None:
            direction = theta_1 + phi_1d
        elif hypot(Hx - x_1, Hy - y_1) > 0:
            direction = atan2(Hy - y_1, Hx - x_1)
        return (x_1 + l_1d * cos(direction), y_1 + l_1d * sin(direction))
    ux = (x_2 - x_1) / D
    uy = (y_2 - y_1) / D
    nx = -uy
    ny = ux

    def along(s, h):
        return (x_1 + s * ux + h * nx, y_1 + s * uy + h * ny)

    if D > l_1d + l_2d:
        return along(0.5 * (l_1d + D - l_2d), 0)
    if l_1d > D + l_2d:
        return along(0.5 * (l_1d + D + l_2d), 0)
    if l_2d > D + l_1d:
        return along(0.5 * (D - l_1d - l_2d), 0)
    s = (D * D + l_1d * l_1d - l_2d * l_2d) / (2 * D)
    h = sqrt(max(0, l_1d * l_1d - s * s))
    left = along(s, h)
    right = along(s, -h)
    if phi_1d is not None:
        def bearing(q):
            return wrap(atan2(q[1] - y_1, q[0] - x_1) - theta_1)
        e_left = abs(wrap(bearing(left) - phi_1d))
        e_right = abs(wrap(bearing(right) - phi_1d))
        return right if e_right < e_left else left
    if hypot(right[0] - Hx, right[1] - Hy) < hypot(left[0] - Hx, left[1] - Hy):
        return right
    return left


# --------------------------------------------------------------------------
# Numbers (sections 2, 3 and 6.9)

NUMBER = re.compile(r"[+-]?([0-9]+(\.[0-9]*)?|\.[0-9]+)([eE][+-]?[0-9]+)?\Z")
DATETIME = re.compile(r"[+-]?[0-9]{8}T[0-9]{9}[A-Za-z]?\Z")
INTEGER = re.compile(r"[+-]?[0-9]+\Z")


def to_chars(x):
    """6.9: std::to_chars(double) text, the shorter of fixed and scientific."""
    if not math.isfinite(x):
        raise ValueError(f"{x} can not travel (section 3)")
    if x == 0.0:
        return "-0" if math.copysign(1.0, x) < 0 else "0"
    sign = "-" if x < 0 else ""
    t = Decimal(repr(abs(x))).as_tuple()
    digits = "".join(map(str, t.digits)).lstrip("0")
    exponent = t.exponent
    while digits.endswith("0"):
        digits = digits[:-1]
        exponent += 1
    n = len(digits)
    e = exponent + n - 1  # exponent of the first digit
    sci = digits[0] + ("." + digits[1:] if n > 1 else "") + "e" + ("-" if e < 0 else "+") \
        + "%02d" % abs(e)
    if e < 0:
        fixed = "0." + "0" * (-e - 1) + digits
    elif e < n - 1:
        fixed = digits[: e + 1] + "." + digits[e + 1:]
    else:
        fixed = str(int(abs(x)))  # the exact integer value
    return sign + (fixed if len(fixed) <= len(sci) else sci)


# --------------------------------------------------------------------------
# SC00070 expressions (section 2): lists, words, strings, numbers


class ProtocolError(Exception):
    """What the other side sent can not be used; .reason is the not-understood reason."""

    def __init__(self, reason, text):
        super().__init__(text)
        self.reason = reason


class Word(str):
    pass


class String(str):
    pass


class Number(str):
    pass


DELIMITERS = b" \t\n\r\f\v()"


def parse_expression(data, pos=0):
    """One expression of `data` (bytes) at pos: (value, new pos). Lists are
    Python lists; atoms Word, String, Number (text)."""
    n = len(data)
    while pos < n and data[pos] in b" \t\n\r\f\v":
        pos += 1
    if pos >= n:
        raise ProtocolError("bad-message", f"offset {pos}: expected an expression")
    c = data[pos]
    if c == ord("("):
        items = []
        pos += 1
        while True:
            while pos < n and data[pos] in b" \t\n\r\f\v":
                pos += 1
            if pos >= n:
                raise ProtocolError("bad-message", f"offset {pos}: end inside a list")
            if data[pos] == ord(")"):
                return items, pos + 1
            item, pos = parse_expression(data, pos)
            items.append(item)
    if c == ord(")"):
        raise ProtocolError("bad-message", f"offset {pos}: unexpected ')'")
    if c == ord('"'):
        out = bytearray()
        i = pos + 1
        while True:
            q = data.find(b'"', i)
            if q < 0:
                raise ProtocolError("bad-message", f"offset {pos}: unterminated string")
            if data[q - 1] == ord("\\") and q - 1 >= i:  # \" : an escaped quote
                out += data[i:q - 1] + b'"'
                i = q + 1
                continue
            out += data[i:q]
            return String(out.decode("utf-8", "surrogateescape")), q + 1
    if c == ord("#"):
        m = re.compile(rb"#([0-9]+)\"").match(data, pos)
        if not m:
            raise ProtocolError("bad-message", f"offset {pos}: bad byte-length string")
        length = int(m.group(1))
        start = m.end()
        if start + length > n:
            raise ProtocolError("bad-message", f"offset {pos}: byte-length string too long")
        return String(data[start:start + length].decode("utf-8", "surrogateescape")), \
            start + length
    end = pos
    while end < n and data[end] > 0x20 and data[end] not in b"()":
        end += 1
    token = data[pos:end].decode("utf-8", "surrogateescape")
    if NUMBER.match(token):
        return Number(token), end
    if DATETIME.match(token):
        return Word(token), end  # DateTime tokens are not used by this ontology
    if token[:1] in ("#", "@", '"', "-") or token[:1].isdigit() or not token:
        raise ProtocolError("bad-message", f"offset {pos}: {token!r} is not a token")
    return Word(token), end


def parse_message(body):
    """(performative, {parameter: value}) of one message (section 2)."""
    e, pos = parse_expression(body)
    if body[pos:].strip():
        raise ProtocolError("bad-message", f"offset {pos}: more than one message")
    if not isinstance(e, list) or not e or not isinstance(e[0], Word) or len(e) % 2 != 1:
        raise ProtocolError("bad-message", "not a message")
    params = {}
    for i in range(1, len(e), 2):
        key = e[i]
        if not isinstance(key, Word) or not key.startswith(":"):
            raise ProtocolError("bad-message", f"expected a parameter, got {key!r}")
        k = key.lower()
        if k in params:
            raise ProtocolError("bad-message", f"parameter {key} given twice")
        params[k] = e[i + 1]
    return e[0].lower(), params


def aid_name(aid):
    """The :name word of (agent-identifier :name NAME ...)."""
    if not isinstance(aid, list) or not aid or str(aid[0]).lower() != "agent-identifier":
        raise ProtocolError("bad-message", "expected an agent-identifier")
    for i in range(1, len(aid) - 1, 2):
        if str(aid[i]).lower() == ":name":
            if not isinstance(aid[i + 1], Word):
                raise ProtocolError("bad-message", "an agent-identifier's :name must be a word")
            return str(aid[i + 1])
    raise ProtocolError("bad-message", "agent-identifier without :name")


class Fields:
    """(HEAD :key value ...) with case-insensitive keys; unknown keys ignored (3)."""

    def __init__(self, e, head, path):
        if not isinstance(e, list) or not e or not isinstance(e[0], Word) \
                or e[0].lower() != head:
            raise ProtocolError("bad-content", f"{path}: expected ({head} ...)")
        self.path = path
        self.values = {}
        for i in range(1, len(e) - 1, 2):
            key = str(e[i]).lower()
            if not key.startswith(":") or key[1:] in self.values:
                raise ProtocolError("bad-content", f"{path}: bad or repeated key {e[i]}")
            self.values[key[1:]] = e[i + 1]

    def get(self, key):
        if key not in self.values:
            raise ProtocolError("bad-content", f"{self.path}: missing :{key}")
        return self.values[key]

    def number(self, key, optional=False):
        if optional and key not in self.values:
            return None
        v = self.get(key)
        if not isinstance(v, Number):
            raise ProtocolError("bad-content", f"{self.path}.{key}: expected a number")
        x = float(v)
        if math.isinf(x) or (x == 0 and re.search(r"[1-9]", v.split("e")[0].split("E")[0])):
            raise ProtocolError("bad-content", f"{self.path}.{key}: outside a double's range")
        return x

    def integer(self, key):
        v = self.get(key)
        if not isinstance(v, Number) or not INTEGER.match(v):
            raise ProtocolError("bad-content", f"{self.path}.{key}: expected an integer")
        return int(v)

    def name(self, key):
        v = self.get(key)
        if not isinstance(v, (Word, String)) or not v:
            raise ProtocolError("bad-content", f"{self.path}.{key}: expected a name")
        return str(v)

    def choice(self, key, words):
        v = self.get(key)
        if isinstance(v, Word) and v.lower() in words:
            return v.lower()
        raise ProtocolError("bad-content", f"{self.path}.{key}: expected one of {words}")

    def text(self, key):
        v = self.values.get(key)
        return str(v) if isinstance(v, (Word, String)) else ""


def decode_content(text):
    e, pos = parse_expression(text.encode("utf-8", "surrogateescape"))
    if not isinstance(e, list) or not e or not isinstance(e[0], Word):
        raise ProtocolError("bad-content", "content: not a (head ...) expression")
    return e[0].lower(), e


# --------------------------------------------------------------------------
# Writing (sections 2, 3): the canonical form


def is_safe_word(text):
    return re.fullmatch(r"[A-Za-z_][A-Za-z0-9_\-.:]*", text) is not None


def name_text(name):
    return name if is_safe_word(name) else string_text(name)


def string_text(s):
    b = s.encode("utf-8", "surrogateescape")
    if any(c < 0x20 or c >= 0x7f or c in b'"\\' for c in b):
        return f'#{len(b)}"' + s
    return '"' + s + '"'


def message_text(performative, sender, receiver, content, conversation_id, reply_with="",
                 in_reply_to=""):
    text = (f"({performative} :sender (agent-identifier :name {sender}) "
            f":receiver (set (agent-identifier :name {receiver})) :content {string_text(content)}"
            f" :language fipa-sl :ontology piconet-formation :protocol fipa-subscribe"
            f" :conversation-id {name_text(conversation_id)}")
    if reply_with:
        text += f" :reply-with {name_text(reply_with)}"
    if in_reply_to:
        text += f" :in-reply-to {name_text(in_reply_to)}"
    return text + ")"


def robot_text(name, pose, u):
    x, y, theta = pose
    return (f"(robot :name {name_text(name)} :x {to_chars(x)} :y {to_chars(y)} "
            f":theta {to_chars(theta)} :v {to_chars(u[0])} :omega {to_chars(u[1])})")


# --------------------------------------------------------------------------
# Section 6.9: the trace

HEADER = ("k,t,x,y,theta,v,omega,xi,ref_x,ref_y,position_error,formation_error,sep_1,"
          "bearing_1,sep_2,bearing_2,v_cmd,omega_cmd")


def trace_line(values):
    return ",".join("" if v is None else v if isinstance(v, str) else to_chars(v)
                    for v in values)


# --------------------------------------------------------------------------
# Section "Authentication"

AUTH_TRAILER = 8 + 32


def read_key_file(path, robot):
    """The robot's own key, else the piconet's (lines `NAME HEX` or `HEX`)."""
    keys = {}
    with open(path, encoding="ascii") as f:
        for number, line in enumerate(f, 1):
            fields = line.split()
            if not fields or fields[0].startswith("#"):
                continue
            name, hex_ = (fields if len(fields) == 2 else ["piconet"] + fields)
            key = bytes.fromhex(hex_)
            if not 16 <= len(key) <= 64:
                raise ValueError(f"{path}:{number}: the key is {len(key)} bytes: must be 16 to 64")
            keys[name] = key
    if robot in keys:
        return keys[robot]
    if "piconet" in keys:
        return keys["piconet"]
    raise ValueError(f"{path}: no key for {robot} and no piconet key")


def session_key(key, leader_nonce, follower_nonce, robot):
    return hmac.new(key, b"piconet-auth 1 session\x00" + leader_nonce + follower_nonce +
                    robot.encode(), hashlib.sha256).digest()


def frame_tag(ks, direction, seq, message):
    return hmac.new(ks, direction + seq.to_bytes(8, "big") + message, hashlib.sha256).digest()


def check_vectors(protocol_md):
    """Recomputes the test vectors of the section "Authentication"."""
    text = open(protocol_md, encoding="utf-8").read()
    v = dict(re.findall(r"^(key|robot|follower nonce|leader nonce|session key|subscribe tag|"
                        r"cancel tag) +(\S+)$", text, re.M))
    subscribe = re.search(r"^\(subscribe .*:name f2\).*$", text, re.M).group(0).encode()
    cancel = re.search(r"^\(cancel :sender \(agent-identifier :name leader\).*$", text,
                       re.M).group(0).encode()
    ks = session_key(bytes.fromhex(v["key"]), bytes.fromhex(v["leader nonce"]),
                     bytes.fromhex(v["follower nonce"]), v["robot"])
    got = {"session key": ks.hex(), "subscribe tag": frame_tag(ks, b"F", 0, subscribe).hex(),
           "cancel tag": frame_tag(ks, b"L", 3, cancel).hex()}
    bad = [f"{name}: the document says {v.get(name)}, computed {value}"
           for name, value in got.items() if v.get(name) != value]
    for line in bad:
        print(line, file=sys.stderr)
    if not bad:
        print(f"the {len(got)} authentication test vectors match")
    return 1 if bad else 0


# --------------------------------------------------------------------------
# The follower


class Follower:
    def __init__(self, options):
        self.o = options
        self.sock = None
        self.buffer = b""
        self.frames = []
        self.leader_name = "leader"
        self.conversation = "formation-" + options.name
        self.assignment = None
        self.rows = []
        self.next_k = 0
        self.model_k = 0  # the step the pose model is at (5, realtime)
        self.pose = None
        self.held = (0.0, 0.0)
        self.braked = False  # said so and holding (0, 0) until the next step
        self.last_step_at = None
        self.last_heard = None
        self.interrupted = None
        self.key = read_key_file(options.key, options.name) if options.key else None
        self.ks = None  # the session key, once both hellos are through
        self.sent_seq = 0
        self.received_seq = 0

    # ---- wire
    def send(self, performative, content, reply_with="", in_reply_to=""):
        body = message_text(performative, self.o.name, self.leader_name, content,
                            self.conversation, reply_with, in_reply_to).encode(
                                "utf-8", "surrogateescape")
        if self.ks is not None:
            body += self.sent_seq.to_bytes(8, "big") + frame_tag(self.ks, b"F", self.sent_seq,
                                                                 body)
            self.sent_seq += 1
        self.sock.sendall(struct.pack(">I", len(body)) + body)

    def handshake(self):
        """Authentication: our hello, the leader's; then the session key."""
        nonce = os.urandom(16)
        hello = f"piconet-auth 1 follower {self.o.name} {nonce.hex()}".encode()
        self.sock.sendall(struct.pack(">I", len(hello)) + hello)
        deadline = time.monotonic() + self.o.leader_timeout
        while not self.frames:
            if time.monotonic() > deadline or not self.read_available(deadline - time.monotonic()):
                raise ProtocolError("unexpected", "no hello from the leader")
        body = self.frames.pop(0)
        m = re.fullmatch(rb"piconet-auth 1 leader ([0-9a-f]{32})", body)
        if not m:
            raise ProtocolError("unexpected", "the leader's first frame is not its hello")
        self.ks = session_key(self.key, bytes.fromhex(m.group(1).decode()), nonce, self.o.name)

    def open_frame(self, body):
        """The message of an authenticated frame; ProtocolError when a check fails."""
        if len(body) < AUTH_TRAILER:
            raise ProtocolError("unexpected", f"no MAC: a {len(body)}-byte frame")
        message, seq, tag = body[:-40], int.from_bytes(body[-40:-32], "big"), body[-32:]
        if not hmac.compare_digest(frame_tag(self.ks, b"L", seq, message), tag):
            raise ProtocolError("unexpected", "wrong MAC")
        if seq != self.received_seq:
            raise ProtocolError("unexpected", f"frame numbered {seq}, expected {self.received_seq}")
        self.received_seq += 1
        return message

    def read_available(self, timeout):
        """Reads what the socket has within timeout into self.frames; False on EOF."""
        ready, _, _ = select.select([self.sock], [], [], max(0.0, timeout))
        if not ready:
            return True
        while True:
            try:
                chunk = self.sock.recv(65536, socket.MSG_DONTWAIT)
            except BlockingIOError:
                break
            except ConnectionResetError:
                return False
            if not chunk:
                self.split()
                return False
            self.buffer += chunk
        self.split()
        return True

    def split(self):
        while len(self.buffer) >= 4:
            (n,) = struct.unpack(">I", self.buffer[:4])
            if n > 65536:
                raise ProtocolError("bad-message", f"frame header announces {n} bytes")
            if len(self.buffer) < 4 + n:
                break
            self.frames.append(self.buffer[4:4 + n])
            self.buffer = self.buffer[4 + n:]

    # ---- run
    def run(self):
        try:
            self.sock = socket.create_connection(self.endpoint(), timeout=self.o.connect_timeout)
        except OSError as e:
            print(f"{self.o.name}: cannot reach the leader: {e}", file=sys.stderr)
            return EXIT_CONNECT
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.sock.settimeout(None)
        for s in (signal.SIGINT, signal.SIGTERM):
            signal.signal(s, self.on_signal)
        if self.key is not None:
            try:
                self.handshake()
            except ProtocolError as e:
                print(f"{self.o.name}: not authenticated: {e}", file=sys.stderr)
                return self.finish(EXIT_LEADER_LOST)
        self.send("subscribe", f"(join :robot {name_text(self.o.name)} :version 1)",
                  reply_with="join-" + self.o.name)
        self.last_heard = time.monotonic()
        try:
            code = self.loop()
        except ProtocolError as e:
            print(f"{self.o.name}: {e}", file=sys.stderr)
            code = EXIT_LEADER_LOST
        return self.finish(code)

    def endpoint(self):
        m = re.fullmatch(r"tcp://(.*):([0-9]+)", self.o.connect)
        if not m:
            raise SystemExit(EXIT_ERROR)
        return m.group(1).strip("[]"), int(m.group(2))

    def on_signal(self, signo, _frame):
        self.interrupted = "SIGINT" if signo == signal.SIGINT else "SIGTERM"

    def loop(self):
        while True:
            if self.interrupted:
                if self.assignment is not None:
                    self.send("cancel", f'(end :reason shutdown :text "{self.interrupted} received")')
                return EXIT_INTERRUPTED
            now = time.monotonic()
            timeout = self.last_heard + self.o.leader_timeout - now
            if timeout <= 0:
                print(f"{self.o.name}: the leader has been silent", file=sys.stderr)
                return EXIT_LEADER_LOST
            realtime = self.assignment is not None and self.assignment["mode"] == "realtime"
            if realtime and self.last_step_at is not None and not self.braked:
                timeout = min(timeout, self.last_step_at + self.assignment["stale_after"] - now)
            try:
                open_ = self.read_available(min(timeout, 0.5))
            except InterruptedError:
                continue
            if self.frames:
                self.last_heard = time.monotonic()
            frames, self.frames = self.frames, []
            steps = []
            for body in frames:
                if self.ks is not None:
                    try:
                        body = self.open_frame(body)
                    except ProtocolError as e:  # not acted on, whatever it says
                        print(f"{self.o.name}: not authenticated: {e}", file=sys.stderr)
                        return EXIT_LEADER_LOST
                code = self.on_frame(body, steps)
                if code is not None:
                    return code
            if steps:
                if realtime:
                    self.act_realtime(*steps[-1])  # the newest; the others dropped
                else:
                    for reply_with, step in steps:
                        code = self.act_lockstep(reply_with, step)
                        if code is not None:
                            return code
            if not open_:
                print(f"{self.o.name}: the leader vanished", file=sys.stderr)
                return EXIT_LEADER_LOST
            if realtime and self.last_step_at is not None and not self.braked and \
                    time.monotonic() >= self.last_step_at + self.assignment["stale_after"]:
                self.brake()

    def on_frame(self, body, steps):
        """Handles one frame; steps get (reply_with, step); an exit code ends the run."""
        try:
            performative, p = parse_message(body)
            for key, want in ((":ontology", "piconet-formation"), (":protocol", "fipa-subscribe"),
                              (":language", "fipa-sl")):
                if str(p.get(key, "")).lower() != want:
                    raise ProtocolError("bad-ontology" if key == ":ontology" else "bad-protocol",
                                        f"{key}: expected {want}")
            sender = aid_name(p[":sender"]) if ":sender" in p else None
            head, e = decode_content(str(p.get(":content", "")))
        except ProtocolError as err:
            reply = ""
            try:
                reply = str(parse_message(body)[1].get(":reply-with", ""))
            except ProtocolError:
                pass
            self.send("not-understood",
                      f"(error :reason {err.reason} :text {string_text(str(err))})",
                      in_reply_to=reply)
            return None
        reply_with = str(p.get(":reply-with", ""))
        if performative == "refuse" and head == "refusal":
            f = Fields(e, "refusal", "refusal")
            print(f"{self.o.name}: refused: {f.text('reason')}: {f.text('text')}", file=sys.stderr)
            return EXIT_REFUSED
        if performative == "cancel" and head == "end":
            return EXIT_OK
        if performative == "not-understood" and head == "error":
            print(f"{self.o.name}: the leader did not understand us", file=sys.stderr)
            return EXIT_LEADER_LOST
        if performative == "agree" and head == "assignment" and self.assignment is None:
            self.leader_name = sender
            return self.on_assignment(Fields(e, "assignment", "assignment"))
        if performative == "inform" and head == "step" and self.assignment is not None:
            f = Fields(e, "step", "step")
            robots = {}
            for i, r in enumerate(f.get("robots")):
                rf = Fields(r, "robot", f"step.robots[{i}]")
                robots.setdefault(rf.name("name"), (
                    (rf.number("x"), rf.number("y"), rf.number("theta")),
                    (rf.number("v"), rf.number("omega"))))
            step = {"k": f.integer("k"), "t": f.get("t"), "robots": robots, "action": "fresh",
                    "held": {}}
            if "link" in f.values:  # 11: lockstep under a link model
                lf = Fields(f.get("link"), "link", "step.link")
                step["action"] = lf.choice(
                    "action", ("fresh", "hold", "brake", "extrapolate", "waiting"))
                held = lf.get("held")
                names = [Fields(r, "robot", "step.robots").name("name") for r in f.get("robots")]
                if not isinstance(held, list) or len(held) != len(names) \
                        or not all(isinstance(h, Number) and INTEGER.match(h) for h in held):
                    raise ProtocolError("bad-content", "step.link.held: one integer per robot")
                step["held"] = dict(zip(names, (int(h) for h in held)))
                if any(h < 0 or h > step["k"] for h in step["held"].values()):
                    raise ProtocolError("bad-content", "step.link.held: must be within 0..k")
                if (step["action"] == "waiting") != (not names):
                    raise ProtocolError("bad-content", "step.robots: empty exactly when waiting")
            steps.append((reply_with, step))
            if self.assignment["mode"] == "realtime":
                self.last_step_at = time.monotonic()
            return None
        self.send("not-understood", '(error :reason unexpected :text "no place here")',
                  in_reply_to=reply_with)
        return None

    def on_assignment(self, f):
        if f.name("robot") != self.o.name:
            return EXIT_LEADER_LOST
        clock = Fields(f.get("clock"), "clock", "assignment.clock")
        law_e = f.get("law")
        law_head = str(law_e[0]).lower() if isinstance(law_e, list) and law_e else ""
        law = Fields(law_e, law_head, "assignment.law")
        a = {
            "dt": f.number("dt"), "steps": f.integer("steps"),
            "mode": clock.choice("mode", ("lockstep", "realtime")),
            "stale_after": clock.number("stale-after"),
            "law": law_head, "d": law.number("d"),
            "k_1": law.number("k-1"), "k_2": law.number("k-2"),
            "v_max": f.number("v-max", optional=True),
            "omega_max": f.number("omega-max", optional=True),
            "schedule": [],
        }
        if law_head == "sbc":
            a.update(leaders=[law.name("leader")], l_d=law.number("l-d"),
                     phi_d=law.number("phi-d"))
        elif law_head == "ssc":
            a.update(leaders=[law.name("leader-1"), law.name("leader-2")],
                     l_1d=law.number("l-1d"), l_2d=law.number("l-2d"),
                     min_sin=law.number("min-sin"),
                     phi_1d=law.number("phi-1d", optional=True),
                     phi_2d=law.number("phi-2d", optional=True))
        else:
            raise ProtocolError("bad-content", "assignment.law: expected (sbc ...) or (ssc ...)")
        for i, c in enumerate(f.get("schedule")):
            cf = Fields(c, "change", f"assignment.schedule[{i}]")
            a["schedule"].append({key: cf.number(key, optional=True)
                                  for key in ("t", "l-d", "phi-d", "l-1d", "l-2d")})
        pose = Fields(f.get("initial-pose"), "pose", "assignment.initial-pose")
        self.pose = (pose.number("x"), pose.number("y"), pose.number("theta"))
        self.assignment = a
        return None

    def targets(self, t):
        """6.3"""
        a = self.assignment
        keys = ("l-d", "phi-d") if a["law"] == "sbc" else ("l-1d", "l-2d")
        target = {key: a[key.replace("-", "_")] for key in keys}
        for entry in a["schedule"]:
            if entry["t"] > t:
                break
            for key in keys:
                if entry[key] is not None:
                    target[key] = entry[key]
        return target

    def act_lockstep(self, reply_with, step):
        if step["k"] != self.next_k:
            print(f"{self.o.name}: step {step['k']} where {self.next_k} was due", file=sys.stderr)
            return EXIT_LEADER_LOST
        return self.act(reply_with, step)

    def act_realtime(self, reply_with, step):
        """5, realtime: the newest step; the robot drove on over the steps missed."""
        if step["k"] < self.next_k:
            return None
        held = (0.0, 0.0) if self.braked else self.held
        while self.model_k < step["k"]:
            self.pose = integrate(self.pose, held, self.assignment["dt"])
            self.model_k += 1
        self.braked = False
        return self.act(reply_with, step)

    def act_without_law(self, reply_with, step):
        """11: hold the previous input, or brake / wait with (0, 0); no law."""
        a = self.assignment
        k = step["k"]
        t = float(k) * a["dt"]
        applied = self.held if step["action"] == "hold" else (0.0, 0.0)
        limited = a["v_max"] is not None or a["omega_max"] is not None
        x, y, theta = self.pose
        self.rows.append(trace_line([str(k), t, x, y, theta, applied[0], applied[1]] + [None] * 9
                                    + ([applied[0], applied[1]] if limited else [None, None])))
        pose = self.pose
        self.held = applied
        self.model_k = k
        if k < a["steps"]:
            self.pose = integrate(self.pose, applied, a["dt"])
            self.model_k = k + 1
        self.send("inform", f"(state :k {k} :t {step['t']} :sent {to_chars(time.time())} "
                  f":status tracking :robot {robot_text(self.o.name, pose, applied)})",
                  in_reply_to=reply_with)
        self.next_k = k + 1
        return None

    def act(self, reply_with, step):
        a = self.assignment
        k = step["k"]
        t = float(k) * a["dt"]
        if step["action"] in ("hold", "brake", "waiting"):
            return self.act_without_law(reply_with, step)
        target = self.targets(t)
        followed = []
        for name in a["leaders"]:
            if name not in step["robots"]:
                print(f"{self.o.name}: step {k} lacks the state of {name}", file=sys.stderr)
                return EXIT_LEADER_LOST
            pose, u = step["robots"][name]
            if step["action"] == "extrapolate":  # 11: moved to t_k along its held twist
                pose = integrate(pose, u, t - float(step["held"][name]) * a["dt"])
            followed.append((pose, u))
        d = a["d"]
        if a["law"] == "sbc":
            commanded = sbc(followed[0], self.pose, target["l-d"], target["phi-d"], d,
                            a["k_1"], a["k_2"])
        else:
            commanded = ssc(followed[0], followed[1], self.pose, target["l-1d"], target["l-2d"],
                            d, a["min_sin"], a["k_1"], a["k_2"])
        applied = limit(commanded, a["v_max"], a["omega_max"])
        self.rows.append(self.row(k, t, target, followed, commanded, applied))
        pose = self.pose
        self.held = applied
        self.model_k = k
        if k < a["steps"]:
            self.pose = integrate(self.pose, applied, a["dt"])
            self.model_k = k + 1
        content = (f"(state :k {k} :t {step['t']} :sent {to_chars(time.time())} :status tracking"
                   f" :robot {robot_text(self.o.name, pose, applied)}")
        if applied != commanded:
            content += f" :commanded (twist :v {to_chars(commanded[0])} :omega {to_chars(commanded[1])})"
        self.send("inform", content + ")", in_reply_to=reply_with)
        self.next_k = k + 1
        return None

    def row(self, k, t, target, followed, commanded, applied):
        """6.9"""
        a = self.assignment
        d = a["d"]
        P = castor(self.pose, d)
        if a["law"] == "sbc":
            (xl, yl, thl) = followed[0][0]
            angle = thl + target["phi-d"]
            R = (xl + target["l-d"] * cos(angle), yl + target["l-d"] * sin(angle))
        else:
            H = P
            if a["phi_1d"] is None and a["phi_2d"] is not None:
                (x2, y2, th2) = followed[1][0]
                angle = th2 + a["phi_2d"]
                H = (x2 + target["l-2d"] * cos(angle), y2 + target["l-2d"] * sin(angle))
            R = ssc_formation_point(followed[0][0], followed[1][0], target["l-1d"],
                                    target["l-2d"], H, a["phi_1d"])
        l_1, phi_1, _ = relative(self.pose, followed[0][0], d)
        sep_2 = bearing_2 = None
        if len(followed) > 1:
            sep_2, bearing_2, _ = relative(self.pose, followed[1][0], d)
        limited = a["v_max"] is not None or a["omega_max"] is not None
        x, y, theta = self.pose
        return trace_line([str(k), t, x, y, theta, applied[0], applied[1], None, R[0], R[1], None,
                           hypot(P[0] - R[0], P[1] - R[1]), l_1, phi_1, sep_2, bearing_2,
                           commanded[0] if limited else None, commanded[1] if limited else None])

    def brake(self):
        """5, realtime: no step for stale-after."""
        self.braked = True
        k = max(self.next_k - 1, 0)
        t = float(k) * self.assignment["dt"]
        self.send("inform", f"(state :k {k} :t {to_chars(t)} :sent {to_chars(time.time())}"
                  f" :status braking :robot {robot_text(self.o.name, self.pose, (0.0, 0.0))})")

    def finish(self, code):
        try:
            self.sock.close()
        except OSError:
            pass
        if self.o.out and self.assignment is not None:
            try:
                os.makedirs(self.o.out, exist_ok=True)
                path = os.path.join(self.o.out, f"trace_{self.o.name}.csv")
                with open(path, "w", encoding="utf-8", newline="") as f:
                    f.write(HEADER + "\n")
                    for line in self.rows:
                        f.write(line + "\n")
            except OSError as e:
                print(f"{self.o.name}: {e}", file=sys.stderr)
                if code == EXIT_OK:
                    code = EXIT_ERROR
        return code


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    if sys.argv[1:2] == ["--check-vectors"]:
        return check_vectors(sys.argv[2])
    parser.add_argument("--name", required=True)
    parser.add_argument("--connect", required=True)
    parser.add_argument("--out")
    parser.add_argument("--connect-timeout", type=float, default=10.0)
    parser.add_argument("--leader-timeout", type=float, default=90.0)
    parser.add_argument("--key")
    return Follower(parser.parse_args()).run()


if __name__ == "__main__":
    sys.exit(main())
