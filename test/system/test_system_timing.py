#!/usr/bin/env python3
"""Unit tests (no processes, no network) of the demo's timing figures (hetools.timing): the
latency split capture -> FEATURES -> TWIST and the host stalls from a synthetic LCM log with
known stamps, the overshoot of a station from the ARM_STATE tool positions of its visit
(hetools.demo.TaskRun over memq://), and the validation of --rates (sysconfig.parse_rates,
rate_overrides, 'tools/handeye demo --rates' and 'up --rates')."""
import contextlib
import io
import os
import unittest

import helpers as H
from hetools import channels, demo, supervisor, sysconfig, timing

T0 = 1_700_000_000_000_000     # us


def feature_msg(capture, process_us):
    from handeye import features_t
    m = features_t()
    m.utime, m.seq, m.process_us, m.nfeatures, m.features = capture, 0, process_us, 0, []
    return m.encode()


def twist_msg(utime, image_utime):
    from handeye import twist_t
    m = twist_t()
    m.utime, m.image_utime = utime, image_utime
    return m.encode()


def heartbeat_msg(process, pid, freezes, frozen_ms):
    from handeye import heartbeat_t
    m = heartbeat_t()
    m.utime, m.process, m.pid, m.detail = 0, process, pid, ""
    m.counter_names = ["frames", "freezes", "frozen_ms"]
    m.counter_values = [0, freezes, frozen_ms]
    m.ncounters = 3
    return m.encode()


def write_log(path):
    """Frames k = 0..9 captured at T0 + 50 ms k: FEATURES received (k + 2) ms after capture,
    tracked in 0.5 ms; TWIST computed 1 ms after the FEATURES arrived, for every second frame
    (a second TWIST on the same frame, 20 ms later, is not a frame's latency); a frame 99 ms
    before the window and heartbeats of two processes."""
    import lcm
    log = lcm.EventLog(path, "w", overwrite=True)
    log.write_event(T0 - 99_000 + 3_000, channels.FEATURES, feature_msg(T0 - 99_000, 400))
    log.write_event(T0 - 1_000, channels.HEARTBEAT, heartbeat_msg("plant", 7, 5, 300))
    log.write_event(T0 - 1_000, channels.HEARTBEAT, heartbeat_msg("daemon", 8, 1, 50))
    for k in range(10):
        cap = T0 + 50_000 * k
        recv = cap + (k + 2) * 1000
        log.write_event(recv, channels.FEATURES, feature_msg(cap, 500))
        if k % 2 == 0:
            log.write_event(recv + 1000, channels.TWIST, twist_msg(recv + 1000, cap))
            log.write_event(recv + 20_000, channels.TWIST, twist_msg(recv + 20_000, cap))
    # within the window: the plant saw one stall of 120 ms, then one of 180 ms; the daemon
    # the same two (one count each: a stall of the host stops every process)
    beats = [("plant", 7, 6, 420), ("daemon", 8, 2, 170), ("plant", 7, 7, 600),
             ("daemon", 8, 3, 350)]
    for i, b in enumerate(beats):
        log.write_event(T0 + 100_000 * (i + 1), channels.HEARTBEAT, heartbeat_msg(*b))
    log.close()


class LatencySplit(unittest.TestCase):
    def test_timing__split_of_known_stamps(self):
        feats = [(T0 + 3000, T0, 250), (T0 + 50_000 + 5000, T0 + 50_000, 750)]
        twists = [(T0 + 3500, T0), (T0 + 9000, T0), (T0 + 50_000 + 7000, T0 + 50_000),
                  (T0 + 60_000, 0)]                       # a twist of no frame: not counted
        s = timing.latency_split(feats, twists)
        self.assertEqual(s["capture_to_features"], {"p50": 4.0, "p95": 4.9, "p99": 4.98, "n": 2})
        self.assertEqual(s["tracking"], {"p50": 0.5, "p95": 0.725, "p99": 0.745, "n": 2})
        self.assertEqual(s["features_to_twist"], {"p50": 1.25, "p95": 1.925, "p99": 1.985,
                                                  "n": 2})
        self.assertEqual(s["capture_to_twist"], {"p50": 5.25, "p95": 6.825, "p99": 6.965,
                                                 "n": 2})

    def test_timing__split_and_stalls_from_a_log(self):
        path = os.path.join(H.tmpdir("timing"), "t.lcmlog")
        write_log(path)
        t = timing.analyse(path, "", (T0, T0 + 1_000_000))
        sp = t["latency_split"]
        # FEATURES: 2..11 ms after capture; median of 2..11 = 6.5
        self.assertEqual(sp["capture_to_features"]["n"], 10)
        self.assertEqual(sp["capture_to_features"]["p50"], 6.5)
        self.assertEqual(sp["tracking"], {"p50": 0.5, "p95": 0.5, "p99": 0.5, "n": 10})
        # frames 0, 2, 4, 6, 8: FEATURES 2, 4, 6, 8, 10 ms, the first TWIST 1 ms later
        self.assertEqual(sp["features_to_twist"], {"p50": 1.0, "p95": 1.0, "p99": 1.0, "n": 5})
        self.assertEqual(sp["capture_to_twist"], {"p50": 7.0, "p95": 10.6, "p99": 10.92,
                                                  "n": 5})
        hs = t["host_stalls"]
        self.assertEqual(hs["count"], 2)
        self.assertEqual(hs["worst_ms"], 180)
        self.assertEqual(hs["by_process"], {"plant": {"freezes": 2, "frozen_ms": 300},
                                            "daemon": {"freezes": 2, "frozen_ms": 300}})
        whole = timing.analyse(path)["latency_split"]     # the frame before the window too
        self.assertEqual(whole["capture_to_features"]["n"], 11)

    def test_timing__stalls_restart_and_quiet(self):
        beats = [("a", 1, 0, 0), ("a", 1, 1, 90), ("a", 2, 0, 0), ("a", 2, 1, 45),
                 ("b", 3, 0, 0), ("b", 3, 0, 0)]
        hs = timing.host_stalls(beats)           # pid 2 restarts the counters of "a"
        self.assertEqual((hs["count"], hs["worst_ms"]), (2, 90))
        self.assertEqual(timing.host_stalls([("b", 3, 4, 400), ("b", 3, 4, 400)])["count"], 0)
        self.assertEqual(timing.host_stalls([]), {"count": 0, "worst_ms": 0, "by_process": {}})


class Overshoot(unittest.TestCase):
    def test_timing__overshoot_along_the_approach(self):
        path = [(0, 0, 0), (5, 1, 0), (10.4, 0.5, 0), (10.1, 0, 0), (10, 0, 0)]
        self.assertAlmostEqual(timing.overshoot_mm(path), 0.4)
        self.assertEqual(timing.overshoot_mm([(0, 0, 0), (5, 0, 0), (10, 0, 0)]), 0.0)
        # sideways motion past the end is not along the approach
        self.assertEqual(timing.overshoot_mm([(0, 0, 0), (10, 3, 0), (10, 0, 0)]), 0.0)
        self.assertAlmostEqual(timing.overshoot_mm([(0, 0, 9), (0, 0, -0.3), (0, 0, 0)]), 0.3)
        self.assertIsNone(timing.overshoot_mm([(1, 1, 1), (1.05, 1, 1)]))
        self.assertIsNone(timing.overshoot_mm([(1, 1, 1)]))

    def test_demo__station_overshoot_from_arm_state(self):
        import lcm
        from handeye import arm_state_t, status_t
        lc = lcm.LCM("memq://")
        tr = demo.TaskRun(lc, "", "dwell 0.5\nstep a\nstep b\n", 10, 1, False, 1)

        def arm(x):
            m = arm_state_t()
            m.tool_p_mm, m.tool_q = [x, 0.0, 100.0], [1.0, 0, 0, 0]
            tr._on_arm(channels.ARM_STATE, m.encode())

        def status(t, step, name, state=status_t.STATE_RUNNING):
            st = status_t()
            st.utime, st.step, st.step_name, st.state, st.nsteps = int(t * 1e6), step, name, \
                state, 2
            st.latency_ms, st.message = 4.0, ""
            tr.on_status(st)
        arm(0.0)
        status(1.0, 0, "a")
        for x in (10.0, 20.0, 30.6, 30.2, 30.0):     # 0.6 mm past 30 along +x
            arm(x)
        status(3.0, 0, "a", status_t.STATE_CONVERGED)
        arm(30.0)                                    # after CONVERGED: not in the station
        status(3.1, 1, "b")
        for x in (25.0, 20.0, 20.0):                 # back along -x, no overshoot
            arm(x)
        status(4.0, 1, "b", status_t.STATE_CONVERGED)
        tr.unsubscribe()
        self.assertEqual([s["overshoot_mm"] for s in tr.stations], [0.6, 0.0])
        self.assertEqual([s["move_time_s"] for s in tr.stations], [1.5, 0.4])
        self.assertEqual(tr.window(), (1_000_000, 4_000_000))

    def test_demo__wait_at_rest_wants_rest_for_the_hold(self):
        """One still ARM_STATE between moving ones is not rest: the wait ends hold_s after the
        last moving one, and notes it when the arm never stays still that long."""
        import threading
        import time
        import lcm
        from hetools import lcmutil
        h = lcmutil.types()

        def publish(lc, pattern, stop):
            for still in pattern:
                if stop.is_set():
                    return
                m = h.arm_state_t()
                m.tool_v_mmps = [0.0, 0.0, 0.0] if still else [5.0, 0.0, 0.0]
                m.qd_radps = [0.0] * 6
                lc.publish(channels.ARM_STATE, m.encode())
                time.sleep(0.02)
        for pattern, want_note in (([False, True] * 15 + [True] * 40, False),
                                   ([False, True] * 60, True)):
            lc = lcm.LCM("memq://")
            stop = threading.Event()
            t = threading.Thread(target=publish, args=(lc, pattern, stop))
            notes = []
            t0 = time.monotonic()
            t.start()
            demo.wait_at_rest(lc, "", h, notes, timeout_s=1.5, hold_s=0.3)
            waited = time.monotonic() - t0
            stop.set()
            t.join()
            self.assertEqual(bool(notes), want_note, notes)
            if not want_note:   # 30 alternating messages (0.6 s) first, then 0.3 s still
                self.assertGreaterEqual(waited, 0.85, waited)


class Rates(unittest.TestCase):
    def test_rates__parse(self):
        self.assertEqual(sysconfig.parse_rates("100/50"), (100, 50))
        self.assertEqual(sysconfig.parse_rates(" 60 / 30 "), (60, 30))
        for text, want in (("50/60", "control rate 60 Hz is above the feature rate 50 Hz"),
                           ("101/50", "feature rate 101 Hz is outside 1..100 Hz"),
                           ("20/0", "control rate 0 Hz is outside 1..100 Hz"),
                           ("20", "expected FEATURE_HZ/CONTROL_HZ"),
                           ("20.5/10", "expected FEATURE_HZ/CONTROL_HZ")):
            with self.assertRaises(sysconfig.ConfigError) as c:
                sysconfig.parse_rates(text)
            self.assertIn(want, str(c.exception))
            self.assertIn(f"--rates {text}", str(c.exception))

    def test_rates__every_process_gets_its_keys(self):
        cfg = sysconfig.load(sysconfig.DEFAULT_CONFIG, sysconfig.rate_overrides(100, 50))
        self.assertEqual(cfg.rates, {"feature": 100, "control": 50})
        argv = {p.name: " ".join(p.argv) for p in cfg.processes}
        for name, keys in (("handeye-plant", ["sim.image_hz=100", "sim.state_hz=100",
                                              "sim.truth_hz=100"]),
                           ("handeye-tracker", ["tracker.rate_hz=100"]),
                           ("handeyed", ["control.feature_rate_hz=100", "control.rate_hz=50"])):
            self.assertTrue(argv[name].endswith(" ".join(f"--set {k}" for k in keys)),
                            argv[name])
        # the file's own args stay before them, as with the file's [rates] (20/10)
        plain = {p.name: p.argv for p in sysconfig.load().processes}
        for p in cfg.processes:
            own = len(p.argv) - 2 * len(sysconfig.RATE_KEYS[os.path.basename(p.argv[0])])
            self.assertEqual(len(p.argv), len(plain[p.name]))
            self.assertEqual(p.argv[:own], plain[p.name][:own])
        self.assertIn("--set safety.feature_stale_frames=6", argv["handeyed"])

    def test_rates__section_errors_name_the_key(self):
        d = H.tmpdir("rates")
        path = os.path.join(d, "system.ini")
        for body, want in (("feature_hz = 30\ncontrol_hz = 60\n",
                            r"system\.ini:3: \[rates\] control_hz: 60 Hz is above feature_hz 30"),
                           ("feature_hz = 101\n", r"system\.ini:2: \[rates\] feature_hz: 101 is "
                                                  r"above the maximum 100"),
                           ("frame_hz = 20\n", r"system\.ini:2: \[rates\] frame_hz: unknown key")):
            with open(path, "w") as f:
                f.write("[rates]\n" + body + "[process.p]\ncommand = /bin/true\n")
            with self.assertRaisesRegex(sysconfig.ConfigError, want):
                sysconfig.load(path)
        with open(path, "w") as f:       # no [rates]: the processes' own configs
            f.write("[process.d]\ncommand = /bin/handeyed\nargs = -x\n")
        cfg = sysconfig.load(path)
        self.assertIsNone(cfg.rates)
        self.assertEqual(cfg.processes[0].argv, ["/bin/handeyed", "-x"])
        cfg = sysconfig.load(path, sysconfig.rate_overrides(60, 30))
        self.assertEqual(cfg.processes[0].argv, ["/bin/handeyed", "-x", "--set",
                                                 "control.feature_rate_hz=60", "--set",
                                                 "control.rate_hz=30"])

    def test_rates__demo_and_up_refuse_bad_rates(self):
        with self.assertRaises(SystemExit) as c:
            demo.main(["--rates", "30/60"])
        self.assertIn("handeye demo: --rates 30/60: the control rate 60 Hz is above the "
                      "feature rate 30 Hz", str(c.exception.code))
        err = io.StringIO()
        with contextlib.redirect_stderr(err):
            rc = supervisor.main(["--rates", "0/1", "--run-dir", H.tmpdir("rates-up")])
        self.assertEqual(rc, supervisor.EXIT_CONFIG)
        self.assertIn("handeye up: --rates 0/1: the feature rate 0 Hz is outside", err.getvalue())


if __name__ == "__main__":
    unittest.main(verbosity=2)
