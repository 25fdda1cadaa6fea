#!/usr/bin/env python3
"""The tracker frozen, not dead: the shipped system on port 7812 (images 7813); a position skill
moving tool.bl onto target.tr; SIGSTOP of handeye-tracker for 2 s while the arm moves, then
SIGCONT. Asserts: the arm at rest within 0.5 s of the stop (the staleness bound + the quick
stop, less a host freeze) and staying at rest while the tracker is stopped; the daemon holds
(RUNNING, "holding", zero twist) and latches no FAULT; the supervisor does not restart the
tracker (same pid, no restart); once the frames come back the skill resumes and converges with
the TRUE corner distance from SIM_TRUTH < 1 mm."""
import os
import signal
import time
import unittest

import fhelpers as F
from fhelpers import H

PORT = 7812                  # images on 7813
STOP_BOUND_S = 0.5
FROZEN_S = 2.0
TRUE_TOL_MM = 1.0


class TrackerStop(unittest.TestCase):
    def test_faults__tracker_sigstopped_2s_arm_holds_then_task_completes(self):
        d = H.tmpdir("faults-stop")
        url = H.url(PORT, images=True)
        sup = F.up(d, PORT)
        bus = watch = None
        try:
            bus = F.Bus(url)
            watch = F.FreezeWatch()
            F.wait_ready(d, sup)
            print(F.init_tracker(url))
            self.assertTrue(bus.all_tracked(), "tracker locked on after init-tracker")
            r = F.position(url, "target.tr", "tool.bl")
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            H.wait_for(lambda: (bus.last_arm() and F.speed(bus.last_arm()) > 30.0), 10,
                       "the arm moving faster than 30 mm/s")
            pid = F.pid_of(d, "handeye-tracker")
            t_stop = time.time()
            os.kill(pid, signal.SIGSTOP)
            time.sleep(FROZEN_S)
            os.kill(pid, signal.SIGCONT)
            t_cont = time.time()
            msgs = [m for m in bus.arm_since(t_stop) if m.utime / 1e6 <= t_cont]
            t_rest = F.rest_time(msgs, t_stop)
            self.assertIsNotNone(t_rest, "the arm came to rest while the tracker was stopped")
            frozen = watch.frozen_within(t_stop, t_stop + t_rest)
            print(f"MEASURED tracker_stop.rest_after_stop_s {t_rest:.3f} (host frozen {frozen:.3f})")
            self.assertLessEqual(t_rest - frozen, STOP_BOUND_S)

            F.converged_after(self, bus, t_cont, 30, "the skill converged after the tracker "
                              "came back", TRUE_TOL_MM, "tracker_stop.true_error_mm")
            after = [s for s in list(bus.status) if s.utime / 1e6 > t_stop]
            self.assertTrue(any("holding" in s.message for s in after), "the daemon held")
            faults = [s for s in after if s.state == F.status_t.STATE_FAULT]
            self.assertFalse(faults, faults[0].message if faults else "")
            p = H.proc(H.status(d), "handeye-tracker")
            self.assertEqual((p["pid"], p["restarts"]), (pid, 0), "the tracker was not restarted")
        finally:
            F.shut(self, d, sup, bus, watch)


if __name__ == "__main__":
    unittest.main(verbosity=2)
