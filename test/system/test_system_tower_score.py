#!/usr/bin/env python3
"""The tower's score (hetools.score_tower), without processes: the placement errors of known
poses (offsets, turns, the footprint's symmetry, a block on the table, a block off the one
below), "tower_standing" against the 1 mm / 1 degree targets, and the Watcher over memq://
following synthetic SIM_TRUTH (holds, releases, the wait until 5 s after the last release); the
face corners hetools.tower_truth places for init-tracker --from-truth --scene."""
import math
import os
import unittest

import helpers as H
from hetools import score_tower as S
from hetools import tower_truth

SCENE = os.path.join(H.ROOT, "config", "scenes", "tower.ini")
CUBE = (40.0, 40.0, 40.0)


def qz(deg):
    """The quaternion (w, x, y, z) of a turn about W's z, degrees."""
    return (math.cos(math.radians(deg) / 2), 0.0, 0.0, math.sin(math.radians(deg) / 2))


def qx(deg):
    return (math.cos(math.radians(deg) / 2), math.sin(math.radians(deg) / 2), 0.0, 0.0)


def qmul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return (w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2)


class Placement(unittest.TestCase):
    def test_score__offsets_and_turns(self):
        below = ((370.0, 0.0, 40.0), qz(-15))
        # 0.6 mm along x, 0.8 mm along y: 1.0 mm; a quarter turn more is the same square
        above = ((370.6, 0.8, 80.0), qz(-15 + 90 + 0.7))
        mm, deg = S.placement(below, above, CUBE, CUBE)
        self.assertAlmostEqual(mm, 1.0, places=6)
        self.assertAlmostEqual(deg, 0.7, places=6)
        # a tilt counts too, and a 45 degree turn is 45 degrees off
        mm, deg = S.placement(below, ((370.0, 0.0, 80.0), qmul(qz(-15), qx(2.0))), CUBE, CUBE)
        self.assertAlmostEqual(deg, 2.0, places=6)
        self.assertAlmostEqual(S.placement(below, ((370, 0, 80), qz(30)), CUBE, CUBE)[1], 45.0,
                               places=6)
        # a footprint that is not square: only half turns are the same
        brick = (40.0, 60.0, 40.0)
        self.assertAlmostEqual(S.placement(below, ((370, 0, 80), qz(75)), brick, brick)[1], 90.0,
                               places=6)
        self.assertAlmostEqual(S.placement(below, ((370, 0, 80), qz(165)), brick, brick)[1], 0.0,
                               places=6)
        # the top of a tilted block below is where its z axis points
        tilted = ((0.0, 0.0, 0.0), qx(90))
        mm, _ = S.placement(tilted, ((0.0, -40.0, 0.0), qx(90)), CUBE, CUBE)
        self.assertAlmostEqual(mm, 0.0, places=6)

    def test_score__tower_standing_and_its_targets(self):
        sizes = S.scene_sizes(SCENE)
        self.assertEqual(sizes, {"a": CUBE, "b": CUBE, "c": CUBE})
        poses = {"b": ((370.0, 0.0, 40.0), qz(-15)),
                 "a": ((370.3, 0.4, 80.0), qz(-15.5)),
                 "c": ((370.0, 0.0, 120.3), qz(-15))}
        r = S.score(poses, sizes, {"a": 30.0, "c": 75.0}, 5.0)
        self.assertTrue(r["tower_standing"], r)
        self.assertEqual([b["name"] for b in r["blocks"]], ["a", "c", "b"])
        a, c, b = r["blocks"]
        self.assertEqual((a["on"], c["on"], b["on"]), ("b", "a", None))
        self.assertAlmostEqual(a["placement_error_mm"], 0.5, places=3)
        self.assertAlmostEqual(a["placement_error_deg"], 0.5, places=3)
        self.assertAlmostEqual(c["placement_error_deg"], 0.5, places=3)
        self.assertEqual((a["seconds"], c["seconds"], b["seconds"]), (25.0, 45.0, None))
        self.assertIsNone(b["placement_error_mm"])
        # just over the targets: standing, but not within them
        for key, pose in (("mm", ((371.2, 0.0, 80.0), qz(-15))), ("deg", ((370, 0, 80), qz(-13.8)))):
            r = S.score(dict(poses, a=pose), sizes, {"a": 30.0, "c": 75.0}, 5.0)
            self.assertFalse(r["tower_standing"], key)
            self.assertEqual(r["blocks"][0]["on"], "b", key)
        # c fell off onto the table: two blocks on the table, the tower is not standing
        r = S.score(dict(poses, c=((340.0, 100.0, 40.0), qz(25))), sizes, {"a": 30.0}, 5.0)
        self.assertFalse(r["tower_standing"])
        self.assertEqual(r["blocks"][0]["on"], "b")
        self.assertEqual([b["placement_error_mm"] for b in r["blocks"][1:]], [None, None])
        # a block lying beside the one below, not on it
        r = S.score({"b": poses["b"], "a": ((370.0, 45.0, 80.0), qz(-15))}, sizes, {}, None)
        self.assertFalse(r["tower_standing"])
        self.assertIsNone(r["blocks"][0]["on"] if r["blocks"][0]["name"] == "a" else
                          r["blocks"][1]["on"])


class FaceCorners(unittest.TestCase):
    def test_tower_truth__block_and_finger_corners(self):
        from handeye import sim_truth_t
        m = sim_truth_t()
        m.nblocks, m.block_names = 2, ["a", "zz"]          # zz: not in the scene, skipped
        m.block_p_mm = [[330.0, -100.0, 40.0], [0.0, 0.0, 0.0]]
        m.block_q = [list(qz(90)), [1.0, 0, 0, 0]]
        m.gripper_present, m.gripper_width_mm = True, 80.0
        m.gripper_p_mm, m.gripper_q = [350.0, 0.0, 100.0], [1.0, 0.0, 0.0, 0.0]
        pts = tower_truth.points(m, SCENE, ["sim.gripper=parallel", "gripper.finger_mm=20,24,50"])
        self.assertEqual(sorted(pts), sorted([f"{o}.{c}" for o in ("a", "gl", "gr")
                                              for c in ("bl", "br", "tr", "tl")]))
        # a turned a quarter: its +x face looks along W's +y; bl at its bottom on its -y side
        for name, want in (("a.bl", (350.0, -80.0, 40.0)), ("a.tr", (310.0, -80.0, 80.0))):
            for got, w in zip(pts[name], want):
                self.assertAlmostEqual(got, w, places=9, msg=name)
        # the fingers' inner bottom corners at the gap's edges, on their faces 10 mm in front
        for name, want in (("gl.br", (360.0, -40.0, 100.0)), ("gr.bl", (360.0, 40.0, 100.0)),
                           ("gl.bl", (360.0, -64.0, 100.0)), ("gr.tr", (360.0, 64.0, 150.0))):
            for got, w in zip(pts[name], want):
                self.assertAlmostEqual(got, w, places=9, msg=name)
        self.assertEqual(tower_truth.finger_size(), (20.0, 8.0, 50.0))   # config/plant.ini


class WatcherOverMemq(unittest.TestCase):
    def test_watcher__releases_and_the_settle_wait(self):
        import lcm
        from handeye import sim_truth_t
        lc = lcm.LCM("memq://")
        h = __import__("hetools.lcmutil", fromlist=["types"]).types()
        w = S.watch(lc, "", h, SCENE)
        self.assertIsNotNone(w)
        self.assertIsNone(S.watch(lc, "", h, os.path.join(H.ROOT, "config", "scene.ini")))
        t0 = 1_700_000_000.0
        poses = {"a": ((330.0, -100.0, 40.0), qz(10)), "b": ((370.0, 0.0, 40.0), qz(-15)),
                 "c": ((340.0, 100.0, 40.0), qz(25))}

        def truth(t, holding):
            m = sim_truth_t()
            m.utime = int(t * 1e6)
            m.nblocks = 3
            m.block_names = ["a", "b", "c"]
            m.block_p_mm = [list(poses[n][0]) for n in m.block_names]
            m.block_q = [list(poses[n][1]) for n in m.block_names]
            m.gripper_present, m.gripper_holding = True, holding
            m.cam_c_mm = [[0.0] * 3, [0.0] * 3]
            m.cam_q = [[1.0, 0, 0, 0], [1.0, 0, 0, 0]]
            lc.publish(H.channels.SIM_TRUTH, m.encode())
            lc.handle_timeout(10)

        truth(t0, -1)
        for k in range(1, 20):                     # a held from 1 s to 19 s
            truth(t0 + k, 0)
        poses["a"] = ((370.2, 0.0, 80.0), qz(-15.3))
        truth(t0 + 20, -1)                         # let go: released at 19 s (the last held)
        self.assertEqual(w.released(), {"a": t0 + 19})
        for k in range(21, 24):                    # 4 s after the release: not yet scored
            truth(t0 + k, -1)
        notes = []
        truth(t0 + 25, -1)                         # 6 s after: settled
        r = w.summary(notes)
        self.assertEqual(notes, [])
        self.assertFalse(r["tower_standing"])      # c is still on the table
        a = r["blocks"][0]
        self.assertEqual((a["name"], a["on"], a["seconds"]), ("a", "b", 19.0))
        self.assertAlmostEqual(a["placement_error_mm"], 0.2, places=3)
        self.assertAlmostEqual(a["placement_error_deg"], 0.3, places=3)
        self.assertGreaterEqual(r["tower_settled_s"], S.SETTLE_S)


if __name__ == "__main__":
    unittest.main()
