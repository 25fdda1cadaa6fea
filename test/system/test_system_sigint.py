#!/usr/bin/env python3
"""Ctrl-C (SIGINT to the supervisor) stops the children in reverse start order and leaves no
process behind: not the children, not their process groups, not a grandchild that left its
group for a session of its own, not one that ignores SIGTERM. Port 7783."""
import os
import time
import unittest

import helpers as H

PORT = 7783


class Sigint(unittest.TestCase):
    def test_system__sigint_leaves_no_process_behind(self):
        d = H.tmpdir("sigint")
        gfile = os.path.join(d, "grandchildren")
        procs = H.stubs() + [
            ("forker", dict(H.fake("forker", "--grandchildren", gfile), order=40)),
            ("stubborn", dict(H.fake("stubborn", "--ignore-term"), order=50))]
        cfg = H.write_config(d, PORT, procs, {"stop_grace_s": 1})
        p = H.up(cfg, d)                       # not headless, stdout not a terminal
        names = [n for n, _ in procs]
        st = H.wait_for(lambda: (s := H.status(d)) and all(
            H.proc(s, n)["state"] == "READY" for n in names) and s, 20, "all READY")
        pids = {n: H.proc(st, n)["pid"] for n in names}
        def grandchildren():
            if not os.path.exists(gfile):
                return None
            with open(gfile) as f:
                return [int(x) for x in f.read().split()]
        grand = H.wait_for(grandchildren, 5, "grandchildren")
        self.assertEqual(len(grand), 2)
        for g in grand:
            self.assertTrue(H.alive(g))
        self.assertNotEqual(os.getpgid(grand[1]), pids["forker"], "second one left the group")
        t0 = time.monotonic()
        rc = H.stop(p, sig=2, timeout=20)
        took = time.monotonic() - t0
        self.assertEqual(rc, 0)
        time.sleep(0.2)
        for n, pid in pids.items():
            self.assertFalse(H.alive(pid), f"{n} pid {pid} left behind")
            self.assertFalse(H.group_alive(pid), f"process group of {n} left behind")
        for g in grand:
            self.assertFalse(H.alive(g), f"grandchild {g} left behind")
        self.assertLess(took, 10)
        with open(os.path.join(d, "supervisor.log")) as f:
            slog = f.read()
        self.assertIn("shutting down: SIGINT received", slog)
        order = [slog.index(f"stopping {n} pid") for n in reversed(names)]
        self.assertEqual(order, sorted(order), "stopped in reverse start order")
        self.assertIn("stubborn pid", slog)
        self.assertIn("did not stop within 1 s: SIGKILL", slog)
        st = H.status(d)
        self.assertEqual(st["state"], "stopped")
        self.assertEqual(H.proc(st, "stubborn")["last_exit"], "SIGKILL")
        for n in ("handeye-plant", "handeye-tracker", "handeyed", "forker"):
            self.assertEqual(H.proc(st, n)["last_exit"], "exit 0", n)


if __name__ == "__main__":
    unittest.main(verbosity=2)
