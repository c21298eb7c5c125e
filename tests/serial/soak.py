#!/usr/bin/env python3
"""Soak: the page's set-joints stream over a flaky line, against firmware-sim.

Starts firmware-sim, waits out its soft start (a status saying idle), then streams set-joints
frames (stream mode, a unique sequence number each, an in-limit pose that moves smoothly) at
--rate-hz for --seconds, damaging some on the way:

  flipped       1-3 random bits flipped anywhere in the frame, its two 0x00 delimiters included
  cut           the frame truncated: its closing 0x00 lost and more
  unterminated  (a cut that took only the closing 0x00) the frame is intact: the next frame's
                opening 0x00 closes it, so it must be acked like a good one

The last frame is always good. It then keeps the watchdog fed with heartbeats until the arm
settles and reports: frames sent good / flipped / cut, damaged frames accepted (an ack carrying a
damaged frame's seq), good frames acked and which were not (with the frame before each), nacks,
status frames, their rate and worst gap, the device's rx_errors, and the final pose against the
last good command.

Exit status 1 when a damaged frame was accepted, a good frame went unacked (or was nacked), or the
final pose is not the last good command within 0.01 deg; 0 otherwise.

    python3 tests/serial/soak.py [--seconds 60] [--rate-hz 50] [--flip-percent 2]
                                 [--cut-percent 0.5] [--seed 1] [--json] [--binary PATH]

The binary is --binary, else FIRMWARE_SIM, else cargo builds it (see sim.py).
"""

import argparse
import bisect
import json
import math
import random
import sys
import time

import reachlab_link as link
from chip import Chip, is_chip
from sim import Sim

# Heartbeats (soft start, settling) use seq 0; set-joints frames use 1..65535, cycling.
HEARTBEAT_SEQ = 0
# Final pose tolerance: 0.01 deg, one unit of the wire's centidegrees.
POSE_TOLERANCE_CDEG = 1
TX_OVERFLOW = 1 << 5


def pose_cdeg(t):
    """An in-limit pose at time t (s), every joint on its own slow sine (at most ~71 deg/s, under
    the default 90 deg/s, so the arm keeps up). Limits: base, elbow, wrist pitch, roll +-90;
    shoulder and gripper 0-180."""
    tau = 2 * math.pi
    deg = [
        60 * math.sin(tau * t / 8),
        90 + 40 * math.sin(tau * t / 11),
        50 * math.sin(tau * t / 6 + 1),
        50 * math.sin(tau * t / 9 + 2),
        50 * math.sin(tau * t / 5),
        90 + 45 * math.sin(tau * t / 4),
    ]
    return [round(d * 100) for d in deg]


# Frames whose bytes were damaged: none may be acked. The others ("good", and "unterminated":
# only the closing zero lost) must all be.
DAMAGED = ("flipped", "cut")


def damage(rng, good, flip_percent, cut_percent):
    """(kind, bytes, detail) for one frame: "good", "unterminated", "flipped" or "cut"."""
    r = rng.random() * 100
    if r < flip_percent:
        bits = rng.sample(range(len(good) * 8), rng.randint(1, 3))
        bad = bytearray(good)
        for b in bits:
            bad[b // 8] ^= 1 << (b % 8)
        where = sorted({b // 8 for b in bits})
        # Which delimiter, if any, the flips hit: the kind of flip that used to cost the next
        # frame too (the closing one).
        delims = [name for i, name in ((0, "opening"), (len(good) - 1, "closing")) if i in where]
        return "flipped", bytes(bad), {"bytes": where, "bits": sorted(bits),
                                       "delimiters": delims}
    if r < flip_percent + cut_percent:
        keep = rng.randrange(2, len(good))  # the opening zero and at least one byte more
        if keep == len(good) - 1:
            # Only the closing zero lost: the frame itself is intact, and the next frame's
            # opening zero closes it, so it must be acked like a good one.
            return "unterminated", good[:keep], {"kept": keep, "of": len(good)}
        return "cut", good[:keep], {"kept": keep, "of": len(good)}
    return "good", good, None


def wait_idle(sim, timeout):
    """Heartbeats until a status says idle (the soft start is over)."""
    sim.wait_for(lambda m: m["type"] == "Status" and m["state"] == "idle",
                 timeout=timeout, heartbeat_seq=HEARTBEAT_SEQ)


def run_soak(seconds=60.0, rate_hz=50.0, flip_percent=2.0, cut_percent=0.5, seed=1,
             binary=None, settle_timeout=15.0):
    """Runs one soak; returns the report (a dict, JSON-ready). report["failures"] lists what
    failed, empty when it passed."""
    rng = random.Random(seed)
    # The emulated chip under `cargo xtask test chip` (REACHLAB_DEVICE=chip), else firmware-sim.
    sim = Chip() if is_chip() and binary is None else Sim(binary)
    try:
        sim.send(link.hello())
        sim.wait_for(lambda m: m["type"] == "Hello", timeout=10)
        wait_idle(sim, timeout=20)
        before = sim.statuses()[-1]
        sim.messages.clear()
        sim.errors.clear()

        frames = []  # (seq, kind, sent_at, joints, detail)
        period = 1.0 / rate_hz
        n = max(1, int(round(seconds * rate_hz)))
        start = time.monotonic()
        anchor = start
        for i in range(n):
            due = anchor + i * period
            while True:
                now = time.monotonic()
                if now >= due:
                    break
                sim.pump()
            if now - due > 2 * period:
                # Stalled (a loaded machine): carry on from now rather than send a burst.
                anchor += now - due
            seq = i % 65535 + 1
            joints = pose_cdeg(i * period)
            good = link.set_joints(seq, joints)
            if i == n - 1:
                kind, data, detail = "good", good, None
            else:
                kind, data, detail = damage(rng, good, flip_percent, cut_percent)
            sim.send(data)
            frames.append((seq, kind, time.monotonic(), joints, detail))
            sim.pump()
        stream_end = time.monotonic()

        # Settle: keep the watchdog fed until the arm is idle on the last good frame's seq, or
        # (if that frame was lost) idle for a while after the stream ended.
        last_good = frames[-1]
        final = None
        deadline = stream_end + settle_timeout
        next_beat = 0.0
        seen = 0
        while time.monotonic() < deadline:
            if time.monotonic() >= next_beat:
                sim.send(link.heartbeat(HEARTBEAT_SEQ))
                next_beat = time.monotonic() + 0.1
            sim.pump()
            for t, m in sim.messages[seen:]:
                if m["type"] != "Status" or m["state"] != "idle":
                    continue
                if m["seq"] == last_good[0] and t > stream_end + 0.2:
                    final = m
                elif t > stream_end + 3.0:
                    final = m
            seen = len(sim.messages)
            if final is not None:
                break
    finally:
        rc = sim.close()

    return summarise(frames, sim, before, final, start, stream_end, rc,
                     dict(seconds=seconds, rate_hz=rate_hz, flip_percent=flip_percent,
                          cut_percent=cut_percent, seed=seed))


def summarise(frames, sim, before, final, start, stream_end, rc, params):
    # Attribute each ack / nack to the latest frame with its seq sent before it arrived (seqs
    # only repeat after 65535 frames, 22 minutes at 50 Hz).
    by_seq = {}
    for idx, (seq, _, sent_at, _, _) in enumerate(frames):
        by_seq.setdefault(seq, ([], []))
        by_seq[seq][0].append(sent_at)
        by_seq[seq][1].append(idx)

    def frame_of(seq, t):
        if seq not in by_seq:
            return None
        times, idxs = by_seq[seq]
        k = bisect.bisect_right(times, t) - 1
        return idxs[k] if k >= 0 else None

    acked, nacked = {}, {}
    stray_acks = 0
    for t, m in sim.messages:
        if m["type"] not in ("Ack", "Nack") or m["seq"] == HEARTBEAT_SEQ:
            continue
        idx = frame_of(m["seq"], t)
        if idx is None:
            stray_acks += 1
            continue
        if m["type"] == "Ack":
            acked.setdefault(idx, t)
        else:
            nacked.setdefault(idx, m["reason"])

    kinds = [f[1] for f in frames]
    counts = {k: kinds.count(k) for k in ("good", "unterminated", "flipped", "cut")}
    damaged_accepted = [frames[i][0] for i in sorted(acked) if kinds[i] in DAMAGED]
    unacked = []
    for i, f in enumerate(frames):
        if f[1] not in DAMAGED and i not in acked:
            prev = frames[i - 1] if i > 0 else None
            unacked.append({
                "seq": f[0],
                "nack": nacked.get(i),
                "after": None if prev is None else {"seq": prev[0], "kind": prev[1],
                                                    "detail": prev[4]},
            })
    round_trips = sorted((acked[i] - frames[i][2]) * 1000 for i in acked if kinds[i] == "good")

    statuses = [(t, m) for t, m in sim.messages if m["type"] == "Status"]
    in_stream = [t for t, _ in statuses if start <= t <= stream_end]
    gaps = [b - a for a, b in zip(in_stream, in_stream[1:])]
    stream_s = stream_end - start
    last_status = statuses[-1][1] if statuses else None
    tx_overflow = sum(1 for _, m in statuses if m["flags"] & TX_OVERFLOW)

    last_good = next(f for f in reversed(frames) if f[1] == "good")
    if final is not None:
        diff = [a - b for a, b in zip(final["joints"], last_good[3])]
        worst = max(abs(d) for d in diff)
        pose = {"commanded_cdeg": last_good[3], "device_cdeg": final["joints"],
                "final_seq": final["seq"], "last_good_seq": last_good[0],
                "worst_error_deg": worst / 100, "ok": worst <= POSE_TOLERANCE_CDEG}
    else:
        pose = {"commanded_cdeg": last_good[3], "device_cdeg": None,
                "last_good_seq": last_good[0], "ok": False,
                "why": "the arm never reported idle after the stream"}

    failures = []
    if damaged_accepted:
        failures.append("%d damaged frames accepted (seq %s)"
                        % (len(damaged_accepted), damaged_accepted[:20]))
    intact = counts["good"] + counts["unterminated"]
    if unacked:
        failures.append("%d of %d intact frames not acked (seq %s)"
                        % (len(unacked), intact, [u["seq"] for u in unacked][:20]))
    if not pose["ok"]:
        failures.append("final pose is not the last good command: %s" % pose)
    if rc != 0:
        failures.append("firmware-sim exit status %s" % rc)

    return {
        "params": params,
        "stream_seconds": round(stream_s, 3),
        "frames": {"sent": len(frames), **counts},
        "damaged_accepted": len(damaged_accepted),
        "damaged_accepted_seqs": damaged_accepted,
        "good_acked": intact - len(unacked),
        "good_unacked": unacked,
        "nacks": len(nacked),
        "nack_reasons": sorted(set(nacked.values())),
        "stray_acks": stray_acks,
        "ack_round_trip_ms": {
            "p50": round(round_trips[len(round_trips) // 2], 2) if round_trips else None,
            "max": round(round_trips[-1], 2) if round_trips else None,
        },
        "status": {
            "received": len(statuses),
            "during_stream": len(in_stream),
            "rate_hz": round(len(in_stream) / stream_s, 2) if stream_s > 0 else None,
            "worst_gap_ms": round(max(gaps) * 1000, 1) if gaps else None,
            "tx_overflow_flagged": tx_overflow,
        },
        "rx_errors": {
            "before": before["rx_errors"],
            "last_status": last_status["rx_errors"] if last_status else None,
        },
        "host_decode_errors": len(sim.errors),
        "final_pose": pose,
        "exit_status": rc,
        "failures": failures,
    }


def describe(r):
    f, s, p = r["frames"], r["status"], r["params"]
    out = [
        "soak: %.1f s at %g Hz, %g%% flipped, %g%% cut, seed %s"
        % (r["stream_seconds"], p["rate_hz"], p["flip_percent"], p["cut_percent"], p["seed"]),
        "  frames sent       %d: %d good, %d unterminated (intact), %d flipped, %d cut"
        % (f["sent"], f["good"], f["unterminated"], f["flipped"], f["cut"]),
        "  damaged accepted  %d" % r["damaged_accepted"],
        "  intact acked      %d of %d" % (r["good_acked"], f["good"] + f["unterminated"]),
    ]
    for u in r["good_unacked"]:
        a = u["after"]
        out.append("    not acked: seq %d%s, after %s"
                   % (u["seq"], " (nack %s)" % u["nack"] if u["nack"] else "",
                      "nothing" if a is None else "%s seq %d %s" % (a["kind"], a["seq"],
                                                                    a["detail"] or "")))
    rt = r["ack_round_trip_ms"]
    out += [
        "  nacks             %d %s" % (r["nacks"], r["nack_reasons"] or ""),
        "  ack round trip    p50 %s ms, max %s ms" % (rt["p50"], rt["max"]),
        "  status frames     %d (%d while streaming): %s Hz, worst gap %s ms%s"
        % (s["received"], s["during_stream"], s["rate_hz"], s["worst_gap_ms"],
           ", TX_OVERFLOW flagged in %d" % s["tx_overflow_flagged"]
           if s["tx_overflow_flagged"] else ""),
        "  rx_errors         %s (%s before the stream)"
        % (r["rx_errors"]["last_status"], r["rx_errors"]["before"]),
    ]
    fp = r["final_pose"]
    if fp["device_cdeg"] is None:
        out.append("  final pose        %s" % fp["why"])
    else:
        out.append("  final pose        %s: device %s (seq %d) vs last good %s (seq %d), worst "
                   "%.2f deg" % ("ok" if fp["ok"] else "WRONG", fp["device_cdeg"],
                                 fp["final_seq"], fp["commanded_cdeg"], fp["last_good_seq"],
                                 fp["worst_error_deg"]))
    if r["host_decode_errors"]:
        out.append("  host decode errors %d" % r["host_decode_errors"])
    out.append("  result            %s" % ("; ".join(r["failures"]) or "pass"))
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=60.0, help="how long to stream (default 60)")
    ap.add_argument("--rate-hz", type=float, default=50.0, help="set-joints frames a second")
    ap.add_argument("--flip-percent", type=float, default=2.0,
                    help="share of frames with 1-3 bits flipped (default 2)")
    ap.add_argument("--cut-percent", type=float, default=0.5,
                    help="share of frames cut short (default 0.5)")
    ap.add_argument("--seed", type=int, default=1, help="seed for which frames are damaged, how")
    ap.add_argument("--json", action="store_true", help="print the report as JSON")
    ap.add_argument("--binary", help="firmware-sim to run (default FIRMWARE_SIM, else cargo)")
    a = ap.parse_args(argv)
    if a.seconds <= 0 or a.rate_hz <= 0 or a.flip_percent < 0 or a.cut_percent < 0 \
            or a.flip_percent + a.cut_percent > 100:
        ap.error("seconds and rate must be positive, the percentages 0-100 in all")
    r = run_soak(a.seconds, a.rate_hz, a.flip_percent, a.cut_percent, a.seed, a.binary)
    print(json.dumps(r, indent=2) if a.json else describe(r))
    return 1 if r["failures"] else 0


if __name__ == "__main__":
    sys.exit(main())
