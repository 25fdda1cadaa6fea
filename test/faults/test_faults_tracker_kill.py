#!/usr/bin/env python3
"""Tracker killed mid-task: the shipped system (config/system.ini: its processes and
the daemon's staleness bounds) under 'tools/handeye up --headless' on port 7800 (images 7801); the corners placed (init-tracker); a position skill moving the tool corner tool.bl
onto target.tr; SIGKILL of the tracker while the arm moves (> 30 mm/s). The stop time is the
daemon's staleness bound of that config (6 frames = 300 ms, counted from the last frame's
capture, up to one frame before the kill; the daemon wakes at that deadline, not at its next
cycle) + the plant's quick stop on the daemon's STOP twist (~30 ms from 50 mm/s at
stop_acc_v_mmps2) + one 50 ms ARM_STATE period. The daemon holds
(RUNNING, zero twist) for system.ini's stale_hold_ms, then latches STALE_FEATURES, or, when
the restarted tracker's frames (corners not placed) come first, waits for them to be
re-acquired and latches LOST_FEATURE after safety.feature_lost_wait_s. The
stop time is judged less the time the whole host was frozen in it (F.FreezeWatch: a separate
sleeper process; a host stall stops every process, the simulated arm included). A line 'timeline from the
kill' shows each link of that chain (last frame, zero twist, ARM_STATE speeds). Asserts, on ARM_STATE (plant
stamps, the same wall clock as the kill time): the arm at rest (tool speed < 0.5 mm/s, every
joint rate < 1e-3 rad/s) within 0.5 s of the kill, and staying there; the daemon latched
STALE_FEATURES; the supervisor restarted the tracker (new pid, READY, last exit SIGKILL);
after re-placing the corners, the re-run skill converges with the TRUE corner distance from
SIM_TRUTH < 1 mm."""
import time
import unittest

import fhelpers as F
from fhelpers import H

PORT = 7800                  # images on 7801
STOP_BOUND_S = 0.5


class TrackerKill(unittest.TestCase):
    def test_faults__tracker_killed_mid_task_arm_stops_then_rerun_succeeds(self):
        with F.system(self, "tracker", PORT, watch=True) as r:
            bus = r.bus
            v_kill, pid, t_kill, msgs = F.move_then_sigkill(self, r.d, r.sup, r.url, bus,
                                                            "handeye-tracker")
            print(f"MEASURED tracker_kill.speed_at_kill_mmps {v_kill:.1f}")
            print("timeline from the kill:", bus.stop_timeline(t_kill))
            # the time the whole host stood still (every process at once) is not the system's
            F.assert_rest_within(self, r.watch, msgs, t_kill, STOP_BOUND_S,
                                 "tracker_kill.rest_after_kill")
            # system.ini's stale hold: zero twist at the bound while RUNNING ("holding"); then
            # STALE_FEATURES latches if no frame came within the hold, or, when the restarted
            # tracker's frames came (its corners not placed: lost in both cameras), the daemon
            # waits (zero twist) safety.feature_lost_wait_s for them and latches LOST_FEATURE.
            faults = F.wait_fault_after(bus, t_kill)
            after = [s for s in list(bus.status) if s.utime / 1e6 > t_kill]
            holds = [s for s in after if s.state == F.status_t.STATE_RUNNING
                     and "holding" in s.message]
            self.assertTrue(holds, "the daemon held (zero twist) before the fault")
            self.assertIn("features are", holds[0].message)
            self.assertLess(holds[0].utime, faults[0].utime)
            print(f"MEASURED tracker_kill.hold_s {(holds[0].utime - t_kill * 1e6) / 1e6:.3f} "
                  f"fault_s {(faults[0].utime - t_kill * 1e6) / 1e6:.3f}: {faults[0].message}")
            moving = [s for s in after if s.utime < faults[0].utime and
                      (abs(s.twist_v_mmps[0]) + abs(s.twist_v_mmps[1]) + abs(s.twist_v_mmps[2]))
                      > 0 and s.utime / 1e6 > t_kill + 0.4]
            self.assertFalse(moving, "no motion commanded between the hold and the fault")
            if faults[0].fault != F.status_t.FAULT_STALE_FEATURES:
                waits = [s for s in after if s.state == F.status_t.STATE_RUNNING
                         and "waiting for the tracker" in s.message]
                self.assertTrue(waits and faults[0].fault == F.status_t.FAULT_LOST_FEATURE,
                                f"fault {faults[0].fault}: {faults[0].message}")
                self.assertIn("not re-acquired within", faults[0].message)
            else:
                self.assertIn("hold", faults[0].message)

            # the supervisor restarts the tracker
            p = F.wait_restarted(r.d, "handeye-tracker", pid)
            t_ready = time.time() - t_kill
            print(f"MEASURED tracker_kill.restart_ready_s {t_ready:.2f}")
            self.assertGreaterEqual(p["restarts"], 1)
            self.assertIn("SIGKILL", p["last_exit"])

            # the arm stayed at rest while the tracker was away
            self.assertIsNotNone(F.rest_time(bus.arm_since(t_kill), t_kill))

            # re-place the corners; the re-run converges on the truth
            print(F.init_tracker(r.url))
            self.assertTrue(bus.all_tracked(), "the new tracker locked on")
            F.rerun_converges(self, r.url, bus, "tracker_kill.rerun_true_error_mm", F.TRUE_TOL_MM)


if __name__ == "__main__":
    unittest.main(verbosity=2)
