#!/usr/bin/env python3
"""A child that crashes in a loop is restarted with exponential backoff, then given up on and
reported; headless exits non-zero and stops the others. The backoff is read from the
supervisor's state (its control socket's status: backoff_s, streak, restart_in_s), sampled
while the loop runs. Port 7781."""
import os
import time
import unittest

import helpers as H
from hetools import rundir

PORT = 7781


def sample_backoff(p, d, name, timeout):
    """Samples process `name` in the supervisor's status (control socket) every 20 ms until
    the supervisor exits: [(monotonic s, state, streak, backoff_s, restart_in_s)]."""
    out, end = [], time.monotonic() + timeout
    while p.poll() is None and time.monotonic() < end:
        try:
            st = rundir.control(d, {"cmd": "status"}, timeout=1.0)["status"]
            q = H.proc(st, name)
            out.append((time.monotonic(), q["state"], q["streak"], q["backoff_s"],
                        q["restart_in_s"]))
        except (OSError, KeyError, TypeError):
            pass                      # not listening yet, or gone
        time.sleep(0.02)
    return out


def backoff_phases(samples):
    """[(streak, backoff_s, waited)] for each BACKOFF seen: waited is how much later than the
    restart time the state showed (restart_in_s at a sample) the process left BACKOFF (>= 0
    when the supervisor waited it out)."""
    phases = []
    for i, (t, state, streak, backoff, left) in enumerate(samples):
        if state != "BACKOFF":
            continue
        if not phases or phases[-1][0] != streak:
            phases.append([streak, backoff, None, []])
        phases[-1][3].append(t + left)
        nxt = next((u for (u, s2, *_ ) in samples[i + 1:] if s2 != "BACKOFF"), None)
        if nxt is not None:
            waited = nxt - max(phases[-1][3])
            phases[-1][2] = waited if phases[-1][2] is None else min(phases[-1][2], waited)
    return [(k, b, w) for k, b, w, _ in phases]


class CrashLoop(unittest.TestCase):
    def test_system__crash_loop_given_up_headless_exits_nonzero(self):
        d = H.tmpdir("crash")
        procs = [("steady", dict(H.fake("steady"), order=1, required="false")),
                 ("crasher", dict(H.fake("crasher", "--exit-after", "0.3", "--exit-code", "3"),
                                  order=2, restart="always", wait_ready="false"))]
        cfg = H.write_config(d, PORT, procs, {"crash_limit": 4, "crash_window_s": 60,
                                              "backoff_initial_s": 0.2, "backoff_max_s": 2})
        t0 = time.monotonic()
        p = H.up(cfg, d, "--headless")
        samples = sample_backoff(p, d, "crasher", 30)
        rc = p.wait(5)
        took = time.monotonic() - t0
        self.assertEqual(rc, 1, "headless must exit 1 when a required process is given up on")
        st = H.status(d)
        c = H.proc(st, "crasher")
        self.assertEqual(c["state"], "FAILED")
        self.assertEqual(c["last_exit"], "exit 3")
        self.assertIn("gave up: 4 failures within 60 s", c["message"])
        self.assertEqual(c["restarts"], 3)
        self.assertEqual(st["state"], "failed")
        self.assertIn("required process crasher cannot be kept up", st["shutdown_reason"])
        self.assertEqual(H.proc(st, "steady")["state"], "STOPPED")
        with open(os.path.join(d, "up.out")) as f:
            out = f.read()
        self.assertIn("crasher gave up: 4 failures", out)
        # exponential backoff: 0.2, 0.4, 0.8 s between a death and the next start, each waited
        phases = backoff_phases(samples)
        print("backoff phases (streak, s, waited past the restart time):", phases)
        self.assertEqual([(k, b) for k, b, _ in phases], [(1, 0.2), (2, 0.4), (3, 0.8)], samples)
        for streak, backoff, waited in phases:
            self.assertGreaterEqual(waited, -0.05, f"restarted {-waited:.3f} s before the end of "
                                    f"backoff {streak} ({backoff} s)")
        self.assertEqual((c["streak"], c["backoff_s"], c["restart_in_s"]), (4, 0.8, None))
        starts = [ln for ln in H.read_log(d, "crasher") if "supervisor: started:" in ln]
        self.assertEqual(len(starts), 4)
        self.assertLess(took, 20)
        # the crasher's stdout and stderr lines, stamped with time, name and its pid
        lines = H.read_log(d, "crasher")
        outs = [ln for ln in lines if " out: crasher pid " in ln]
        errs = [ln for ln in lines if " err: crasher pid " in ln]
        self.assertEqual(len(outs), 4)
        self.assertEqual(len(errs), 4)
        for ln in lines:
            m = H.LOG_LINE.match(ln)
            self.assertIsNotNone(m, f"unstamped line {ln!r}")
            self.assertEqual(m.group("name"), "crasher")
        for ln in outs:
            m = H.LOG_LINE.match(ln)
            self.assertIn(f"crasher pid {m.group('pid')} to stdout", ln)
        # the steady one was stopped at the end, nothing left
        for q in st["processes"]:
            self.assertIsNone(q["pid"])

    def test_system__never_policy_fails_at_once(self):
        d = H.tmpdir("never")
        procs = [("once", dict(H.fake("once", "--exit-after", "0.2", "--exit-code", "1"),
                               restart="never"))]
        cfg = H.write_config(d, PORT, procs)
        p = H.up(cfg, d, "--headless")
        self.assertEqual(p.wait(20), 1)
        c = H.proc(H.status(d), "once")
        self.assertEqual(c["state"], "FAILED")
        self.assertEqual(c["restarts"], 0)
        self.assertIn("restart = never", c["message"])

    def test_system__not_ready_in_time_is_a_failure(self):
        d = H.tmpdir("notready")
        procs = [("mute", dict(H.fake("mute", "--no-heartbeat"), restart="on-failure"))]
        cfg = H.write_config(d, PORT, procs, {"ready_timeout_s": 0.5, "crash_limit": 2,
                                              "stop_grace_s": 0.5})
        p = H.up(cfg, d, "--headless")
        self.assertEqual(p.wait(20), 1)
        c = H.proc(H.status(d), "mute")
        self.assertEqual(c["state"], "FAILED")
        self.assertIn("no heartbeat within 0.5 s", c["message"])


if __name__ == "__main__":
    unittest.main(verbosity=2)
