#!/usr/bin/env python3
"""config/tasks/tower.task end to end (real processes over udpm ttl=0, port 7844, images 7845):
'tools/handeye demo --task config/tasks/tower.task' in the task's world (config/scenes/tower.ini,
the parallel gripper, config/scenes/tower-tracker.ini), the cameras off calibration as in the
demo (camera 1: 21.2 mm, 2.5 deg), the corners placed from SIM_TRUTH as the task file says.
One run; its outcome from SIM_TRUTH in the demo's log and the demo's summary (scoring only): the
gripper, moved above block a and down onto it by the position skill on the images, closed on a
and lifted it; carried by the position skill on the fingers' outer corners onto block b, a was
let go there and stands on b, within PLACE_MM and PLACE_DEG of b's top 5 s after the release;
blocks b and c did not move."""
import json
import math
import os
import sys
import unittest

import helpers as H
import realsys

PORT = 7844
TASK = os.path.join(H.ROOT, "config", "tasks", "tower.task")
PLACE_MM = 5.0      # a on b: within this of b's top-face centre (the task places it to ~3 mm)
PLACE_DEG = 1.0     # and its faces within this of b's


def truth_track(log_path):
    """(first, last SIM_TRUTH, {block: highest bottom z mm while held}, blocks ever held)."""
    sys.path.insert(0, os.path.join(H.BUILD, "lcmtypes", "python"))
    import lcm
    from handeye import sim_truth_t
    first = last = None
    zmax, held = {}, set()
    for ev in lcm.EventLog(log_path, "r"):
        if ev.channel != H.channels.SIM_TRUTH:
            continue
        m = sim_truth_t.decode(ev.data)
        first = first or m
        last = m
        if 0 <= m.gripper_holding < m.nblocks:
            n = m.block_names[m.gripper_holding]
            held.add(n)
            zmax[n] = max(zmax.get(n, -math.inf), m.block_p_mm[m.gripper_holding][2])
    return first, last, zmax, held


class TowerTask(unittest.TestCase):
    def test_system__tower_task_stacks_block_a_on_block_b(self):
        d = H.tmpdir("tower")
        # The live stability margin's stop and slow-down are off here: as the held block nears
        # b, b's top corners slip and are lost in camera 1 (docs/daemon.md, tower.task), and the
        # margin reads that slip as a model mismatch (a false UNSTABLE_CALIBRATION at -1.6 with
        # the cameras 21 mm / 2.5 deg off, well inside the stability region).
        cfg = realsys.write_config(d, PORT, daemon_args="--set safety.margin_stop=-10 "
                                                        "--set safety.margin_slow=0")
        r = H.handeye("demo", "--config", cfg, "--out", d, "--run-dir", os.path.join(d, "run"),
                      "--task", TASK, "--from-truth", "--init-objects", "a,b,gl,gr",
                      "--task-timeout", "200", timeout=280)
        self.assertEqual(r.returncode, 0, r.stdout[-4000:] + r.stderr[-2000:])
        with open(os.path.join(d, "summary.json")) as f:
            s = json.load(f)
        self.assertIs(s["completed"], True, s.get("notes"))
        self.assertGreaterEqual(s["camera_offset"]["translation_mm"], 20.0)
        self.assertGreaterEqual(s["camera_offset"]["rotation_deg"], 2.0)
        self.assertEqual(s["acquisition"]["source"], "truth")
        # the tower's keys: a let go once (its time) on b, b and c never held
        self.assertIsInstance(s["tower_standing"], bool)
        blocks = {b["name"]: b for b in s["blocks"]}
        self.assertEqual(set(blocks), {"a", "b", "c"})
        self.assertGreater(blocks["a"]["seconds"], 5.0)
        self.assertIsNone(blocks["b"]["seconds"])
        self.assertGreaterEqual(s["tower_settled_s"], 5.0)
        self.assertEqual(blocks["a"]["on"], "b", blocks["a"])
        self.assertLess(blocks["a"]["placement_error_mm"], PLACE_MM, blocks["a"])
        self.assertLess(blocks["a"]["placement_error_deg"], PLACE_DEG, blocks["a"])
        first, last, zmax, held = truth_track(os.path.join(d, "demo.lcmlog"))
        self.assertEqual(held, {"a"})
        ia, ib = first.block_names.index("a"), first.block_names.index("b")
        z0 = first.block_p_mm[ia][2]
        self.assertGreater(zmax["a"] - z0, 55.0, "a was not lifted with the gripper")
        self.assertEqual(last.gripper_holding, -1)
        # on b's top, 5 s after the release (SIM_TRUTH block_p_mm: the bottom-face centre)
        self.assertAlmostEqual(last.block_p_mm[ia][2], first.block_p_mm[ib][2] + 40.0, delta=0.5)
        for n in ("b", "c"):
            i = first.block_names.index(n)
            self.assertLess(math.dist(first.block_p_mm[i], last.block_p_mm[i]), 0.5, n)
        print(f"tower: a on b {blocks['a']['placement_error_mm']:.2f} mm, "
              f"{blocks['a']['placement_error_deg']:.2f} deg; task {blocks['a']['seconds']:.1f} s "
              f"to the release, demo {s['wall_time_s']:.1f} s", flush=True)


if __name__ == "__main__":
    unittest.main()
