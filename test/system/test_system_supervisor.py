#!/usr/bin/env python3
"""The supervisor runs the three real process stubs: ready via heartbeats, stamped logs,
status, per-process and group start/stop/restart, down leaves no process. Port 7780."""
import os
import time
import unittest

import helpers as H
from hetools import channels

PORT = 7780


class Supervisor(unittest.TestCase):
    def test_system__stubs_ready_status_proc_down(self):
        import lcm
        from handeye import heartbeat_t
        d = H.tmpdir("stubs", length=200)     # a deep checkout's run directory
        self.assertGreaterEqual(len(d), 200)
        cfg = H.write_config(d, PORT, H.stubs())
        heard = {}

        def on(ch, data):
            hb = heartbeat_t.decode(data)
            heard.setdefault(hb.process, set()).add(hb.pid)
        lc = lcm.LCM(H.url(PORT, images=True))
        lc.subscribe(channels.HEARTBEAT, on)
        p = H.up(cfg, d, "--headless")
        names = ["handeye-plant", "handeye-tracker", "handeyed"]
        try:
            st = H.wait_for(lambda: (s := H.status(d)) and all(
                H.proc(s, n)["state"] == "READY" for n in names) and s, 15, "all three READY")
            pids = {n: H.proc(st, n)["pid"] for n in names}
            # started in order: each ready before the next one started (wait_ready)
            with open(os.path.join(d, "supervisor.log")) as f:
                slog = f.read()
            pos = [slog.index(f"{n} started") for n in names]
            self.assertEqual(pos, sorted(pos))
            self.assertLess(slog.index("handeye-plant pid"), slog.index("handeye-tracker started"))
            # the supervisor's READY is backed by real heartbeats from those pids
            end = time.monotonic() + 3
            while time.monotonic() < end and not all(pids[n] in heard.get(n, ()) for n in names):
                lc.handle_timeout(100)
            for n in names:
                self.assertIn(pids[n], heard.get(n, set()), f"no heartbeat of {n} pid {pids[n]}")
                self.assertTrue(H.alive(pids[n]))
                self.assertEqual(os.getpgid(pids[n]), pids[n], "each child leads its own group")
                self.assertIn(H.url(PORT, images=True), " ".join(H.proc(st, n)["argv"]))
            # status prints the table and exits 0 while all are READY
            r = H.handeye("status", "--run-dir", d)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            for n in names:
                self.assertRegex(r.stdout, rf"{n}\*\s+\S+\s+{pids[n]}\s+READY")
            # heartbeats heard on the bus, without the supervisor
            r = H.handeye("status", "--heartbeats", "--seconds", "1.5",
                          "--lcm-url", H.url(PORT, images=True))
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            for n in names:
                # the real tracker says WARN while its corners are not placed (no init-tracker
                # here: every feature lost), once it has seen a frame
                health = "(OK|WARN)" if n == "handeye-tracker" else "OK"
                self.assertRegex(r.stdout, rf"{n}\s+{pids[n]}\s+{health}")
            # restart a group: a new pid, READY, restarts = 1
            r = H.handeye("proc", "restart", "@vision", "--run-dir", d)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            old = pids["handeye-tracker"]
            st = H.wait_for(lambda: (s := H.status(d)) and
                            H.proc(s, "handeye-tracker")["pid"] not in (None, old)
                            and H.proc(s, "handeye-tracker")["state"] == "READY" and s,
                            10, "tracker restarted")
            self.assertEqual(H.proc(st, "handeye-tracker")["restarts"], 1)
            self.assertFalse(H.alive(pids["handeye-tracker"]))
            self.assertEqual(H.proc(st, "handeyed")["pid"], pids["handeyed"], "others untouched")
            # stop one: it stays STOPPED (no restart), status exits 1; start it again
            self.assertEqual(H.handeye("proc", "stop", "handeyed", "--run-dir", d).returncode, 0)
            H.wait_for(lambda: (s := H.status(d)) and H.proc(s, "handeyed")["state"] == "STOPPED",
                       10, "handeyed STOPPED")
            time.sleep(1.0)
            self.assertEqual(H.proc(H.status(d), "handeyed")["state"], "STOPPED")
            self.assertFalse(H.alive(pids["handeyed"]))
            self.assertEqual(H.handeye("status", "--run-dir", d).returncode, 1)
            self.assertEqual(H.handeye("proc", "start", "handeyed", "--run-dir", d).returncode, 0)
            H.wait_for(lambda: (s := H.status(d)) and H.proc(s, "handeyed")["state"] == "READY",
                       10, "handeyed READY again")
            # SIGKILL of the daemon: restarted by the policy
            dpid = H.proc(H.status(d), "handeyed")["pid"]
            os.kill(dpid, 9)
            st = H.wait_for(lambda: (s := H.status(d)) and H.proc(s, "handeyed")["pid"]
                            not in (None, dpid) and H.proc(s, "handeyed")["state"] == "READY"
                            and s, 10, "handeyed restarted after SIGKILL")
            self.assertEqual(H.proc(st, "handeyed")["last_exit"], "SIGKILL")
            self.assertEqual(H.proc(st, "handeyed")["restarts"], 1)
            r = H.handeye("proc", "restart", "nosuch", "--run-dir", d)
            self.assertNotEqual(r.returncode, 0)
            self.assertIn("no process 'nosuch'", r.stdout + r.stderr)
            # down: the supervisor exits 0 and every child is gone
            last = H.status(d)
            all_pids = [q["pid"] for q in last["processes"]] + list(pids.values())
            r = H.handeye("down", "--run-dir", d, timeout=30)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            self.assertEqual(p.wait(10), 0)
            for pid in all_pids:
                self.assertFalse(H.alive(pid), f"pid {pid} left behind")
                self.assertFalse(H.group_alive(pid), f"process group {pid} left behind")
            self.assertEqual(H.status(d)["state"], "stopped")
            self.assertFalse(os.path.exists(os.path.join(d, "supervisor.pid")))
            # every log line carries time and name
            for n in names:
                lines = H.read_log(d, n)
                self.assertTrue(any(" err: " in ln and "INFO started" in ln for ln in lines), n)
                for ln in lines:
                    m = H.LOG_LINE.match(ln)
                    self.assertIsNotNone(m, f"{n}.log: unstamped line {ln!r}")
                    self.assertEqual(m.group("name"), n)
        finally:
            H.stop(p)

    def test_system__bad_config_is_a_clear_error(self):
        d = H.tmpdir("badcfg")
        cfg = H.write_config(d, PORT, [("x", {"command": "/bin/true", "restart": "sometimes"})])
        r = H.handeye("up", "--config", cfg, "--run-dir", d, "--headless")
        self.assertEqual(r.returncode, 2)
        self.assertRegex(r.stderr, r"system\.ini:\d+: \[process\.x\] restart: 'sometimes' is not "
                                   r"one of always, on-failure, never")
        cfg = H.write_config(d, PORT, [("x", {"command": "{bin}/no-such-program"})])
        r = H.handeye("up", "--config", cfg, "--run-dir", d, "--headless")
        self.assertEqual(r.returncode, 2)
        self.assertIn("no-such-program is not an executable file", r.stderr)


if __name__ == "__main__":
    unittest.main(verbosity=2)
