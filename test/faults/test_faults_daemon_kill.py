#!/usr/bin/env python3
"""Daemon killed with SIGKILL: the shipped system (config/system.ini) under
'tools/handeye up --headless' on port 7802 (images 7803); a position skill moving tool.bl
onto target.tr; SIGKILL of handeyed while the arm moves (its last TWIST is not zero). Asserts, on ARM_STATE: plant_sim's dead-man trips (state
DEADMAN) and the arm is at rest (tool speed < 0.5 mm/s, every joint rate < 1e-3 rad/s) within
DEADMAN_BOUND_S of the kill (dead-man 250 ms + the quick stop ~30 ms + ARM_STATE period 50 ms,
doubled for a loaded machine) and stays there; the supervisor restarted the daemon (new pid,
READY, last exit SIGKILL); a new request then converges with the TRUE corner distance from
SIM_TRUTH < 1 mm."""
import time
import unittest

import fhelpers as F
from fhelpers import H

PORT = 7802                  # images on 7803
DEADMAN_BOUND_S = 0.75


class DaemonKill(unittest.TestCase):
    def test_faults__daemon_sigkilled_deadman_stops_arm_then_new_request_succeeds(self):
        # a deep run directory, as in a deep checkout
        with F.system(self, "daemon", PORT, length=200, watch=True) as r:
            v_kill, pid, t_kill, msgs = F.move_then_sigkill(self, r.d, r.sup, r.url, r.bus,
                                                            "handeyed")
            dead = [m for m in msgs if m.state == F.arm_state_t.STATE_DEADMAN]
            self.assertTrue(dead, "plant_sim's dead-man tripped")
            t_trip = dead[0].utime / 1e6 - t_kill
            print(f"MEASURED daemon_kill.speed_at_kill_mmps {v_kill:.1f}")
            print(f"MEASURED daemon_kill.deadman_seen_after_kill_s {t_trip:.3f}")
            print("timeline from the kill:", r.bus.stop_timeline(t_kill))
            F.assert_rest_within(self, r.watch, msgs, t_kill, DEADMAN_BOUND_S,
                                 "daemon_kill.rest_after_kill")
            p = F.wait_restarted(r.d, "handeyed", pid)
            print(f"MEASURED daemon_kill.restart_ready_s {time.time() - t_kill:.2f}")
            self.assertGreaterEqual(p["restarts"], 1)
            self.assertIn("SIGKILL", p["last_exit"])
            self.assertIsNotNone(F.rest_time(r.bus.arm_since(t_kill), t_kill),
                                 "the arm stayed at rest without a daemon")

            F.rerun_converges(self, r.url, r.bus, "daemon_kill.new_request_true_error_mm",
                              F.TRUE_TOL_MM)


if __name__ == "__main__":
    unittest.main(verbosity=2)
