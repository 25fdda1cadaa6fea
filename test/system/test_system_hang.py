#!/usr/bin/env python3
"""A child whose heartbeats stop for 3 s is hung: SIGTERM, SIGKILL after the grace period when
it ignores SIGTERM, and a restart. Port 7782."""
import time
import unittest

import helpers as H

PORT = 7782


class Hang(unittest.TestCase):
    def test_system__hung_child_killed_and_restarted(self):
        d = H.tmpdir("hang")
        procs = [("sleeper", dict(H.fake("sleeper", "--heartbeat-for", "1.0", "--ignore-term"),
                                  restart="on-failure"))]
        cfg = H.write_config(d, PORT, procs, {"hang_timeout_s": 3, "stop_grace_s": 1,
                                              "backoff_initial_s": 0.2})
        p = H.up(cfg, d, "--headless")
        try:
            st = H.wait_for(lambda: (s := H.status(d)) and
                            H.proc(s, "sleeper")["state"] == "READY" and s, 10, "READY")
            pid1 = H.proc(st, "sleeper")["pid"]
            t_ready = time.monotonic()
            st = H.wait_for(lambda: (s := H.status(d)) and
                            H.proc(s, "sleeper")["pid"] not in (None, pid1) and s, 15,
                            "a new sleeper pid")
            took = time.monotonic() - t_ready
            c = H.proc(st, "sleeper")
            self.assertEqual(c["restarts"], 1)
            self.assertEqual(c["last_exit"], "SIGKILL", "it ignored SIGTERM: SIGKILL after grace")
            self.assertFalse(H.alive(pid1))
            # heartbeats stop ~1 s after the start, hang declared 3 s later, 1 s grace
            self.assertGreater(took, 2.5)
            self.assertLess(took, 12)
            log = "\n".join(H.read_log(d, "sleeper"))
            self.assertIn("hung: no heartbeat for 3.", log)
            self.assertIn(f"SIGKILL to process group {pid1}", log)
            H.wait_for(lambda: H.proc(H.status(d), "sleeper")["state"] == "READY", 10,
                       "READY again")
        finally:
            self.assertEqual(H.stop(p), 0)
        for q in H.status(d)["processes"]:
            self.assertIsNone(q["pid"])


if __name__ == "__main__":
    unittest.main(verbosity=2)
