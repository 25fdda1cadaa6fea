#!/usr/bin/env python3
"""hetools.score_disk on SIM_TRUTHs made here from config/scenes/drive_slot.ini's slot: the disk
placed exactly in its slot scores 0 mm / 0 deg and inserted; moved across and along the slot,
turned about the slot's depth and tilted about its edge it scores what was done; a jam or an
edge short of 5 mm past the mouth is not inserted; a scene without a cavity has no score."""
import math
import types
import unittest

import numpy as np

import helpers as H  # noqa: F401  (paths: hetools importable)
from hetools import geom, score_disk

SCENE = "config/scenes/drive_slot.ini"
HALF_W, H_MM, TH = 45.0, 94.0, 3.0     # the disk: 90 x 94 x 3 mm


def truth(slot, offset_C=(0, 0, -10), rot_C=(0, 0, 0), jammed=False):
    """A sim_truth_t-like object with the disk's corners: its leading edge's middle (at
    mid-thickness) at offset_C in the slot's frame, its axes C's turned by the rotation vector
    rot_C (in C)."""
    R = slot["R_WC"] @ geom.so3_exp(np.array(rot_C, float))
    mid = slot["mouth_mm"] + slot["R_WC"] @ np.array(offset_C, float)
    front = mid + R[:, 0] * TH / 2
    pts = {"tool.bl": front - R[:, 1] * HALF_W, "tool.br": front + R[:, 1] * HALF_W}
    pts["tool.tl"] = pts["tool.bl"] + R[:, 2] * H_MM
    pts["tool.tr"] = pts["tool.br"] + R[:, 2] * H_MM
    return types.SimpleNamespace(point_names=list(pts), points_mm=[list(p) for p in pts.values()],
                                 tool_jammed=jammed, tool_jam_wall="slot.left" if jammed else "")


class ScoreDisk(unittest.TestCase):
    def setUp(self):
        self.slot = score_disk.slot_of(SCENE)
        self.assertIsNotNone(self.slot)
        self.assertEqual(self.slot["thickness_mm"], TH)

    def test_score_disk__exact_is_zero(self):
        s = score_disk.final(truth(self.slot), SCENE, (0, 5_500_000))
        self.assertAlmostEqual(s["final"]["lateral_error_mm"], 0, places=6)
        self.assertAlmostEqual(s["final"]["angle_error_deg"], 0, places=6)
        self.assertIs(s["final"]["inserted"], True)
        self.assertAlmostEqual(s["disk"]["depth_mm"], 10, places=6)
        self.assertEqual(s["disk"]["seconds"], 5.5)

    def test_score_disk__offsets_and_turns_scored(self):
        s = score_disk.score(truth(self.slot, (0.5, -0.7, -8)), self.slot)
        self.assertAlmostEqual(s["final"]["lateral_error_mm"], math.hypot(0.5, 0.7), places=3)
        self.assertAlmostEqual(s["disk"]["across_mm"], 0.5, places=3)
        self.assertAlmostEqual(s["disk"]["along_mm"], -0.7, places=3)
        # turned about the depth and in the slot's plane (the edge turns), tilted about the edge
        for rot, edge in (((0, 0, math.radians(2)), 2.0), ((math.radians(1.5), 0, 0), 1.5),
                          ((0, math.radians(1.5), 0), 0.0)):
            s = score_disk.score(truth(self.slot, rot_C=rot), self.slot)
            self.assertAlmostEqual(s["final"]["angle_error_deg"], math.degrees(np.linalg.norm(rot)),
                                   places=3)
            self.assertAlmostEqual(s["disk"]["edge_angle_deg"], edge, places=3)

    def test_score_disk__jam_or_short_is_not_inserted(self):
        s = score_disk.score(truth(self.slot, jammed=True), self.slot)
        self.assertIs(s["final"]["inserted"], False)
        self.assertEqual(s["disk"]["jam_wall"], "slot.left")
        s = score_disk.score(truth(self.slot, (0, 0, -4)), self.slot)
        self.assertIs(s["final"]["inserted"], False)

    def test_score_disk__no_slot_no_score(self):
        self.assertIsNone(score_disk.final(truth(self.slot), "config/scene.ini"))
        self.assertIsNone(score_disk.final(None, SCENE))


if __name__ == "__main__":
    unittest.main(verbosity=2)
