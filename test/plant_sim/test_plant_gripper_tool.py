"""tools/handeye gripper against the real plant over udpm (ttl=0, ports 7743 and 7744): close
and open applied by a plant with a gripper (ARM_STATE follows), refused (exit 1, the reason
printed) by one without."""
import os
import subprocess
import sys
import time
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "lib"))
import helpers as H  # noqa: E402

WITH, WITHOUT = 7743, 7744


def plant(d, port, *sets):
    log = open(os.path.join(d, f"plant-{port}.log"), "w")
    argv = [os.path.join(H.BUILD, "bin", "handeye-plant"), "--lcm-url", H.url(port),
            "--set", "sim.headless=true", "--set", "sim.headless_speed=1"]
    for s in sets:
        argv += ["--set", s]
    p = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, cwd=H.ROOT,
                         start_new_session=True)
    log.close()
    return p


class GripperTool(unittest.TestCase):
    def state_after(self, port, seconds):
        """The last ARM_STATE on port within seconds."""
        import lcm
        from handeye import arm_state_t
        lc = lcm.LCM(H.url(port))
        last = []
        lc.subscribe(H.channels.ARM_STATE, lambda ch, data: last.append(arm_state_t.decode(data)))
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            lc.handle_timeout(50)
        self.assertTrue(last, f"no ARM_STATE on port {port}")
        return last[-1]

    def test_plant__gripper_tool_closes_and_opens(self):
        d = H.tmpdir("plant-gripper-tool")
        p = plant(d, WITH, "sim.gripper=parallel")
        try:
            s = self.state_after(WITH, 0.5)
            self.assertTrue(s.gripper_present)
            self.assertFalse(s.gripper_close_cmd)
            self.assertAlmostEqual(s.gripper_width_mm, 80.0, delta=0.01)
            r = H.handeye("gripper", "close", "--lcm-url", H.url(WITH))
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            self.assertIn("applied by handeye-plant", r.stdout)
            # nothing between the fingers: they shut at 2 x 25 mm/s, 80 mm in 1.6 s
            s = self.state_after(WITH, 2.2)
            self.assertTrue(s.gripper_close_cmd)
            self.assertTrue(s.gripper_closed)
            self.assertLess(s.gripper_width_mm, 0.5)
            self.assertEqual(s.gripper_holding, -1)
            r = H.handeye("gripper", "open", "--lcm-url", H.url(WITH))
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            s = self.state_after(WITH, 2.2)
            self.assertFalse(s.gripper_close_cmd)
            self.assertAlmostEqual(s.gripper_width_mm, 80.0, delta=0.1)
        finally:
            H.stop(p)

    def test_plant__gripper_tool_refused_without_gripper(self):
        d = H.tmpdir("plant-gripper-none")
        p = plant(d, WITHOUT)
        try:
            self.assertFalse(self.state_after(WITHOUT, 0.5).gripper_present)
            r = H.handeye("gripper", "close", "--lcm-url", H.url(WITHOUT))
            self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
            self.assertIn("refused by handeye-plant", r.stderr)
            self.assertIn("no gripper", r.stderr)
        finally:
            H.stop(p)


if __name__ == "__main__":
    unittest.main(verbosity=2)
