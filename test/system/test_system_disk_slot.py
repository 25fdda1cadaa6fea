#!/usr/bin/env python3
"""The disk into its drive's slot (Figure 4, upper left; config/tasks/disk_slot.task): the whole
system from images (the demo: plant, tracker, daemon under the supervisor; port 7852, images
7853), the daemon's camera 1 off the true one by >= 2 cm and 2 deg, one run. The alignment
skill plus the one-camera point puts the disk's leading edge on the line of the drive's guide
tabs, the open-loop insertion takes it 10 mm into the slot's pocket, whose walls would stop a
disk off by more than the clearances (1 mm across, 3 mm along, about 1.3 deg). Asserted on
SIM_TRUTH (scoring only, hetools.score_disk): the task completed, the corners came from the
images, the disk entered without a jam, lateral error <= 1 mm and angle <= 1 deg at the mouth
(the issue's targets)."""
import json
import os
import unittest

import helpers as H

PORT = 7852  # images on 7853
TASK = os.path.join(H.ROOT, "config", "tasks", "disk_slot.task")
LATERAL_MM, ANGLE_DEG = 1.0, 1.0


class DiskSlot(unittest.TestCase):
    def test_system__disk_enters_its_slot_aligned(self):
        d = H.tmpdir("disk-slot")
        r = H.handeye("demo", "--port", str(PORT), "--out", d, "--run-dir",
                      os.path.join(d, "run"), "--task", TASK, timeout=300)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        with open(os.path.join(d, "summary.json")) as f:
            s = json.load(f)
        print(json.dumps({k: s.get(k) for k in ("final", "disk", "stations", "camera_offset")},
                         indent=1))
        self.assertIs(s["completed"], True, s["notes"])
        self.assertEqual(s["acquisition"]["source"], "images")
        self.assertGreaterEqual(s["camera_offset"]["translation_mm"], 20.0)
        self.assertGreaterEqual(s["camera_offset"]["rotation_deg"], 2.0)
        self.assertEqual(set(s["final"]), {"lateral_error_mm", "angle_error_deg", "inserted"})
        self.assertFalse(s["disk"]["jammed"], s["disk"])
        self.assertIs(s["final"]["inserted"], True, s["disk"])
        self.assertGreater(s["disk"]["depth_mm"], 9.0, s["disk"])
        self.assertLessEqual(s["final"]["lateral_error_mm"], LATERAL_MM, s["disk"])
        self.assertLessEqual(s["final"]["angle_error_deg"], ANGLE_DEG, s["disk"])


if __name__ == "__main__":
    unittest.main(verbosity=2)
