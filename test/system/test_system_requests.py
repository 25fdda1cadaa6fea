#!/usr/bin/env python3
"""The request commands publish the right messages, republish them until the receiver answers on
HANDEYE_ACK (never once more after it did), and fail naming the command when it does not;
'run' follows STATUS to the end: exit 0 only on DONE for its request id, 1 on FAULT, 3 without
an answer (then STOP). The daemon and the plant here are scripted in the test (they answer
every copy as the real ones do). Ports 7786 (skills, perturb) and 7787 (run)."""
import math
import os
import threading
import time
import unittest

import helpers as H
from hetools import channels

SKILLS, RUN = 7786, 7787


RECEIVER = {ch: (channels.TYPE[ch], proc) for ch, proc in channels.RECEIVER.items()}


class Bus:
    """Collects every message of some channels on a port, in a thread; answers the commands
    among them on HANDEYE_ACK (unless answer=False), the first copy of each (sender, seq)
    only being kept in `got` (every copy is counted in `copies`)."""

    def __init__(self, port, channels, on=None, answer=True, drop_first=0):
        import lcm
        self.lc = lcm.LCM(H.url(port))
        self.got = []
        self.copies = {}
        self.answer = answer
        self.drop_first = drop_first   # copies of each command ignored (as if lost) before one is
        self.on = on
        for ch in channels:
            self.lc.subscribe(ch, self._rx)
        self.done = threading.Event()
        self.t = threading.Thread(target=self._pump, daemon=True)
        self.t.start()

    def _rx(self, ch, data):
        if ch in RECEIVER:
            import handeye
            typ, proc = RECEIVER[ch]
            m = getattr(handeye, typ).decode(data)
            key = (m.sender, m.seq)
            n = self.copies[key] = self.copies.get(key, 0) + 1
            if n <= self.drop_first:
                return
            if self.answer:
                H.ack(self.lc, m, proc, ch, 0 if n == self.drop_first + 1 else 1)
            if n > self.drop_first + 1:
                return
        self.got.append((ch, data))
        if self.on:
            self.on(self, ch, data)

    def _pump(self):
        while not self.done.is_set():
            self.lc.handle_timeout(20)

    def wait(self, n, timeout=3):
        end = time.monotonic() + timeout
        while time.monotonic() < end and len(self.got) < n:
            time.sleep(0.02)
        return self.got

    def close(self):
        self.done.set()
        self.t.join()


def status(req_id, state, step=0, nsteps=0, name="", fault=0, norm=0.0, msg=""):
    from handeye import status_t
    s = status_t()
    s.utime = int(time.time() * 1e6)
    s.request_id, s.state, s.fault = req_id, state, fault
    s.step, s.nsteps, s.step_name = step, nsteps, name
    s.nerror, s.error, s.error_norm, s.error_px = 1, [norm], norm, norm * 1000
    s.npoints = s.nlines = 0
    s.latency_ms = 12.5
    s.message = msg
    return s.encode()


class FakeDaemon:
    """Answers a CMD_TASK with a scripted list of (state, step) STATUS messages at 20 Hz."""

    def __init__(self, script):
        self.script = script
        self.requests = []
        self.bus = Bus(RUN, [channels.SKILL], self.on)

    def on(self, bus, ch, data):
        from handeye import skill_request_t
        r = skill_request_t.decode(data)
        self.requests.append(r)
        if r.command == skill_request_t.CMD_TASK:
            threading.Thread(target=self.play, args=(r.id,), daemon=True).start()

    def play(self, req_id):
        for state, step, extra in self.script:
            self.bus.lc.publish(channels.STATUS, status(req_id, state, step, 4,
                                                         f"station{step}", **extra))
            time.sleep(0.05)


class Requests(unittest.TestCase):
    def test_system__skill_requests_publish_named_features(self):
        from handeye import skill_request_t as R
        bus = Bus(SKILLS, [channels.SKILL])
        try:
            r = H.handeye("position", "--p", "target.sp", "--s", "tool.sp", "--k1", "0.5",
                          "--tol-px", "0.3", "--dwell", "1", "--id", "42",
                          "--lcm-url", H.url(SKILLS))
            self.assertEqual(r.returncode, 0, r.stderr)
            r = H.handeye("pose", "--p", "target.tl", "--s", "tool.bl", "--t", "tool.br",
                          "--l", "target.top", "--m", "target.left", "--approach",
                          "--lcm-url", H.url(SKILLS))
            self.assertEqual(r.returncode, 0, r.stderr)
            r = H.handeye("align-point", "--p", "a", "--s", "b", "--l", "c", "--x", "d",
                          "--lcm-url", H.url(SKILLS))
            self.assertEqual(r.returncode, 0, r.stderr)
            for c in ("stop", "clear"):
                self.assertEqual(H.handeye(c, "--lcm-url", H.url(SKILLS)).returncode, 0)
            got = [R.decode(d) for _, d in bus.wait(5)]
        finally:
            bus.close()
        self.assertEqual(len(got), 5)
        p = got[0]
        self.assertEqual((p.id, p.command, p.skill), (42, R.CMD_SKILL, R.SKILL_POSITION))
        self.assertEqual((p.p, p.s, p.t, p.l, p.m, p.x), ("target.sp", "tool.sp", "", "", "", ""))
        self.assertEqual((p.k1, p.tolerance_px, p.dwell_s, p.approach), (0.5, 0.3, 1.0, False))
        q = got[1]
        self.assertEqual(q.skill, R.SKILL_POSE)
        self.assertEqual((q.p, q.s, q.t, q.l, q.m), ("target.tl", "tool.bl", "tool.br",
                                                      "target.top", "target.left"))
        self.assertTrue(q.approach)
        self.assertGreater(q.id, 0)
        self.assertEqual((got[2].skill, got[2].x), (R.SKILL_ALIGN_POINT, "d"))
        self.assertEqual(got[3].command, R.CMD_STOP)
        self.assertEqual(got[4].command, R.CMD_CLEAR)
        for g in got:
            self.assertGreater(g.utime, 0)
            self.assertTrue(g.sender.startswith("handeye-cli:"), g.sender)
            self.assertEqual(g.seq, 1)          # one command per process: its first
        self.assertEqual(set(bus.copies.values()), {1})   # answered at once: no copy resent

    def test_system__commands_republished_until_answered(self):
        """Two copies of each lost: the third is answered, and the tool says so; an unanswered
        command fails with exit 3 naming it, after several copies."""
        from handeye import skill_request_t as R
        bus = Bus(SKILLS, [channels.SKILL, channels.SIM_CONTROL], drop_first=2)
        try:
            r = H.handeye("position", "--p", "a", "--s", "b", "--lcm-url", H.url(SKILLS))
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertIn("after 3 copies", r.stdout)
            r = H.handeye("perturb", "noise", "3", "--lcm-url", H.url(SKILLS))
            self.assertEqual(r.returncode, 0, r.stderr)
            got = bus.wait(2)
        finally:
            bus.close()
        self.assertEqual(len(got), 2)
        self.assertEqual(sorted(bus.copies.values()), [3, 3])
        self.assertEqual(R.decode(got[0][1]).command, R.CMD_SKILL)
        mute = Bus(SKILLS, [channels.SKILL], answer=False)
        try:
            t0 = time.monotonic()
            r = H.handeye("stop", "--lcm-url", H.url(SKILLS))
            took = time.monotonic() - t0
        finally:
            mute.close()
        self.assertEqual(r.returncode, 3, r.stdout + r.stderr)
        self.assertIn("(STOP): no answer from handeyed on HANDEYE_SKILL within 3 s", r.stderr)
        self.assertGreaterEqual(sum(mute.copies.values()), 5)
        self.assertLess(took, 10)

    def test_system__bad_requests_refused_before_sending(self):
        r = H.handeye("pose", "--p", "a", "--s", "b", "--l", "c", "--lcm-url", H.url(SKILLS))
        self.assertEqual(r.returncode, 2)
        self.assertIn("the following arguments are required: --t, --m", r.stderr)
        r = H.handeye("position", "--p", "bad name", "--s", "x", "--lcm-url", H.url(SKILLS))
        self.assertEqual(r.returncode, 2)
        self.assertIn("is not a feature name", r.stderr)
        r = H.handeye("position", "--p", "a", "--s", "b", "--k1", "nan",
                      "--lcm-url", H.url(SKILLS))
        self.assertEqual(r.returncode, 2)
        r = H.handeye("run", "/nonexistent.task")
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("cannot read /nonexistent.task", r.stderr)
        d = H.tmpdir("emptytask")
        empty = os.path.join(d, "e.task")
        open(empty, "w").close()
        r = H.handeye("run", empty)
        self.assertIn("is empty", r.stderr)

    def test_system__perturb_publishes_sim_control(self):
        from handeye import sim_control_t as C
        bus = Bus(SKILLS, [channels.SIM_CONTROL])
        try:
            r = H.handeye("perturb", "move", "--camera", "1", "--dp", "30", "0", "-5",
                          "--rot", "0", "0", "3", "--lcm-url", H.url(SKILLS))
            self.assertEqual(r.returncode, 0, r.stderr)
            r = H.handeye("perturb", "occlude", "--camera", "0", "--rect", "10", "20", "30", "40",
                          "--grey", "128", "--lcm-url", H.url(SKILLS))
            self.assertEqual(r.returncode, 0, r.stderr)
            r = H.handeye("perturb", "noise", "4", "--lcm-url", H.url(SKILLS))
            self.assertEqual(r.returncode, 0, r.stderr)
            got = [C.decode(d) for _, d in bus.wait(3)]
        finally:
            bus.close()
        self.assertEqual(len(got), 3)
        m = got[0]
        self.assertEqual((m.command, m.camera), (C.CMD_MOVE_CAMERA, 1))
        self.assertEqual(list(m.dp_mm), [30.0, 0.0, -5.0])
        self.assertAlmostEqual(m.drot_rad[2], math.radians(3))
        self.assertEqual(m.drot_rad[0], 0.0)
        o = got[1]
        self.assertEqual((o.command, o.camera, list(o.rect_px), o.value),
                         (C.CMD_OCCLUDE, 0, [10, 20, 30, 40], 128.0))
        self.assertEqual((got[2].command, got[2].value), (C.CMD_SET_NOISE, 4.0))
        r = H.handeye("perturb", "occlude", "--camera", "0", "--rect", "1", "1", "0", "5",
                      "--lcm-url", H.url(SKILLS))
        self.assertNotEqual(r.returncode, 0)

    def task(self):
        d = H.tmpdir("task")
        p = os.path.join(d, "t.task")
        with open(p, "w") as f:
            f.write("# a task the scripted daemon does not parse\nstep a\nstep b\n")
        return p

    def test_system__run_done_is_success(self):
        from handeye import status_t as S
        script = [(S.STATE_RUNNING, k, {"norm": 0.01 / (k + 1)}) for k in range(4)]
        script += [(S.STATE_CONVERGED, 3, {}), (S.STATE_DONE, 3, {"msg": "all stations"})]
        fd = FakeDaemon(script)
        path = self.task()
        try:
            r = H.handeye("run", path, "--lcm-url", H.url(RUN), "--wait-timeout", "20")
        finally:
            fd.bus.close()
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertEqual(len(fd.requests), 1)
        with open(path) as f:
            self.assertEqual(fd.requests[0].task_text, f.read())
        self.assertIn("step 4/4 station3", r.stdout)
        self.assertIn("DONE: all stations", r.stdout)

    def test_system__run_fault_is_failure(self):
        from handeye import status_t as S
        fd = FakeDaemon([(S.STATE_RUNNING, 0, {}),
                         (S.STATE_FAULT, 0, {"fault": S.FAULT_STALE_FEATURES,
                                             "msg": "features 4 frames old"})])
        try:
            r = H.handeye("run", self.task(), "--lcm-url", H.url(RUN), "--wait-timeout", "20")
        finally:
            fd.bus.close()
        self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
        self.assertIn("FAULT (stale features): features 4 frames old", r.stderr)

    def test_system__run_without_answer_or_end_times_out(self):
        t0 = time.monotonic()
        r = H.handeye("run", self.task(), "--lcm-url", H.url(RUN), "--ack-timeout", "1")
        self.assertEqual(r.returncode, 3, r.stdout + r.stderr)
        self.assertIn("no answer from handeyed on HANDEYE_SKILL within 1 s", r.stderr)
        self.assertLess(time.monotonic() - t0, 10)
        from handeye import skill_request_t as R
        from handeye import status_t as S
        fd = FakeDaemon([(S.STATE_RUNNING, 0, {})])           # acknowledges, then silence
        try:
            r = H.handeye("run", self.task(), "--lcm-url", H.url(RUN), "--wait-timeout", "1.5")
            time.sleep(0.3)
        finally:
            fd.bus.close()
        self.assertEqual(r.returncode, 3, r.stdout + r.stderr)
        self.assertIn("timed out after 1.5 s", r.stderr)
        self.assertEqual([q.command for q in fd.requests], [R.CMD_TASK, R.CMD_STOP])


if __name__ == "__main__":
    unittest.main(verbosity=2)
