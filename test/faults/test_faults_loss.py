#!/usr/bin/env python3
"""A lossy network: the main job ('tools/handeye demo', the shipped config/system.ini,
corners found in the images, the square task) in a private network namespace whose loopback
drops UDP datagrams at random (nftables: meta l4proto udp numgen random mod N 0 drop, on
input: every LCM channel, images included; a stereo image is ~10 datagrams).

1 in 10: the square completes, every touch station within 1 mm of the truth (SIM_TRUTH, from
the recorded log), every touch move within 8 s ('demo --strict --max-move-s 8': the holds through the
lost frames lengthen the moves), and the arm at rest at the
end. 1 in 3 (about two stereo frames in a hundred arrive whole): the demo completes the same
way, or it stops with a clear fault; either way the arm is at rest at the end and no station
the daemon reached is more than 1 mm off. The commands' copies (sent until acknowledged) are
printed as MEASURED figures."""
import math
import os
import subprocess
import unittest

import fhelpers as F
from fhelpers import H
from hetools import channels, demo

PORT = 7806                  # images on 7807
LOSSY_MOVE_S = 8.0           # a touch move through the holds of a lossy link (3 s without loss)
NETNS = os.path.join(H.ROOT, "test", "lib", "netns.sh")
INSIDE = r'''
set -e
nft add table ip loss
nft add chain ip loss in '{ type filter hook input priority 0; }'
nft add rule ip loss in meta l4proto udp numgen random mod "$1" 0 drop
shift
exec "$@"
'''


def run_demo(out, one_in, *extra, timeout=600):
    """The demo inside a namespace dropping 1 in one_in datagrams. Returns (rc, output)."""
    argv = [NETNS, "-n", f"loss{one_in}", "--", "bash", "-c", INSIDE, "inside", str(one_in),
            H.HANDEYE, "demo", "--port", str(PORT), "--out", out, "--run-dir",
            os.path.join(out, "run")] + list(extra)
    r = subprocess.run(argv, capture_output=True, text=True, env=H.env(), timeout=timeout)
    return r.returncode, r.stdout + r.stderr


def log_events(path, channel):
    log = F.lcm.EventLog(path, "r")
    for e in log:
        if e.channel == channel:
            yield e


def last_arm(path):
    """The last ARM_STATE of the recorded log (decoded), or None."""
    last = None
    for e in log_events(path, channels.ARM_STATE):
        last = e
    return F.arm_state_t.decode(last.data) if last else None


def copies_resent(out):
    """Copies resent by init-tracker (its JSON) and the CLI (its 'N copies' lines)."""
    import json
    p = os.path.join(out, "acquisition.json")
    if not os.path.exists(p):
        return None
    with open(p) as f:
        return json.load(f).get("copies_resent")


class Loss(unittest.TestCase):
    def judge(self, out, text, must_complete):
        import json
        path = os.path.join(out, "summary.json")
        self.assertTrue(os.path.exists(path), text[-3000:])
        with open(path) as f:
            s = json.load(f)
        touch = demo.judged(s["stations"])     # the touch stations
        for st in touch:
            self.assertLessEqual(st["true_error_mm"], F.TRUE_TOL_MM, f"{st} ({text[-2000:]})")
        arm = last_arm(os.path.join(out, "demo.lcmlog"))
        self.assertIsNotNone(arm, "no ARM_STATE in the log")
        self.assertTrue(F.at_rest(arm), f"the arm moves at the end: {F.speed(arm):.2f} mm/s")
        if must_complete:
            self.assertTrue(s["completed"], "\n".join(s["notes"]) + text[-3000:])
            self.assertEqual(len(touch), 6, s["stations"])
        elif not s["completed"]:
            self.assertTrue(any("FAULT" in n or "FAILED" in n or "failed" in n
                                for n in s["notes"]), s["notes"])
        return s, touch

    def test_faults__one_in_ten_datagrams_lost_the_square_completes(self):
        out = H.tmpdir("loss10")
        rc, text = run_demo(out, 10, "--strict", "--max-move-s", str(LOSSY_MOVE_S))
        s, touch = self.judge(out, text, must_complete=True)
        self.assertEqual(rc, 0, text[-3000:])
        print(f"MEASURED loss10.touch_error_mm_max {max(t['true_error_mm'] for t in touch):.3f}")
        print(f"MEASURED loss10.touch_move_s_max {max(t['move_time_s'] for t in touch):.2f}")
        print(f"MEASURED loss10.wall_time_s {s['wall_time_s']}")
        print(f"MEASURED loss10.acquisition_copies_resent {copies_resent(out)}")
        print(f"MEASURED loss10.acquisition_s {s['acquisition']['seconds']}")

    def test_faults__one_in_three_datagrams_lost_completes_or_stops_at_rest(self):
        out = H.tmpdir("loss3")
        rc, text = run_demo(out, 3, "--init-timeout", "40")
        s, touch = self.judge(out, text, must_complete=False)
        print(f"MEASURED loss3.completed {s['completed']}")
        print(f"MEASURED loss3.stations {len(s['stations'])}")
        print(f"MEASURED loss3.notes {s['notes'][:2]}")
        print(f"MEASURED loss3.acquisition_copies_resent {copies_resent(out)}")


if __name__ == "__main__":
    unittest.main(verbosity=2)
