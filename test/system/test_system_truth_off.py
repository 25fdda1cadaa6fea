#!/usr/bin/env python3
"""From images alone, with the simulator's ground truth switched off (--set
sim.publish_truth=false): the real system under the supervisor (port 7820, images 7821),
'tools/handeye init-tracker' finds the corners in the images (jog through the daemon,
handeye-acquire), 'tools/handeye run' drives tool.bl onto target.tr to DONE; no
HANDEYE_SIM_TRUTH is on the bus meanwhile (nothing can have used it). Then the truth is switched
on (SIM_CONTROL CMD_SET_TRUTH) only to score: the TRUE corner distance < 1 mm."""
import math
import os
import threading
import time
import unittest

import helpers as H
import realsys
from hetools import channels

PORT = 7820
TASK = realsys.TOUCH_TASK


class Listener:
    """Counts SIM_TRUTH on the bus and keeps the last one, in a thread."""

    def __init__(self, url):
        import lcm
        self.lc = lcm.LCM(url)
        self.n = 0
        self.last = None
        self.lc.subscribe(channels.SIM_TRUTH, self._on)
        self.done = threading.Event()
        self.t = threading.Thread(target=self._pump, daemon=True)
        self.t.start()

    def _on(self, ch, data):
        self.n += 1
        self.last = data

    def _pump(self):
        while not self.done.is_set():
            self.lc.handle_timeout(50)

    def close(self):
        self.done.set()
        self.t.join()


class TruthOff(unittest.TestCase):
    def test_system__acquisition_and_task_run_without_ground_truth(self):
        d = H.tmpdir("truthoff")
        cfg = realsys.write_config(d, PORT, plant_args="--set sim.publish_truth=false")
        url = H.url(PORT)
        sup = H.up(cfg, d, "--headless")
        bus = None
        try:
            H.wait_for(lambda: (st := H.status(d)) and all(
                p["state"] == "READY" for p in st["processes"] if p["enabled"]), 40,
                "every process READY")
            bus = Listener(url)
            t0 = time.monotonic()
            r = H.handeye("init-tracker", "--lcm-url", url + "&recv_buf_size=4194304",
                          "--images-url", H.url(PORT + 1, images=True), timeout=90)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            self.assertIn("from images", r.stdout)
            print(f"MEASURED truth_off.acquisition_s {time.monotonic() - t0:.2f}")
            task = os.path.join(d, "touch.task")
            with open(task, "w") as f:
                f.write(TASK)
            r = H.handeye("run", task, "--lcm-url", url, timeout=120)
            self.assertEqual(r.returncode, 0, r.stdout[-2000:] + r.stderr)
            self.assertEqual(bus.n, 0, "SIM_TRUTH was on the bus while it was off")
            # the truth on, to score the result only
            r = H.handeye("perturb", "truth", "on", "--lcm-url", url)
            self.assertEqual(r.returncode, 0, r.stderr)
            H.wait_for(lambda: bus.n > 0, 5, "SIM_TRUTH after it was switched on")
            from handeye import sim_truth_t
            t = sim_truth_t.decode(bus.last)
            pts = dict(zip(t.point_names, t.points_mm))
            err = math.dist(pts["tool.bl"], pts["target.tr"])
            print(f"MEASURED truth_off.true_error_mm {err:.3f}")
            self.assertLess(err, 1.0)
        finally:
            if bus:
                bus.close()
            self.assertEqual(H.stop(sup), 0)


if __name__ == "__main__":
    unittest.main(verbosity=2)
