#!/usr/bin/env python3
"""A feature gone from one camera's view while the arm moves: the shipped system (from images:
init-tracker places the corners); a position skill moving tool.bl onto target.tr.

- occluder: a black rectangle painted into camera 0's images over tool.bl's path (from where
  it is towards target.tr, target.tr left visible) for 1.5 s of the move (port 7814, images
  7815). The tracker reports tool.bl LOST in camera 0; the daemon goes on servoing on camera
  1's rows (RUNNING, no FAULT, the arm moves on, STATUS names what is missing); once the
  rectangle is gone the tracker finds the corner again and the skill converges with the TRUE
  corner distance from SIM_TRUTH < 1 mm.
- camera turned away: camera 0 rotated 20 degrees about the world z axis (every feature leaves
  its view) for 2 s of the move, then back to its pose (port 7816, images 7817). The same
  outcome: the task goes on on camera 1, the corners are found again in camera 0, converged,
  true distance < 1 mm."""
import math
import os
import time
import unittest

import fhelpers as F
from fhelpers import H

MOVED_MM = 5.0               # the arm goes on at least this far while one camera is blind
OK = 0                       # feature_t.STATUS_OK
LOST = 2                     # feature_t.STATUS_LOST


def feature(msg, name):
    return next(f for f in msg.features if f.name == name)


def run_blinded(tc, port, blind, unblind, blind_s, tag):
    """Runs the skill, blinds camera 0 with blind(url, bus) once the arm moves, waits blind_s,
    undoes it with unblind(url); asserts the outcome the module docstring states."""
    with F.system(tc, tag, port) as run:
        bus, url = run.bus, run.url
        F.start_task(tc, run.d, run.sup, url, bus, min_mmps=20.0)
        p0 = bus.last_arm().tool_p_mm
        t_blind = time.time()
        blind(url, bus)
        time.sleep(blind_s)
        p1 = bus.last_arm().tool_p_mm
        t_back = time.time()
        unblind(url)
        moved = math.dist(p0, p1)
        print(f"MEASURED {tag}.moved_while_blind_mm {moved:.1f} in {blind_s:.1f} s")
        tc.assertGreater(moved, MOVED_MM, "the arm went on while camera 0 was blind")

        during = [(rx, m) for (rx, m) in bus.features_log() if t_blind < rx < t_back]
        lost = [rx for (rx, m) in during if feature(m, "tool.bl").status[0] == LOST]
        tc.assertTrue(lost, "tool.bl was reported LOST in camera 0")
        print(f"MEASURED {tag}.tool_bl_lost_in_camera0 {len(lost)} of {len(during)} frames")
        seen1 = all(feature(m, "tool.bl").status[1] != LOST for (rx, m) in during)
        tc.assertTrue(seen1, "tool.bl stayed tracked in camera 1")
        st = [s for s in list(bus.status) if t_blind < s.utime / 1e6 < t_back + 0.3]
        tc.assertTrue(any("tool.bl" in s.missing for s in st), "STATUS named the missing rows")
        faults = [s for s in list(bus.status) if s.utime / 1e6 > t_blind
                  and s.state in (F.status_t.STATE_FAULT, F.status_t.STATE_FAILED)]
        tc.assertFalse(faults, faults[0].message if faults else "")

        def found_again():
            m = bus.features
            return m if all(s == OK or s == 1 for s in feature(m, "tool.bl").status) else None
        H.wait_for(found_again, 15, "tool.bl found again in camera 0")
        print(f"MEASURED {tag}.found_again_s {time.time() - t_back:.2f} (upper bound)")

        F.converged_after(tc, bus, t_back, 40, "the skill converged after camera 0 saw again",
                          F.TRUE_TOL_MM, f"{tag}.true_error_mm")
        faults = [s for s in list(bus.status) if s.utime / 1e6 > t_blind
                  and s.state in (F.status_t.STATE_FAULT, F.status_t.STATE_FAILED)]
        tc.assertFalse(faults, faults[0].message if faults else "")


def perturb(url, *args):
    r = H.handeye("perturb", *args, "--lcm-url", url, timeout=30)
    if r.returncode != 0:
        raise AssertionError(f"perturb {args}: exit {r.returncode}: {r.stdout}{r.stderr}")


class Views(unittest.TestCase):
    def test_faults__tool_corner_occluded_in_camera0_task_goes_on_and_completes(self):
        def blind(url, bus):
            m = bus.features
            t, g = feature(m, "tool.bl"), feature(m, "target.tr")
            a = (t.u_px[0], t.v_px[0])
            for frac in (0.6, 0.45, 0.3, 0.15, 0.0):      # the longest path leaving target.tr
                b = (a[0] + frac * (g.u_px[0] - a[0]), a[1] + frac * (g.v_px[0] - a[1]))
                x0, y0 = int(min(a[0], b[0]) - 20), int(min(a[1], b[1]) - 20)
                x1, y1 = int(max(a[0], b[0]) + 20), int(max(a[1], b[1]) + 20)
                if not (x0 - 8 <= g.u_px[0] <= x1 + 8 and y0 - 8 <= g.v_px[0] <= y1 + 8):
                    break
            else:
                self.fail(f"tool.bl and target.tr {math.dist(a, (g.u_px[0], g.v_px[0])):.0f} px "
                          "apart in camera 0: no occluder covers one only")
            print(f"occluder in camera 0: x {x0}..{x1}, y {y0}..{y1} px ({frac:.2f} of the path)")
            perturb(url, "occlude", "--camera", "0", "--rect", str(x0), str(y0),
                    str(x1 - x0), str(y1 - y0))
        run_blinded(self, 7814, blind, lambda url: perturb(url, "clear", "--camera", "0"),
                    1.5, "occluder")

    def test_faults__camera0_turned_away_and_back_task_goes_on_and_completes(self):
        run_blinded(self, 7816, lambda url, bus: perturb(url, "move", "--camera", "0",
                                                         "--rot", "0", "0", "20"),
                    lambda url: perturb(url, "reset"), 2.0, "turned_away")


if __name__ == "__main__":
    unittest.main(verbosity=2)
