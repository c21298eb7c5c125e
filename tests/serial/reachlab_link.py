"""A tiny Python side of reachlab's wire protocol, for tests: COBS + CRC-32 framing and the
postcard encoding of the few messages the tests use.

The schema lives in Rust (ik-core/src/proto); this mirrors just enough of it. The frames it
builds are checked against bytes pinned by the Rust tests (see test_firmware_sim.PinnedBytes).

Frame: 00 | COBS(version | postcard message | CRC-32/ISO-HDLC little-endian) | 00
"""

import struct
import zlib

VERSION = 3

# HostMessage variant indices (declaration order in ik-core/src/proto/message.rs).
HELLO, SET_JOINTS, MOVE_TO, HOME, STOP, SET_CONFIG, HEARTBEAT, GET_CONFIG, ATTACH, DETACH, \
    FACTORY_RESET, STORE_CONFIG, LOAD_CONFIG, BEGIN_PROGRAM, PROGRAM_WAYPOINT, STORE_PROGRAM, \
    RUN_PROGRAM, GET_PROGRAM = range(18)

# DeviceMessage variants, State and Chip names, Reason names.
DEVICE_VARIANTS = ["Hello", "Ack", "Nack", "Status", "Config", "Program"]
STATES = ["starting", "idle", "moving", "stopped", "holding", "detached"]
CHIPS = ["esp32c3", "esp32", "simulator", "virtual"]
REASONS = ["joint_limit", "out_of_reach", "too_close", "pitch_infeasible", "unsolvable",
           "busy", "stopped", "detached", "invalid_config", "storage_failed", "duration_too_long",
           "program_running", "no_program", "program_too_long", "invalid_program",
           "upload_not_begun", "upload_out_of_order", "upload_incomplete", "program_crc",
           "program_infeasible", "program_not_stored", "moving"]
# Reasons with one byte after them (a joint, or an index or count).
REASONS_WITH_JOINT = {"joint_limit", "unsolvable", "upload_out_of_order", "upload_incomplete",
                      "program_infeasible"}
# Status flag: a stored program is running.
FLAG_PROGRAM = 0x80


def varint(n):
    """Unsigned LEB128, as postcard writes u16/u32."""
    out = bytearray()
    while True:
        b = n & 0x7F
        n >>= 7
        if n:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


def zigzag(n):
    """Signed to unsigned, as postcard writes i16/i32."""
    return (n << 1) if n >= 0 else ((-n) << 1) - 1


def cobs_encode(data):
    out = bytearray([0])
    code_at, code = 0, 1
    for b in data:
        if b == 0:
            out[code_at] = code
            code_at, code = len(out), 1
            out.append(0)
        else:
            out.append(b)
            code += 1
            if code == 0xFF:
                out[code_at] = code
                code_at, code = len(out), 1
                out.append(0)
    out[code_at] = code
    return bytes(out)


def cobs_decode(data):
    out = bytearray()
    i = 0
    while i < len(data):
        code = data[i]
        if code == 0:
            raise ValueError("zero in COBS data")
        i += 1
        end = i + code - 1
        if end > len(data):
            raise ValueError("COBS block runs past the end")
        out += data[i:end]
        i = end
        if code != 0xFF and i < len(data):
            out.append(0)
    return bytes(out)


def frame(message):
    """A whole frame, both zeros included, around postcard `message` bytes."""
    body = bytes([VERSION]) + message
    body += struct.pack("<I", zlib.crc32(body) & 0xFFFFFFFF)
    return b"\x00" + cobs_encode(body) + b"\x00"


def hello(version=VERSION):
    return frame(varint(HELLO) + bytes([version]))


def set_joints(seq, joints_cdeg, duration_ms=None):
    assert len(joints_cdeg) == 6
    m = varint(SET_JOINTS) + varint(seq) + b"".join(varint(zigzag(j)) for j in joints_cdeg)
    m += b"\x00" if duration_ms is None else b"\x01" + varint(duration_ms)
    return frame(m)


def heartbeat(seq):
    return frame(varint(HEARTBEAT) + varint(seq))


def simple(variant, seq):
    """Home, Stop, GetConfig, Attach, Detach, FactoryReset, StoreConfig, LoadConfig: a variant
    and a sequence number."""
    return frame(varint(variant) + varint(seq))


class Reader:
    """Decodes postcard bytes front to back."""

    def __init__(self, data):
        self.data, self.i = data, 0

    def byte(self):
        b = self.data[self.i]
        self.i += 1
        return b

    def varint(self):
        n, shift = 0, 0
        while True:
            b = self.byte()
            n |= (b & 0x7F) << shift
            shift += 7
            if not b & 0x80:
                return n

    def ivarint(self):
        n = self.varint()
        return (n >> 1) if not n & 1 else -((n + 1) >> 1)


def decode_device(message):
    """A DeviceMessage as a dict; raises on anything it does not understand."""
    r = Reader(message)
    kind = DEVICE_VARIANTS[r.varint()]
    out = {"type": kind}
    if kind == "Hello":
        out["protocol"] = r.byte()
        out["firmware"] = (r.byte(), r.byte(), r.byte())
        out["chip"] = CHIPS[r.varint()]
        out["geometry"] = [r.varint() for _ in range(4)]
        out["tick_hz"] = r.byte()
        commit, dirty = r.varint(), r.byte()
        if dirty > 1:
            raise ValueError("a bool that is %d" % dirty)
        out["build"] = ("unknown" if commit == 0 and not dirty
                        else "%08x%s" % (commit, "-dirty" if dirty else ""))
    elif kind == "Ack":
        out["seq"] = r.varint()
    elif kind == "Nack":
        out["seq"] = r.varint()
        out["reason"] = REASONS[r.varint()]
        if out["reason"] in REASONS_WITH_JOINT:
            out["joint"] = r.byte()
    elif kind == "Status":
        out["seq"] = r.varint()
        out["state"] = STATES[r.varint()]
        out["flags"] = r.byte()
        out["joints"] = [r.ivarint() for _ in range(6)]
        out["pulses_us"] = [r.varint() for _ in range(6)]
        out["rx_errors"] = r.varint()
    elif kind == "Config":
        out["raw"] = message[r.i:]
        r.i = len(message)
    elif kind == "Program":
        n = r.varint()
        out["name"] = bytes(r.byte() for _ in range(n)).decode("ascii")
        out["waypoints"] = r.byte()
        out["crc"] = r.varint()
        out["running"] = bool(r.byte())
        out["waypoint"] = r.byte()
    if r.i != len(message):
        raise ValueError("trailing bytes")
    return out


def check_body(body):
    """The postcard message inside a frame body, after the version and CRC checks."""
    if len(body) < 6:
        raise ValueError("frame too short")
    payload, crc = body[:-4], struct.unpack("<I", body[-4:])[0]
    if zlib.crc32(payload) & 0xFFFFFFFF != crc:
        raise ValueError("bad CRC")
    if payload[0] != VERSION:
        raise ValueError("protocol version %d" % payload[0])
    return payload[1:]


class StreamDecoder:
    """Splits a byte stream into text lines and frames, as the Rust Decoder does: a zero starts
    a frame, the next zero ends it; otherwise printable text ends at CR or LF."""

    def __init__(self):
        self.text, self.frame, self.in_frame = bytearray(), bytearray(), False

    def feed(self, data):
        """Yields ("line", str), ("message", dict) or ("error", str)."""
        for b in data:
            if self.in_frame:
                if b != 0:
                    self.frame.append(b)
                    continue
                if not self.frame:
                    continue
                raw, self.frame, self.in_frame = bytes(self.frame), bytearray(), False
                try:
                    yield "message", decode_device(check_body(cobs_decode(raw)))
                except (ValueError, IndexError) as e:
                    yield "error", str(e)
            elif b == 0:
                self.text, self.in_frame = bytearray(), True
            elif b in (0x0A, 0x0D):
                if self.text:
                    yield "line", self.text.decode("ascii", "replace")
                self.text = bytearray()
            else:
                self.text.append(b)


# ---- stored programs (ik-core/src/program/stored.rs) ----

def _option(value):
    return b"\x00" if value is None else b"\x01" + varint(zigzag(value))


def program_body(name, limits, waypoints):
    """A stored program's body, as ik-core encodes it: name, limits (0.01 deg/s, 0.01 deg/s2,
    0.1 mm/s, 0.1 mm/s2), count, then each waypoint. `waypoints` are dicts: either "tip"
    (x, y, z in 0.1 mm) with optional "pitch", "roll", "grip" (centidegrees), or "joints" (six
    centidegrees); "line" (bool) and "dwell_ms"."""
    out = bytearray(varint(len(name)) + name.encode("ascii"))
    for v in limits:
        out += varint(v)
    out.append(len(waypoints))
    for w in waypoints:
        if "tip" in w:
            out.append(0)
            for v in w["tip"]:
                out += varint(zigzag(v))
            for key in ("pitch", "roll", "grip"):
                out += _option(w.get(key))
        else:
            out.append(1)
            for v in w["joints"]:
                out += varint(zigzag(v))
        out.append(1 if w.get("line") else 0)
        out += varint(w.get("dwell_ms", 0))
    return bytes(out)


def program_crc(name, limits, waypoints):
    """The program's CRC, as M802 C takes it and M803 reports it."""
    return zlib.crc32(program_body(name, limits, waypoints)) & 0xFFFFFFFF
