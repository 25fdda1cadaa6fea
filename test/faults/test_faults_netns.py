#!/usr/bin/env python3
"""Three machines: the report's vision machine (tracker), workstation (handeyed, and
the operator's tools: init-tracker, the skill request, this test's listener) and arm PC
(plant_sim) each in a network namespace of its own, joined by veth pairs to a bridge that
lives in a fourth namespace (nothing is added to the host's network): 10.231.7.0/24, multicast
route 224.0.0.0/4 on each machine's eth0, LCM udpm://239.255.76.67:7804?ttl=1 (images 7805) (ttl=1: the
traffic crosses the private bridge, it never reaches the host). One supervisor per machine
('tools/handeye up --headless --only NAME --force' of the shipped config/system.ini with
lcm.ttl=1: each sees the others' heartbeats, which is expected here). Asserts: every process READY on its own machine, its heartbeats heard on
the workstation; the position skill tool.bl onto target.tr converges with the TRUE corner
distance from SIM_TRUTH < 1 mm, as on one host. Everything (supervisors, namespaces, bridge,
veths) is removed also on failure. Recipe: docs/system.md "Three machines"."""
import ctypes
import os
import signal
import subprocess
import time
import unittest

import fhelpers as F
from fhelpers import H

PORT = 7804                  # images on 7805
TAG = f"he7f{os.getpid() % 100000}"
BR = f"{TAG}br"                     # the bridge's namespace (the "switch")
MACHINES = [("arm", "handeye-plant", "10.231.7.3"),
            ("vis", "handeye-tracker", "10.231.7.1"),
            ("ws", "handeyed", "10.231.7.2")]
URL = f"udpm://239.255.76.67:{PORT}?ttl=1"
URL_IMG = URL + "&recv_buf_size=4194304"
CLONE_NEWNET = 0x40000000


def ip(*args, check=True):
    r = subprocess.run(["ip"] + list(args), capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"ip {' '.join(args)}: {r.stderr.strip()}")
    return r


def make_network():
    ip("netns", "add", BR)
    ip("-n", BR, "link", "add", "br0", "type", "bridge", "mcast_snooping", "0")
    ip("-n", BR, "link", "set", "br0", "up")
    for short, _, addr in MACHINES:
        ns = TAG + short
        ip("netns", "add", ns)
        # the pair is made in the machine's namespace; its peer goes to the switch
        ip("-n", ns, "link", "add", "eth0", "type", "veth", "peer", "name", f"p{short}",
           "netns", BR)
        ip("-n", BR, "link", "set", f"p{short}", "master", "br0", "up")
        ip("-n", ns, "addr", "add", addr + "/24", "dev", "eth0")
        for step in (["link", "set", "lo", "up"], ["link", "set", "eth0", "up"],
                     ["link", "set", "eth0", "multicast", "on"],
                     ["route", "add", "224.0.0.0/4", "dev", "eth0"]):
            ip("-n", ns, *step)


def remove_network():
    for short, _, _ in MACHINES + [("br", None, None)]:
        ns = TAG + short
        pids = ip("netns", "pids", ns, check=False).stdout.split()
        for pid in pids:
            try:
                os.kill(int(pid), signal.SIGKILL)
            except (ProcessLookupError, ValueError):
                pass
        ip("netns", "del", ns, check=False)


def enter(ns):
    """This process (single-threaded here) joins namespace ns: everything it starts too."""
    libc = ctypes.CDLL(None, use_errno=True)
    fd = os.open(f"/run/netns/{ns}", os.O_RDONLY)
    try:
        if libc.setns(fd, CLONE_NEWNET) != 0:
            raise OSError(ctypes.get_errno(), f"setns {ns}")
    finally:
        os.close(fd)


class ThreeMachines(unittest.TestCase):
    def test_faults__three_network_namespaces_position_converges_as_on_one_host(self):
        d = H.tmpdir("faults-netns")
        host_ns = os.open("/proc/self/ns/net", os.O_RDONLY)
        sups = []
        bus = None
        try:
            remove_network()
            make_network()
            enter(TAG + "ws")              # the test is the operator at the workstation
            for short, name, _ in MACHINES:
                rd = os.path.join(d, short)
                os.makedirs(rd)
                out = open(os.path.join(rd, "up.out"), "w")
                argv = (["ip", "netns", "exec", TAG + short, H.HANDEYE, "up", "--run-dir", rd]
                        + F.up_args(PORT, ttl=1) + ["--only", name, "--force",
                                                     "--set", "supervisor.foreign_check_s=0"])
                sups.append((short, name, rd, subprocess.Popen(
                    argv, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                    env=H.env(), start_new_session=True)))
                out.close()
                F.wait_ready(rd, sups[-1][3])
                st = H.status(rd)
                self.assertIn("ttl=1", st["lcm_url"])
            bus = F.Bus(URL_IMG)
            # every machine's process heard here, on the workstation
            beats = H.handeye("status", "--heartbeats", "--seconds", "2.5", "--lcm-url",
                              URL_IMG, timeout=30)
            for _, name, _ in MACHINES:
                self.assertIn(name, beats.stdout)
            print(F.init_tracker(URL_IMG))
            self.assertTrue(bus.all_tracked(), "the tracker (vision machine) locked on")
            t0 = time.time()
            r = F.position(URL_IMG, "target.tr", "tool.bl", wait=True, timeout=60)
            self.assertEqual(r.returncode, 0, r.stdout[-2000:] + r.stderr)
            time.sleep(0.3)
            err = F.touch_error(bus.truth)
            print(f"MEASURED netns.converge_time_s {time.time() - t0:.2f}")
            print(f"MEASURED netns.true_error_mm {err:.3f}")
            self.assertLess(err, F.TRUE_TOL_MM)
        finally:
            if bus:
                bus.close()
            for short, name, rd, p in reversed(sups):
                try:
                    H.stop(p, timeout=20)
                except AssertionError as e:
                    print(f"{short}: {e}")
            os.setns(host_ns, CLONE_NEWNET) if hasattr(os, "setns") else \
                ctypes.CDLL(None).setns(host_ns, CLONE_NEWNET)
            remove_network()
            left = [n for n in ip("netns", "list").stdout.split() if n.startswith(TAG)]
            self.assertEqual(left, [], "namespaces left")
        for short, name, rd, p in sups:
            self.assertEqual(p.returncode, 0, f"{short} supervisor: "
                             + F.tail(os.path.join(rd, "up.out")))


if __name__ == "__main__":
    unittest.main(verbosity=2)
