#!/usr/bin/env python3
"""plant_sim killed with SIGKILL mid-task: the shipped system (config/system.ini) under
'tools/handeye up --headless' on port 7808 (images 7809); a position skill moving tool.bl onto
target.tr; SIGKILL of handeye-plant while the arm moves. With it the images and the arm state
stop. The supervisor restarts the plant at once (new pid, READY, last exit SIGKILL); its
ARM_STATE seq starts again, and the daemon latches ARM_RESTARTED in the cycle that sees it
(nothing moving is commanded from then on; the new plant moves < 2 mm before the zero twist
arrives). Had the restart taken longer than arm_stale_ms, the daemon would command zero in
the first cycle past that bound and latch STALE_ARM after the hold. The restarted plant is at
rest (every ARM_STATE of a second). The corners are
found again in the images and the task re-run converges with the TRUE corner distance from
SIM_TRUTH < 1 mm; no process is left at the end."""
import math
import os
import time
import unittest

import fhelpers as F
from fhelpers import H

PORT = 7808                  # images on 7809
ZERO_BOUND_S = 0.5           # the daemon's zero twist after the kill (arm bound 350 ms + cycles)
RESTART_SEEN_S = 0.15        # ... after the restarted plant's first ARM_STATE (a cycle + transit)
RESTART_DRIFT_MM = 2.0       # the restarted plant's motion before the daemon's zero twist


def moving(tw):
    return tw.mode != F.twist_t.MODE_STOP and (any(tw.v_mmps) or any(tw.w_radps))


class PlantKill(unittest.TestCase):
    def test_faults__plant_sigkilled_daemon_stops_restarted_plant_at_rest_rerun_succeeds(self):
        with F.system(self, "plant", PORT) as r:
            bus = r.bus
            _, pid, t_kill, _ = F.move_then_sigkill(self, r.d, r.sup, r.url, bus,
                                                    "handeye-plant", settle_s=0.0,
                                                    arm_goes_on=False)
            time.sleep(1.5)
            with bus.lock:
                tws = [(rx, m) for (rx, m) in bus.twists if rx >= t_kill]
                arm = [(rx, m) for (rx, m) in bus.arm if rx >= t_kill]
            # the restarted plant's first ARM_STATE: its seq starts again
            seq0 = [m.seq for m in bus.arm_before(t_kill)[-1:]]
            back = [(rx, m) for (rx, m) in arm if seq0 and m.seq < seq0[0]]
            t_back = back[0][0] if back else None
            bound = t_kill + ZERO_BOUND_S
            if t_back is not None:
                print(f"MEASURED plant_kill.first_arm_state_of_restarted_plant_s "
                      f"{t_back - t_kill:.3f}")
                bound = min(bound, t_back + RESTART_SEEN_S)
            late = [m for (rx, m) in tws if moving(m) and m.utime / 1e6 > bound]
            self.assertFalse(late, "a moving twist computed after %.3f s: %s" % (
                bound - t_kill, [(round(m.utime / 1e6 - t_kill, 3), list(m.v_mmps))
                                 for m in late[:3]]))
            zero = [m for (rx, m) in tws if not moving(m)]
            self.assertTrue(zero, "the daemon commanded zero")
            t_zero = zero[0].utime / 1e6 - t_kill
            print(f"MEASURED plant_kill.zero_twist_after_kill_s {t_zero:.3f}")
            if back:
                p0 = back[0][1].tool_p_mm
                drift = max(math.dist(p0, m.tool_p_mm) for (rx, m) in back)
                print(f"MEASURED plant_kill.restarted_plant_motion_mm {drift:.3f}")
                self.assertLess(drift, RESTART_DRIFT_MM, "the restarted plant moved")

            faults = F.wait_fault_after(bus, t_kill)
            self.assertIn(faults[0].fault, (F.status_t.FAULT_STALE_FEATURES,
                                            F.status_t.FAULT_STALE_ARM,
                                            F.status_t.FAULT_ARM_RESTARTED), faults[0].message)
            if t_back is not None:
                self.assertEqual(faults[0].fault, F.status_t.FAULT_ARM_RESTARTED,
                                 faults[0].message)
            print(f"MEASURED plant_kill.fault_s {faults[0].utime / 1e6 - t_kill:.3f}: "
                  f"{faults[0].message}")

            p = F.wait_restarted(r.d, "handeye-plant", pid)
            t_ready = time.time()
            print(f"MEASURED plant_kill.restart_ready_s {t_ready - t_kill:.2f}")
            self.assertIn("SIGKILL", p["last_exit"])
            time.sleep(1.0)
            new = bus.arm_since(t_ready - 0.5)
            self.assertGreater(len(new), 10, "ARM_STATE from the restarted plant")
            for m in new:
                self.assertTrue(F.at_rest(m), f"the restarted plant moves: {F.speed(m):.2f} mm/s")

            print(F.init_tracker(r.url))
            F.rerun_converges(self, r.url, bus, "plant_kill.rerun_true_error_mm", F.TRUE_TOL_MM)


if __name__ == "__main__":
    unittest.main(verbosity=2)
