"""What the firmware's text console should answer to a line, worked out independently of it.

A port of the rules of ik-core/src/proto/text.rs (`parse`), with the bounds of issue 8 (speeds
F and V 1-600 deg/s, durations T 0-60000 ms), and of what the controller then does with the paper
arm at home. The serial tests use it to know, for a generated line, which outcome to insist on.

outcome(line) returns one of:

  ("silent",)            a blank or comment-only line: no reply at all
  ("help",)              the help lines, then ok
  ("error", why)         exactly one `error: ...` line, and nothing moves
  ("ok", command, args)  ok (after any report lines); `args` says what it does
  ("device", command)    it parses, but whether it is refused depends on what only the device
                         computes (IK for G0, a configuration's validity for M250, the upload and
                         the stored program for M800-M802 and M804)
"""

import math
import struct

# Paper arm limits (deg), base first, and its home pose.
LIMITS = [(-90, 90), (0, 180), (-90, 90), (-90, 90), (-90, 90), (0, 180)]
HOME = [0.0, 90.0, 0.0, 0.0, 0.0, 90.0]
JOINT_LETTERS = "BSEWRG"

KNOWN = {("G", 0), ("G", 1), ("G", 28), ("J", None), ("M", 0), ("M", 17), ("M", 18),
         ("M", 112), ("M", 114), ("M", 115), ("M", 250), ("M", 251), ("M", 500), ("M", 501), ("M", 502),
         ("M", 503), ("M", 800), ("M", 801), ("M", 802), ("M", 803), ("M", 804)}
# The stored program's commands: whether one is taken depends on the upload and what is stored,
# which only the device knows; M803 (a report) is the exception.
PROGRAM = {("M", 800), ("M", 801), ("M", 802), ("M", 804)}
NO_PARAMS = {("G", 28): "home", ("M", 0): "stop", ("M", 112): "estop", ("M", 17): "attach",
             ("M", 18): "detach", ("M", 114): "report", ("M", 115): "info",
             ("M", 500): "store", ("M", 501): "load", ("M", 502): "factory",
             ("M", 503): "config"}
# Reply lines before `ok`.
REPORT_LINES = {"report": 2, "info": 1, "config": 9}

WHITESPACE = " \t\n\r\x0b\x0c"  # Rust's char::is_whitespace over ASCII
ASCII_WS = " \t\n\r\x0c"  # Rust's is_ascii_whitespace
NUMBER_CHARS = set("0123456789.-+")


class TextError(Exception):
    pass


def is_alpha(c):
    return ("A" <= c <= "Z") or ("a" <= c <= "z")


def f32(s):
    """Rust's `str::parse::<f32>` for the characters a number may hold, or None."""
    if not s or s.count(".") > 1 or any(c in "+-" for c in s[1:]):
        return None
    body = s[1:] if s[0] in "+-" else s
    if not body or body == "." or not all(c.isdigit() or c == "." for c in body):
        return None
    v = float(s)
    try:
        return struct.unpack("<f", struct.pack("<f", v))[0]
    except OverflowError:
        return math.inf if v > 0 else -math.inf


def words(rest):
    values = {}
    while True:
        rest = rest.lstrip(WHITESPACE)
        if not rest:
            return values
        if not is_alpha(rest[0]):
            raise TextError("expected a parameter letter")
        letter = rest[0].upper()
        rest = rest[1:].lstrip(WHITESPACE)
        end = 0
        while end < len(rest) and rest[end] in NUMBER_CHARS:
            end += 1
        number, rest = rest[:end], rest[end:]
        if not number:
            raise TextError("%s needs a number" % letter)
        v = f32(number)
        if v is None or not math.isfinite(v):
            raise TextError("%s has a number that does not parse" % letter)
        if letter in values:
            raise TextError("%s given twice" % letter)
        values[letter] = v


def only(values, allowed):
    for letter in values:
        if letter not in allowed:
            raise TextError("this command takes no %s" % letter)


def integer(values, letter, lo, hi):
    v = values.get(letter)
    if v is None:
        return None
    if lo <= v <= hi and v == float(int(v)):
        return int(v)
    raise TextError("%s out of range" % letter)


def speed(values, letter):
    v = values.get(letter)
    if v is not None and not 1 <= v <= 600:
        raise TextError("%s must be 1 to 600 deg/s" % letter)
    return v


def scaled(values, letter, scale, lo, hi):
    v = values.get(letter)
    if v is None:
        return None
    s = struct.unpack("<f", struct.pack("<f", v * scale))[0]
    if not lo <= s <= hi:
        raise TextError("%s out of range" % letter)
    return s


def parse(line):
    """("silent",), ("help",) or (command name, parameters); raises TextError."""
    if ";" in line:
        line = line[:line.index(";")]
    line = line.strip(WHITESPACE)
    if not line:
        return ("silent",)
    if line.lower() == "help" or line == "?":
        return ("help",)
    first = line[0].upper()
    if not is_alpha(first):
        raise TextError("unknown command")
    after = line[1:]
    digits = 0
    while digits < len(after) and after[digits].isdigit():
        digits += 1
    number, rest = after[:digits], after[digits:]
    if rest and not (rest[0] in ASCII_WS or is_alpha(rest[0])):
        raise TextError("unknown command")
    code = None
    if number:
        if int(number) > 65535:  # too large for any command: unknown, not "no number"
            raise TextError("unknown command")
        code = int(number)
    if (first, code) not in KNOWN:
        raise TextError("unknown command")
    key = (first, code)
    if key in PROGRAM:
        return ("program", {})
    values = words(rest)
    if key == ("M", 803):
        only(values, "")
        return ("program_report", values)
    if key == ("G", 0):
        only(values, "XYZPF")
        if not any(c in values for c in "XYZ"):
            raise TextError("give at least one coordinate or joint")
        speed(values, "F")
        return ("move_to", values)
    if key in (("G", 1), ("J", None)):
        only(values, "BSEWRGTF")
        if not any(c in values for c in JOINT_LETTERS):
            raise TextError("give at least one coordinate or joint")
        integer(values, "T", 0, 60000)
        speed(values, "F")
        return ("move_joints", values)
    if key in NO_PARAMS:
        only(values, "")
        return (NO_PARAMS[key], values)
    if key == ("M", 250):
        only(values, "JLUHPZKDABV")
        j = integer(values, "J", 0, 5)
        if j is None:
            raise TextError("this command needs J")
        for letter in "LUHP":
            scaled(values, letter, 100.0, -32767, 32767)
        scaled(values, "Z", 1.0, -32767, 32767)
        scaled(values, "K", 1000.0, 0, 65535)
        integer(values, "D", 0, 1)
        scaled(values, "A", 1.0, 0, 65535)
        scaled(values, "B", 1.0, 0, 65535)
        speed(values, "V")
        return ("set_joint", values)
    if key == ("M", 251):
        only(values, "TD")
        integer(values, "T", 0, 60000)
        integer(values, "D", 0, 1)
        return ("set_watchdog", values)
    raise AssertionError("unreachable")


def outcome(line, target=HOME):
    """What the device should answer to `line` with its joints' targets at `target` (deg)."""
    try:
        parsed = parse(line)
    except TextError as e:
        return ("error", str(e))
    if parsed[0] in ("silent", "help"):
        return parsed
    name, values = parsed
    if name == "move_joints":
        new = list(target)
        for i, letter in enumerate(JOINT_LETTERS):
            if letter in values:
                new[i] = values[letter]
        for i, (lo, hi) in enumerate(LIMITS):
            # Within a hundredth of a limit the device's f32 radians decide: not predicted.
            if min(abs(new[i] - lo), abs(new[i] - hi)) < 0.01:
                return ("device", name)
            if not lo <= new[i] <= hi:
                return ("error", "%s target is outside its limits" % JOINT_LETTERS[i])
        return ("ok", name, {"joints": new})
    if name == "set_watchdog":
        t = values.get("T")
        if t is not None and 0 < t < 40:
            return ("error", "watchdog timeout below 40 ms")
        return ("ok", name, {})
    if name in ("move_to", "set_joint", "program"):
        return ("device", name)
    if name == "program_report":
        return ("ok", name, {"lines": 1})
    return ("ok", name, {"lines": REPORT_LINES.get(name, 0)})
