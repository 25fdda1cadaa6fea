#!/usr/bin/env python3
"""tools/handeye demo with the processes that exist: the system comes up under the supervisor,
is recorded, plotted, and shut down with nothing left; summary.json has the issue's schema and
says completed = false unless a task really ran, with the latency split, the host stalls and
the rates of the run. Port 7798 (images 7799)."""
import json
import os
import unittest

import helpers as H
from hetools import channels

PORT = 7798  # images on 7799 (config/system.ini: images_port = port + 1)


class Demo(unittest.TestCase):
    def test_system__demo_runs_what_exists_and_reports_honestly(self):
        d = H.tmpdir("demo")
        r = H.handeye("demo", "--port", str(PORT), "--out", d, "--duration", "2",
                      "--run-dir", os.path.join(d, "run"),
                      "--task", os.path.join(d, "no-such.task"), "--bump", timeout=120)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        with open(os.path.join(d, "summary.json")) as f:
            s = json.load(f)
        for k in ("completed", "camera_offset", "stations", "latency_ms"):
            self.assertIn(k, s)
        self.assertIs(s["completed"], False)
        self.assertEqual(s["stations"], [])
        self.assertEqual(set(s["latency_ms"]), {"p50", "p95", "p99", "split"})
        # no task: the split and the stalls of the whole log, the frames of the recording in it
        split = s["latency_ms"]["split"]
        self.assertEqual(set(split), {"capture_to_features", "tracking", "features_to_twist",
                                      "capture_to_twist"})
        self.assertGreater(split["capture_to_features"]["n"], 0)
        self.assertGreater(split["capture_to_features"]["p50"], 0)
        self.assertEqual(set(s["host_stalls"]), {"count", "worst_ms", "by_process"})
        self.assertEqual(set(s["host_stalls"]["by_process"]),
                         {"handeye-plant", "handeye-tracker", "handeyed"})
        self.assertEqual(s["rates"], {"feature_hz": 20, "control_hz": 10})
        self.assertEqual(set(s["camera_offset"]), {"translation_mm", "rotation_deg"})
        # the true camera 1 of config/cameras.ini: >= 2 cm and >= 2 deg off
        self.assertGreaterEqual(s["camera_offset"]["translation_mm"], 20.0)
        self.assertGreaterEqual(s["camera_offset"]["rotation_deg"], 2.0)
        self.assertTrue(any("task not run" in n for n in s["notes"]), s["notes"])
        # all three were up for the whole run, and their heartbeats are in the log
        self.assertEqual(set(s["processes"]), {"handeye-plant", "handeye-tracker", "handeyed"})
        for n, p in s["processes"].items():
            self.assertEqual((p["state"], p["restarts"]), ("READY", 0), n)
        self.assertGreaterEqual(s["log_counts"].get(channels.HEARTBEAT, 0), 6)
        self.assertEqual(s["log_counts"].get(channels.SIM_CONTROL), 1, "the bump was sent")
        for png in s["plots"]:
            self.assertTrue(os.path.isfile(png), png)
        st = H.status(s["run_dir"])
        self.assertEqual(st["state"], "stopped")
        for p in st["processes"]:
            self.assertIsNone(p["pid"])
        self.assertIn("no process left", r.stdout)


if __name__ == "__main__":
    unittest.main(verbosity=2)
