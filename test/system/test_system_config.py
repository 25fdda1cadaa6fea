#!/usr/bin/env python3
"""Unit tests (no processes, no network) of config/system.ini loading, the LCM URL, the host
checks of FIELD-NOTES (rmem_max, multicast route) on fake /proc files, restart backoff, and the
demo's camera offsets from config/cameras.ini."""
import os
import types
import unittest

import helpers as H
from hetools import sysconfig
from hetools.demo import camera_offsets


def write(d, name, text):
    p = os.path.join(d, name)
    with open(p, "w") as f:
        f.write(text)
    return p


ROUTE_HEAD = "Iface\tDestination\tGateway\tFlags\tRefCnt\tUse\tMetric\tMask\tMTU\tWindow\tIRTT\n"


class Config(unittest.TestCase):
    def setUp(self):
        self.d = H.tmpdir("cfg")

    def test_system__default_config_loads(self):
        cfg = sysconfig.load()
        self.assertEqual([p.name for p in cfg.processes],
                         ["handeye-plant", "handeye-tracker", "handeyed"])
        self.assertEqual(cfg.lcm_url, "udpm://239.255.76.67:7667?ttl=0")
        # images on a port of their own: only the tracker receives them
        self.assertEqual(cfg.images_url, "udpm://239.255.76.67:7668?ttl=0&recv_buf_size=4194304")
        # [rates] 20/10 after each process's own args
        extra = {"handeye-plant": ["--set", "sim.images_lcm_url=" + cfg.images_url,
                                   "--set", "sim.image_hz=20", "--set", "sim.state_hz=20",
                                   "--set", "sim.truth_hz=20"],
                 "handeye-tracker": ["--set", "tracker.images_lcm_url=" + cfg.images_url,
                                     "--set", "tracker.rate_hz=20"],
                 "handeyed": ["--set", "control.delay_compensation=on",
                              "--set", "safety.request_max_k1=10",
                              "--set", "safety.feature_stale_frames=6",
                              "--set", "safety.feature_stale_min_ms=300",
                              "--set", "safety.arm_stale_ms=350",
                              "--set", "safety.stale_hold_ms=2000",
                              "--set", "safety.hold_resume_ms=100",
                              "--set", "online.enabled=true",
                              "--set", "control.feature_rate_hz=20",
                              "--set", "control.rate_hz=10"]}
        self.assertEqual(cfg.rates, {"feature": 20, "control": 10})
        for p in cfg.processes:
            self.assertEqual(p.argv[0], os.path.join(sysconfig.paths.BIN, p.name))
            url = cfg.lcm_url_images if p.name == "handeye-tracker" else cfg.lcm_url
            self.assertEqual(p.argv[1:], ["--lcm-url", url] + extra[p.name])
            self.assertTrue(p.required)
            self.assertEqual(p.policy.restart, "always")
            self.assertEqual(p.policy.hang_timeout_s, 4.0)

    def test_system__images_port_follows_the_bus_port(self):
        cfg = sysconfig.load(port=7792)
        self.assertEqual(cfg.lcm_url, "udpm://239.255.76.67:7792?ttl=0")
        self.assertEqual(cfg.images_url, "udpm://239.255.76.67:7793?ttl=0&recv_buf_size=4194304")
        path = os.path.join(self.d, "one.ini")
        with open(path, "w") as f:
            f.write("[lcm]\nport = 7700\n\n[process.x]\ncommand = /bin/true\n"
                    "args = {images_url}\n")
        cfg = sysconfig.load(path)          # no images_port: images on the bus
        self.assertEqual(cfg.images_url, cfg.lcm_url_images)
        self.assertEqual(cfg.processes[0].argv[1:], [cfg.lcm_url_images])
        with open(path, "w") as f:
            f.write("[lcm]\nport = 7700\nimages_port = 80\n\n[process.x]\ncommand = /bin/true\n")
        with self.assertRaisesRegex(sysconfig.ConfigError, r"one\.ini:3: \[lcm\] images_port"):
            sysconfig.load(path)

    def test_system__config_values_overrides_and_placeholders(self):
        p = write(self.d, "s.ini", "[lcm]\nport = 7790   # inline comment\nttl = 0\n"
                  "recv_buf_size = 1000\n\n[supervisor]\nstop_grace_s = 2\nrestart = never\n\n"
                  "[process.b]\ncommand = /bin/echo\nargs = {name} '{lcm_url}' x\norder = 2\n"
                  "env = A=1 B='two words'\nimages = yes\n\n"
                  "[process.a]\ncommand = /bin/true\norder = 1\nheartbeat = none\n"
                  "stop_grace_s = 5\nrequired = off\n")
        cfg = sysconfig.load(p, ["process.b.restart=always", "lcm.ttl=1"])
        self.assertEqual([q.name for q in cfg.processes], ["a", "b"])
        a, b = cfg.processes
        self.assertEqual(b.argv, ["/bin/echo", "b",
                                  "udpm://239.255.76.67:7790?ttl=1&recv_buf_size=1000", "x"])
        self.assertEqual(b.env, {"A": "1", "B": "two words"})
        self.assertEqual((b.policy.restart, b.policy.stop_grace_s), ("always", 2.0))
        self.assertEqual((a.policy.restart, a.policy.stop_grace_s), ("never", 5.0))
        self.assertIsNone(a.heartbeat)
        self.assertFalse(a.required)
        self.assertEqual(a.lcm_url, "udpm://239.255.76.67:7790?ttl=1")
        self.assertEqual(sysconfig.load(p, port=7791).port, 7791)

    def test_system__task_world_becomes_scene_args(self):
        text = ("scene config/scenes/tower.ini  # the blocks\ntracker = config/t.ini\n"
                "plant sim.gripper parallel\nplant sim.blur_sigma=0.5\nstep a\nscene late.ini\n")
        ov = sysconfig.task_world(text)
        self.assertEqual(ov, ["scene.file=config/scenes/tower.ini", "scene.tracker=config/t.ini",
                              "scene.plant=sim.gripper=parallel sim.blur_sigma=0.5"])
        cfg = sysconfig.load(None, ov)
        plant = next(p for p in cfg.processes if p.name == "handeye-plant")
        tracker = next(p for p in cfg.processes if p.name == "handeye-tracker")
        self.assertIn("sim.scene=config/scenes/tower.ini", plant.argv)
        self.assertIn("sim.gripper=parallel", plant.argv)
        self.assertEqual(tracker.argv[-2:], ["--config", "config/t.ini"])
        self.assertEqual(cfg.scene["tracker"], "config/t.ini")
        daemon = next(p for p in cfg.processes if p.name == "handeyed")
        self.assertEqual(daemon.argv[-2:], ["--set", "online.enabled=false"])   # no tool plate
        cfg = sysconfig.load(None, sysconfig.task_world("scene config/scenes/pose.ini\n"))
        daemon = next(p for p in cfg.processes if p.name == "handeyed")
        # pose.ini's disk: centre (1.5, -80, -78), turned 40 deg about x: bl, br, tr, tl
        want = [1.5, -84.261, -142.93, 1.5, -15.317, -85.079, 1.5, -75.739, -13.07,
                1.5, -144.683, -70.921]
        got = [float(v) for v in daemon.argv[-1].split("=", 1)[1].split(",")]
        self.assertEqual(daemon.argv[-2], "--set")
        for g, w in zip(got, want):
            self.assertAlmostEqual(g, w, places=2)
        self.assertEqual(len(got), 12)
        with self.assertRaisesRegex(sysconfig.ConfigError, r"\[scene\] plant.*'x' is not KEY=VALUE"):
            sysconfig.load(None, ["scene.plant=x"])
        with self.assertRaisesRegex(sysconfig.ConfigError, r"unknown key"):
            sysconfig.load(None, ["scene.bogus=1"])

    def test_system__config_errors_name_file_line_key(self):
        cases = [
            ("[process.x]\ncommand = /bin/true\nrestart = sometimes\n",
             r"s\.ini:3: \[process\.x\] restart: 'sometimes' is not one of always, on-failure"),
            ("[process.x]\ncommand = /bin/true\ncolour = red\n",
             r"s\.ini:3: \[process\.x\] colour: unknown key"),
            ("[process.x]\nargs = -v\n", r"s\.ini:1: \[process\.x\] command: missing"),
            ("[lcm]\nport = 80\n[process.x]\ncommand = /bin/true\n",
             r"s\.ini:2: \[lcm\] port: 80 is below the minimum 1024"),
            ("[lcm]\naddress = 10.0.0.1\n[process.x]\ncommand = /bin/true\n",
             r"s\.ini:2: \[lcm\] address: 10\.0\.0\.1 is not a multicast address"),
            ("[process.x]\ncommand = /bin/true\nargs = {nope}\n",
             r"s\.ini:3: \[process\.x\] args: unknown placeholder \{nope\}"),
            ("[process.x]\ncommand = /bin/true\nenv = JUNK\n",
             r"s\.ini:3: \[process\.x\] env: 'JUNK' is not NAME=VALUE"),
            ("[process.x]\ncommand = /bin/true\n[process.x]\ncommand = /bin/true\n",
             r"s\.ini:3: section \[process\.x\] appears twice"),
            ("[process.x]\ncommand = /bin/true\ncommand = /bin/false\n",
             r"s\.ini:3: \[process\.x\] command: given twice"),
            ("[procs]\n", r"s\.ini:1: unknown section \[procs\]"),
            ("[lcm]\nport = 7790\n", r"no \[process\.NAME\] section"),
            ("[supervisor]\ncrash_limit = 0\n[process.x]\ncommand = /bin/true\n",
             r"s\.ini:2: \[supervisor\] crash_limit: 0 is below the minimum 1"),
            ("[process.x]\ncommand = /bin/true\nrequired = maybe\n",
             r"s\.ini:3: \[process\.x\] required: 'maybe' is not a boolean"),
            ("just text\n", r"s\.ini:1: expected 'key = value'"),
        ]
        for text, pattern in cases:
            p = write(self.d, "s.ini", text)
            with self.assertRaises(sysconfig.ConfigError, msg=text) as cm:
                sysconfig.load(p)
            self.assertRegex(str(cm.exception), pattern)
        p = write(self.d, "s.ini", "[process.x]\ncommand = /bin/true\n")
        with self.assertRaisesRegex(sysconfig.ConfigError, "expected SECTION.KEY=VALUE"):
            sysconfig.load(p, ["nodot=1"])
        with self.assertRaisesRegex(sysconfig.ConfigError,
                                    r"\[process\.x\] command: /bin/no-such is not an executable"):
            p = write(self.d, "s.ini", "[process.x]\ncommand = /bin/no-such\n")
            sysconfig.check_executables(sysconfig.load(p))

    def test_system__backoff_doubles_to_the_cap(self):
        pol = sysconfig.Policy()
        pol.backoff_initial_s, pol.backoff_max_s = 0.5, 3.0
        self.assertEqual([pol.backoff_s(k) for k in range(1, 6)], [0.5, 1.0, 2.0, 3.0, 3.0])

    def test_system__rmem_check(self):
        f = write(self.d, "rmem", "212992\n")
        with self.assertRaises(sysconfig.NetError) as cm:
            sysconfig.check_rmem(4194304, f, is_root=False)
        self.assertIn("net.core.rmem_max is 212992, below recv_buf_size=4194304", str(cm.exception))
        self.assertIn("sysctl -w net.core.rmem_max=8388608", str(cm.exception))
        logged = []
        self.assertEqual(sysconfig.check_rmem(4194304, f, is_root=True, log=logged.append),
                         8388608)
        with open(f) as fh:
            self.assertEqual(fh.read().strip(), "8388608")
        self.assertIn("raised net.core.rmem_max from 212992 to 8388608", logged[0])
        self.assertEqual(sysconfig.check_rmem(4194304, f, is_root=False), 8388608)
        self.assertIsNone(sysconfig.check_rmem(0, "/nonexistent"))

    def test_system__multicast_route_check(self):
        default = ROUTE_HEAD + "eth0\t00000000\t010200C0\t0003\t0\t0\t0\t00000000\t0\t0\t0\n"
        mcast = ROUTE_HEAD + "lo\t000000E0\t00000000\t0001\t0\t0\t0\t000000F0\t0\t0\t0\n"
        lan = ROUTE_HEAD + "eth0\t000200C0\t00000000\t0001\t0\t0\t0\t00FFFFFF\t0\t0\t0\n"
        for table, ok in ((default, True), (mcast, True), (lan, False), (ROUTE_HEAD, False)):
            f = write(self.d, "route", table)
            self.assertEqual(sysconfig.has_route("239.255.76.67",
                                                 sysconfig.routes(f)), ok, table)
        f = write(self.d, "route", lan)
        with self.assertRaises(sysconfig.NetError) as cm:
            sysconfig.check_multicast_route("239.255.76.67", f, is_root=False)
        self.assertIn("no route for the LCM multicast group 239.255.76.67", str(cm.exception))
        self.assertIn("ip route add 224.0.0.0/4 dev lo", str(cm.exception))
        ran = []

        def run(argv):
            ran.append(" ".join(argv))
            if argv[:3] == ["ip", "route", "add"]:
                write(self.d, "route", mcast)
            return types.SimpleNamespace(returncode=0, stderr="")
        self.assertTrue(sysconfig.check_multicast_route("239.255.76.67", f, is_root=True,
                                                        run=run, log=lambda s: None))
        self.assertEqual(ran, sysconfig.MCAST_FIX)
        self.assertFalse(sysconfig.check_multicast_route("239.255.76.67", f, is_root=False))

        def fail(argv):
            return types.SimpleNamespace(returncode=2, stderr="RTNETLINK answers: denied")
        f = write(self.d, "route", lan)
        with self.assertRaisesRegex(sysconfig.NetError, "RTNETLINK answers: denied"):
            sysconfig.check_multicast_route("239.255.76.67", f, is_root=True, run=fail)

    def test_system__camera_offsets_against_the_nominal_calibration(self):
        """The demo's camera offsets: a truth whose camera 0 is the nominal one and camera 1
        the nominal one moved by (10, 18, -5) mm and turned 2.5 deg about z (as
        config/cameras.ini's true.camera1) give 0 / 0 and 21.2 mm / 2.5 deg."""
        import types
        import numpy as np
        from hetools import demo, geom
        path = os.path.join(H.ROOT, "config", "cameras.ini")
        nom = demo.nominal_rotations(path)
        c1, R1 = nom[1]
        truth = types.SimpleNamespace(
            cam_c_mm=[list(nom[0][0]), list(np.add(c1, [10, 18, -5]))],
            cam_q=[geom.matrix_quat(nom[0][1]),
                   geom.matrix_quat(geom.camera_turn(R1, np.radians([0, 0, 2.5])))])
        offs = camera_offsets(truth, path)
        self.assertEqual(len(offs), 2)
        self.assertAlmostEqual(offs[0][0], 0.0)
        self.assertAlmostEqual(offs[0][1], 0.0, places=5)
        self.assertAlmostEqual(offs[1][0], (10 ** 2 + 18 ** 2 + 5 ** 2) ** 0.5, places=6)
        self.assertAlmostEqual(offs[1][1], 2.5, places=5)

    def test_system__supervisor_lcm_receive_error_is_one_event(self):
        """An LCM receive error (the bus's socket gone) is logged once as an error event and
        does not raise out of the supervision loop."""
        import collections
        import io
        from hetools import supervisor

        class DeadBus:
            calls = 0

            def handle_timeout(self, ms):
                DeadBus.calls += 1
                raise OSError(9, "Bad file descriptor")
        sv = object.__new__(supervisor.Supervisor)
        sv.lc, sv.lcm_error, sv.tty, sv.dirty = DeadBus(), None, False, False
        sv.events, sv.slog, sv.out = collections.deque(maxlen=10), io.StringIO(), io.StringIO()
        sv.handle_lcm()
        sv.handle_lcm()
        self.assertEqual(DeadBus.calls, 2)
        errors = [e for e in sv.events if "LCM receive failed" in e]
        self.assertEqual(len(errors), 1, list(sv.events))
        self.assertIn("supervisor error", errors[0])
        self.assertIn("Bad file descriptor", sv.lcm_error)


if __name__ == "__main__":
    unittest.main(verbosity=2)
