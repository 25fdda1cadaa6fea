"""The demo's timing figures: the latency split capture -> FEATURES -> TWIST, the host stalls
the processes' event loops saw, and how far a move went past its station.

Latency split, from an LCM log of the bus (docs/system.md "The demo's figures"):
  capture_to_features  FEATURES received by the log's recorder - FEATURES.utime (the frame's
                       capture time): FEATURES carries no publish time, so the recorder's receive
                       time stands in for it (it adds the recorder's own wake-up)
  tracking             FEATURES.process_us: the tracker's time on the frame (part of the above)
  features_to_twist    TWIST.utime (when the daemon computed it) - that frame's FEATURES receive
                       time
  capture_to_twist     TWIST.utime - TWIST.image_utime
A frame counts once: the first TWIST computed from a given capture time (the cycles that repeat
an old frame, as the watchdog's, are not a frame's latency). Each figure is {p50, p95, p99, n}
in ms.

Host stalls, from the HEARTBEAT counters freezes and frozen_ms that every process's loop keeps
(he/loop.h: a wake-up late by >= 40 ms that run-queue delay does not explain, credited at most
250 ms): a stall of the host stops every process at once, so each process counts it once; the
count is the largest increase of one process's freezes over the window (a sum would count one
stall once per process), worst_ms the largest increase of one process's frozen_ms between two
of its heartbeats that saw a freeze (the sum of the freezes when one interval saw several).
"""
import math


def percentile(xs, q):
    """The q-th percentile of xs (linear between ranks), or None for no values."""
    if not xs:
        return None
    s = sorted(xs)
    k = (len(s) - 1) * q / 100.0
    f = math.floor(k)
    c = min(f + 1, len(s) - 1)
    return s[f] + (s[c] - s[f]) * (k - f)


def spread(xs, digits=3):
    """{p50, p95, p99, n} of xs (None for each percentile when there are none)."""
    out = {}
    for q in (50, 95, 99):
        v = percentile(xs, q)
        out[f"p{q}"] = None if v is None else round(v, digits)
    out["n"] = len(xs)
    return out


def latency_split(features, twists):
    """features: (receive utime, FEATURES.utime, FEATURES.process_us) per FEATURES message;
    twists: (TWIST.utime, TWIST.image_utime) per TWIST, in log order; utimes in us. Returns
    {capture_to_features, tracking, features_to_twist, capture_to_twist}, each spread() in ms."""
    recv = {}
    cap_feat, track = [], []
    for t_recv, cap, proc_us in features:
        if cap <= 0 or cap in recv:
            continue
        recv[cap] = t_recv
        cap_feat.append((t_recv - cap) / 1e3)
        track.append(proc_us / 1e3)
    seen = set()
    feat_twist, cap_twist = [], []
    for t, cap in twists:
        if cap <= 0 or cap in seen:
            continue
        seen.add(cap)
        cap_twist.append((t - cap) / 1e3)
        if cap in recv:
            feat_twist.append((t - recv[cap]) / 1e3)
    return {"capture_to_features": spread(cap_feat), "tracking": spread(track),
            "features_to_twist": spread(feat_twist), "capture_to_twist": spread(cap_twist)}


def host_stalls(heartbeats):
    """heartbeats: (process, pid, freezes, frozen_ms) per HEARTBEAT, in log order (counters
    since the process started; a new pid starts its counters again). Returns {count, worst_ms,
    by_process: {process: {freezes, frozen_ms}}} over the heartbeats given."""
    last, by = {}, {}
    worst = 0
    for name, pid, freezes, frozen_ms in heartbeats:
        prev = last.get(name)
        last[name] = (pid, freezes, frozen_ms)
        acc = by.setdefault(name, {"freezes": 0, "frozen_ms": 0})
        if prev is None or prev[0] != pid or freezes < prev[1]:
            continue
        df, dms = freezes - prev[1], frozen_ms - prev[2]
        acc["freezes"] += df
        acc["frozen_ms"] += dms
        if df > 0:
            worst = max(worst, dms)
    count = max((v["freezes"] for v in by.values()), default=0)
    return {"count": count, "worst_ms": worst if count else 0, "by_process": by}


def overshoot_mm(path):
    """How far a move went past where it ended, along its approach: path is the tool
    positions (x, y, z, mm) from the move's start to its end; the approach is start -> end,
    the overshoot the largest (p - end) . approach_unit over the path, >= 0. None for fewer
    than two positions or a move shorter than 0.1 mm (no approach direction)."""
    if len(path) < 2:
        return None
    p0, pf = path[0], path[-1]
    d = [b - a for a, b in zip(p0, pf)]
    n = math.sqrt(sum(x * x for x in d))
    if n < 0.1:
        return None
    u = [x / n for x in d]
    past = max(sum((p[i] - pf[i]) * u[i] for i in range(3)) for p in path)
    return max(0.0, past)


def read_log(path, prefix="", window=None):
    """(features, twists, heartbeats) of an LCM log as latency_split() and host_stalls() take
    them; window = (first, last) receive utime, us, or None for the whole log. Heartbeats keep
    the last one before the window as each process's starting count."""
    import lcm
    from hetools import channels, lcmutil
    h = lcmutil.types()
    ch_f = channels.name(channels.FEATURES, prefix)
    ch_t = channels.name(channels.TWIST, prefix)
    ch_h = channels.name(channels.HEARTBEAT, prefix)
    lo, hi = window or (-math.inf, math.inf)
    features, twists, before, beats = [], [], {}, []
    for ev in lcm.EventLog(path, "r"):
        if ev.timestamp > hi or ev.channel not in (ch_f, ch_t, ch_h):
            continue
        try:
            if ev.channel == ch_h:
                m = h.heartbeat_t.decode(ev.data)
                c = dict(zip(m.counter_names, m.counter_values))
                if "freezes" not in c:
                    continue
                row = (m.process, m.pid, c["freezes"], c.get("frozen_ms", 0))
                if ev.timestamp >= lo:
                    beats.append(row)
                else:
                    before[m.process] = row
            elif ev.timestamp < lo:
                continue
            elif ev.channel == ch_f:
                m = h.features_t.decode(ev.data)
                features.append((ev.timestamp, m.utime, m.process_us))
            else:
                m = h.twist_t.decode(ev.data)
                twists.append((m.utime, m.image_utime))
        except Exception:           # a message that does not decode is not counted
            continue
    return features, twists, list(before.values()) + beats


def analyse(path, prefix="", window=None):
    """{"latency_split": latency_split(), "host_stalls": host_stalls()} of an LCM log."""
    features, twists, beats = read_log(path, prefix, window)
    return {"latency_split": latency_split(features, twists), "host_stalls": host_stalls(beats)}
