"""The tower's score (tools/handeye demo on a scene of blocks): how well each block sits on the
one below, from the simulator's TRUE block poses (SIM_TRUTH) — scoring only, nothing here is
on a control path.

While the task runs, a Watcher follows SIM_TRUTH: for each block the times it was held
(gripper_holding) and the time it was let go (the last sample it was held). After the task it
waits until SETTLE_S after the last release and takes the final poses; score() judges each
block against the block below it (of the lower blocks, the one whose top-face centre is nearest
its bottom-face centre; a block with none lower stands on the table):

  placement_error_mm   distance from the block's bottom-face centre to the top-face centre of
                       the block below, mm (SIM_TRUTH block_p_mm is the bottom-face centre)
  placement_error_deg  the angle of the rotation between the two blocks, least over the
                       footprint's symmetry (quarter turns about the vertical for a square
                       footprint, half turns otherwise), degrees
  seconds              the time from the previous block's release (the first: the task's
                       start) to this block's release, s (None: never held and let go)

A block on the table has no placement error (None). "tower_standing" is true when the blocks
form one stack (one block on the table, each other one on a block below it: its bottom within
CONTACT_MM of that block's top) and each is within TARGET_MM and TARGET_DEG of the one below,
SETTLE_S after the last release.
"""
import math
import time

import numpy as np

from hetools import channels, geom, ini

SETTLE_S = 5.0       # the tower must stand this long after the last release
CONTACT_MM = 2.0     # a block's bottom within this of the top of the one below stands on it
TARGET_MM = 1.0      # each block within 1 mm and 1 degree of the one below
TARGET_DEG = 1.0


def scene_sizes(path):
    """{block name: (x, y, z) size, mm} of the [block.NAME] sections of a scene file."""
    out = {}
    for name, sec in ini.load(path).items():
        if name.startswith("block.") and "size_mm" in sec.items:
            v = [float(x) for x in str(sec.items["size_mm"]).replace(",", " ").split()]
            if len(v) == 3:
                out[name[len("block."):]] = tuple(v)
    return out


def _rz(deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def placement(below, above, size_below, size_above):
    """(error_mm, error_deg) of block above on block below; each a (p_mm, q) pose of its
    bottom-face centre, W (q = (w, x, y, z)); sizes (x, y, z) mm."""
    Rb, Ra = geom.quat_matrix(below[1]), geom.quat_matrix(above[1])
    h = size_below[2]
    top = [below[0][i] + Rb[i, 2] * h for i in range(3)]
    err_mm = math.dist(top, above[0])
    square = (abs(size_below[0] - size_below[1]) < 1e-6 and abs(size_above[0] - size_above[1]) < 1e-6)
    turns = (0, 90, 180, 270) if square else (0, 180)
    err_deg = min(geom.rotation_angle_deg(Rb @ _rz(t), Ra) for t in turns)
    return err_mm, err_deg


def _below(poses, sizes, name):
    """The block name stands on or over: of the blocks lower than it, the one whose top-face
    centre is nearest its bottom-face centre; None for a block with none lower (on the table)."""
    z = poses[name][0][2]
    lower = [n for n in poses if n != name and poses[n][0][2] < z - CONTACT_MM]
    return min(lower, key=lambda n: placement(poses[n], poses[name], sizes[n], sizes[name])[0],
               default=None)


def score(poses, sizes, released=None, t0=None):
    """The tower's score. poses: {name: (p_mm, q)} (the final true poses); sizes: {name: (x, y,
    z) mm}; released: {name: release time s}; t0: the task's start, s. Returns {"blocks": [...]
    in the order they were let go (the others after, lowest first), "tower_standing": bool}
    (module doc); each block also names the block it stands "on" (None: on the table, or not
    in contact)."""
    released = released or {}
    order = sorted(poses, key=lambda n: (released.get(n, math.inf), poses[n][0][2]))
    blocks, bases, ok, prev_t = [], 0, bool(order), t0
    for name in order:
        entry = {"name": name, "placement_error_mm": None, "placement_error_deg": None,
                 "seconds": None, "on": None}
        t = released.get(name)
        if t is not None and prev_t is not None:
            entry["seconds"] = round(t - prev_t, 3)
        prev_t = t if t is not None else prev_t
        below = _below(poses, sizes, name)
        if below is None:
            bases += 1
        else:
            gap = poses[name][0][2] - (poses[below][0][2] + sizes[below][2])
            mm, deg = placement(poses[below], poses[name], sizes[below], sizes[name])
            on = abs(gap) <= CONTACT_MM and mm < 0.5 * min(sizes[below][:2])
            entry.update(placement_error_mm=round(mm, 3), placement_error_deg=round(deg, 3),
                         on=below if on else None)
            ok = ok and on and mm <= TARGET_MM and deg <= TARGET_DEG
        blocks.append(entry)
    return {"blocks": blocks, "tower_standing": ok and bases == 1}


def watch(lc, prefix, h, scene_path):
    """A Watcher for a scene file with blocks (from now on), else None."""
    try:
        sizes = scene_sizes(scene_path) if scene_path else {}
    except ini.IniError:
        return None
    return Watcher(lc, prefix, h, sizes) if sizes else None


class Watcher:
    """Follows SIM_TRUTH from now: the blocks' holds and releases, the final poses."""

    def __init__(self, lc, prefix, h, sizes):
        self.lc, self.h, self.sizes = lc, h, sizes
        self.truth = None
        self.t0 = None
        self.held = {}          # name -> the last SIM_TRUTH time it was held, s
        self.sub = lc.subscribe(channels.name(channels.SIM_TRUTH, prefix), self._on)

    def _on(self, channel, data):
        try:
            m = self.h.sim_truth_t.decode(data)
        except Exception:
            return
        self.truth = m
        t = m.utime / 1e6
        if self.t0 is None:
            self.t0 = t
        if 0 <= m.gripper_holding < m.nblocks:
            self.held[m.block_names[m.gripper_holding]] = t

    def released(self):
        """{name: release time s} of the blocks held and let go (not held now)."""
        holding = None
        m = self.truth
        if m is not None and 0 <= m.gripper_holding < m.nblocks:
            holding = m.block_names[m.gripper_holding]
        return {n: t for n, t in self.held.items() if n != holding}

    def summary(self, notes):
        """The demo summary's tower keys after the task: {"blocks", "tower_standing",
        "tower_settled_s"} (finish()), printed; {} (a note) without blocks in SIM_TRUTH."""
        try:
            r = self.finish()
        except ValueError as e:
            notes.append(f"tower not scored: {e}")
            return {}
        if r is None:
            notes.append("tower not scored: no blocks in SIM_TRUTH")
            return {}
        for b in r["blocks"]:
            if b["on"] is not None or b["placement_error_mm"] is not None:
                print(f"tower: block {b['name']} on {b['on'] or '(no block)'}: "
                      f"{b['placement_error_mm']} mm, {b['placement_error_deg']} deg, "
                      f"{b['seconds']} s", flush=True)
        print(f"tower: standing {str(r['tower_standing']).lower()} ({r['settled_s']} s after the "
              f"last release)", flush=True)
        return {"blocks": r["blocks"], "tower_standing": r["tower_standing"],
                "tower_settled_s": r["settled_s"]}

    def finish(self, settle_s=SETTLE_S, timeout_s=None):
        """Waits until settle_s after the last release (at most timeout_s, default settle_s + 5)
        and scores the poses then. Returns score() plus "settled_s" (the time waited after the
        last release), or None without blocks in SIM_TRUTH."""
        end = time.monotonic() + (settle_s + 5.0 if timeout_s is None else timeout_s)
        rel = self.released()
        last = max(rel.values(), default=self.t0)
        while time.monotonic() < end and (self.truth is None or
                                          self.truth.utime / 1e6 < (last or 0) + settle_s):
            self.lc.handle_timeout(50)
        self.lc.unsubscribe(self.sub)
        m = self.truth
        if m is None or m.nblocks == 0:
            return None
        poses = {m.block_names[i]: (tuple(m.block_p_mm[i]), tuple(m.block_q[i]))
                 for i in range(m.nblocks)}
        sizes = self.sizes
        missing = [n for n in poses if n not in sizes]
        if missing:
            raise ValueError(f"no size for block(s) {', '.join(missing)} in the scene file")
        out = score(poses, sizes, self.released(), self.t0)
        out["settled_s"] = round(m.utime / 1e6 - last, 3) if last is not None else None
        return out
