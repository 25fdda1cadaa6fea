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


class TrackerStop(unittest.TestCase):
    def test_faults__tracker_sigstopped_2s_arm_holds_then_task_completes(self):
        with F.system(self, "stop", PORT, watch=True) as r:
            bus = r.bus
            F.start_task(self, r.d, r.sup, r.url, bus)
            pid = F.pid_of(r.d, "handeye-tracker")
            t_stop = time.time()
            os.kill(pid, signal.SIGSTOP)
            time.sleep(FROZEN_S)
            os.kill(pid, signal.SIGCONT)
            t_cont = time.time()
            msgs = [m for m in bus.arm_since(t_stop) if m.utime / 1e6 <= t_cont]
            F.assert_rest_within(self, r.watch, msgs, t_stop, STOP_BOUND_S,
                                 "tracker_stop.rest_after_stop")

            F.converged_after(self, bus, t_cont, 30, "the skill converged after the tracker "
                              "came back", F.TRUE_TOL_MM, "tracker_stop.true_error_mm")
            after = [s for s in list(bus.status) if s.utime / 1e6 > t_stop]
            self.assertTrue(any("holding" in s.message for s in after), "the daemon held")
            faults = [s for s in after if s.state == F.status_t.STATE_FAULT]
            self.assertFalse(faults, faults[0].message if faults else "")
            p = H.proc(H.status(r.d), "handeye-tracker")
            self.assertEqual((p["pid"], p["restarts"]), (pid, 0), "the tracker was not restarted")


if __name__ == "__main__":
    unittest.main(verbosity=2)
