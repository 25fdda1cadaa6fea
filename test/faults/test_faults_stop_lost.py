#!/usr/bin/env python3
"""STOP lost: the stop path is fail-safe without it. The shipped system in a private network
namespace (test/lib/netns.sh; port 7818, images 7819); a position skill moving tool.bl onto
target.tr; then every UDP datagram dropped for 2 s (nftables on the namespace's loopback
input) and 'tools/handeye stop' sent into the blackout: its copies, the daemon's twists and
everything else are lost. Asserts: the arm is at rest when the link comes back, having gone
no further than the arm at its speed goes in 0.5 s (the plant's dead-man, 250 ms, and its
quick stop), and it took no twist during the blackout; the STOP is delivered once the link is
back (republished until acknowledged) and the daemon is IDLE; the arm stays at rest, the
target is not reached."""
import math
import os
import subprocess
import sys
import threading
import time
import unittest

import fhelpers as F
from fhelpers import H

PORT = 7818                  # images on 7819
BLACKOUT_S = 2.0
STOP_BOUND_S = 0.5
INSIDE = "HANDEYE_TEST_INSIDE_NETNS"
NETNS = os.path.join(H.ROOT, "test", "lib", "netns.sh")


def nft(*args):
    r = subprocess.run(["nft"] + list(args), capture_output=True, text=True)
    if r.returncode != 0:
        raise AssertionError(f"nft {' '.join(args)}: {r.stderr.strip()}")


def stop_sender(url):
    """The tools' Commander on an LCM instance of its own, receiving already (udpm sets up its
    receive socket, and its self test, at the first handle: not in a blackout)."""
    from hetools import command
    lc = F.lcm.LCM(url)
    cm = command.Commander(lc, name="test-stop-lost", timeout_s=10.0)
    lc.handle_timeout(10)
    return cm


def send_stop(cm, sent):
    """STOP through cm (republished until acknowledged, 10 s at most); fills sent: t0 (first
    copy), copies, t_ack and ack, or error."""
    from hetools import channels, command
    from hetools.req import request
    h = cm.h
    sent["t0"] = time.time()
    try:
        sent["ack"] = cm.send(channels.SKILL, request(h, h.skill_request_t.CMD_STOP), "STOP",
                              urgent=True)
        sent["t_ack"] = time.time()
    except command.CommandError as e:
        sent["error"] = str(e)
    sent["copies"] = cm.copies[-1] if cm.copies else 0


class StopLost(unittest.TestCase):
    def test_faults__stop_lost_in_a_blackout_deadman_stops_the_arm_stop_delivered_after(self):
        if os.environ.get(INSIDE) != "1":
            r = subprocess.run([NETNS, "-n", "stoplost", "--", sys.executable, __file__],
                               env=dict(H.env(), **{INSIDE: "1"}), capture_output=True,
                               text=True, timeout=300)
            print(r.stdout + r.stderr)
            self.assertEqual(r.returncode, 0, (r.stdout + r.stderr)[-4000:])
            return
        self.inside()

    def inside(self):
        nft("add", "table", "ip", "blk")
        nft("add", "chain", "ip", "blk", "in", "{ type filter hook input priority 0; }")
        with F.system(self, "stoplost", PORT) as run:
            bus, url = run.bus, run.url
            F.start_task(self, run.d, run.sup, url, bus, min_mmps=20.0)
            cm = stop_sender(url)
            a = bus.last_arm()
            gap0 = F.touch_error(bus.truth)
            t_cut = time.time()
            nft("add", "rule", "ip", "blk", "in", "meta", "l4proto", "udp", "drop")
            sent = {}
            stop = threading.Thread(target=send_stop, args=(cm, sent))
            stop.start()
            time.sleep(BLACKOUT_S)
            t_open = time.time()          # nothing arrives between this and the flush
            nft("flush", "chain", "ip", "blk", "in")
            t_back = time.time()
            stop.join(15)
            self.assertIn("ack", sent, sent.get("error"))
            print(f"MEASURED stop_lost.stop_copies {sent['copies']} (the first at "
                  f"{sent['t0'] - t_cut:.3f} s into the blackout), acknowledged "
                  f"{sent['t_ack'] - t_back:.2f} s after it")
            self.assertGreater(sent["copies"], 3, "copies lost in the blackout")
            self.assertLess(sent["t0"], t_cut + 0.5)
            # the arm at the link's return: the first ARM_STATE through it (100 Hz, so within
            # 10 ms; the daemon's first twist needs a rendered, tracked frame first)
            first = H.wait_for(lambda: next((m for (rx, m) in list(bus.arm) if rx > t_open),
                                            None), 5, "ARM_STATE after the blackout")
            v = F.speed(a)
            went = math.dist(a.tool_p_mm, first.tool_p_mm)
            print(f"MEASURED stop_lost.travel_after_cut_mm {went:.1f} (at {v:.1f} mm/s; "
                  f"{v * STOP_BOUND_S:.1f} mm in {STOP_BOUND_S} s; {gap0:.1f} mm from the "
                  f"target)")
            # the bound is short of the target: an arm that kept going would pass it
            self.assertGreater(gap0, v * STOP_BOUND_S + 10.0, "the target too near to tell")
            # at rest, unless it already took a twist sent after the return (the daemon
            # resuming from its hold before the STOP arrived: bounded below by the drift)
            u = first.last_twist_utime / 1e6
            print(f"MEASURED stop_lost.speed_at_return_mmps {F.speed(first):.1f} (its last "
                  f"twist {u - t_open:+.3f} s from the return)")
            self.assertTrue(F.at_rest(first) or u >= t_open - 0.05,
                            f"moving after the blackout: {F.speed(first):.1f} mm/s on a twist "
                            f"from {u - t_cut:.3f} s after the cut")
            self.assertLessEqual(went, v * STOP_BOUND_S)
            # the last twist it took: one from before the cut, or one sent after the link's
            # return (the daemon's zero), never one from inside the blackout
            u = first.last_twist_utime / 1e6
            self.assertFalse(t_cut + 0.1 < u < t_back - 0.05,
                             f"a twist computed {u - t_cut:.3f} s into the blackout was taken")

            def idle():
                st = bus.status[-1] if bus.status else None
                return st if st and st.utime / 1e6 > t_back and \
                    st.state == F.status_t.STATE_IDLE else None
            H.wait_for(idle, 5, "the daemon IDLE (the STOP applied)")
            time.sleep(1.0)
            # between the link's return and the STOP's arrival (< 10 ms: a copy every 10 ms)
            # the daemon may resume from rest (its stale hold): at most a cycle or two of it
            later = [m for (rx, m) in list(bus.arm) if rx > t_back]
            drift = max(math.dist(first.tool_p_mm, m.tool_p_mm) for m in later)
            print(f"MEASURED stop_lost.motion_after_blackout_mm {drift:.2f}")
            self.assertLess(drift, 1.0, "the arm moved after the blackout")
            settled = [m for (rx, m) in list(bus.arm) if rx > sent["t_ack"] + 0.3]
            self.assertTrue(all(F.at_rest(m) for m in settled), "the arm at rest once stopped")
            gap = F.touch_error(bus.truth)
            print(f"MEASURED stop_lost.target_gap_mm {gap:.1f}")
            self.assertGreater(gap, 5.0, "the target was not reached")


if __name__ == "__main__":
    unittest.main(verbosity=2)
