#!/usr/bin/env python3
"""record + play round trip through Debian's lcm-logger and lcm-logplayer with the right URL:
a few messages published on one bus are recorded, then replayed onto another bus and received
byte for byte in order. Ports 7784 (record) and 7785 (play)."""
import os
import subprocess
import threading
import time
import unittest

import helpers as H
from hetools import channels

REC, PLAY = 7784, 7785


def heartbeat(i):
    from handeye import heartbeat_t
    m = heartbeat_t()
    m.utime = 1_700_000_000_000_000 + i * 1000
    m.seq = i
    m.process = f"rec-{i}"
    m.pid = 1000 + i
    m.health = i % 3
    m.detail = "x" * i
    m.ncounters = 1
    m.counter_names = ["n"]
    m.counter_values = [i * i]
    return m.encode()


class RecordPlay(unittest.TestCase):
    def test_system__record_then_play_round_trip(self):
        import lcm
        d = H.tmpdir("recplay")
        log = os.path.join(d, "rt.lcmlog")
        rec = subprocess.Popen([H.HANDEYE, "record", "-o", log, "--duration", "4",
                                "--lcm-url", H.url(REC, images=True)],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                               env=H.env())
        lc = lcm.LCM(H.url(REC))
        # lcm-logger has joined the bus once a probe shows up in its file (flushed every 100 ms)
        end = time.monotonic() + 10
        while time.monotonic() < end and not (os.path.exists(log) and os.path.getsize(log)):
            lc.publish("PROBE", b"p")
            time.sleep(0.1)
        self.assertGreater(os.path.getsize(log), 0, "lcm-logger wrote nothing")
        sent = [heartbeat(i) for i in range(8)]
        for i, data in enumerate(sent):
            lc.publish(channels.HEARTBEAT, data)
            lc.publish("OTHER_CHANNEL", bytes([i]) * 10)
            time.sleep(0.05)
        out, _ = rec.communicate(timeout=15)
        self.assertEqual(rec.returncode, 0, out)
        self.assertIn(f"wrote {log}", out)
        # the log holds exactly what was sent, in order
        ev = [(e.channel, e.data) for e in lcm.EventLog(log, "r")]
        hb = [data for ch, data in ev if ch == channels.HEARTBEAT]
        self.assertEqual(hb, sent)
        self.assertEqual([data for ch, data in ev if ch == "OTHER_CHANNEL"],
                         [bytes([i]) * 10 for i in range(8)])
        # replay only the heartbeats onto another bus
        got = []
        rx = lcm.LCM(H.url(PLAY))
        rx.subscribe(".*", lambda ch, data: got.append((ch, data)))
        done = threading.Event()

        def pump():
            while not done.is_set():
                rx.handle_timeout(50)
        t = threading.Thread(target=pump)
        t.start()
        try:
            r = H.handeye("play", log, "--lcm-url", H.url(PLAY), "--speed", "4",
                          "--channels", "HANDEYE_HEART.*", timeout=30)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            end = time.monotonic() + 3
            while time.monotonic() < end and len(got) < len(sent):
                time.sleep(0.05)
        finally:
            done.set()
            t.join()
        self.assertEqual([ch for ch, _ in got], [channels.HEARTBEAT] * len(sent))
        self.assertEqual([data for _, data in got], sent)

    def test_system__play_rejects_bad_input(self):
        d = H.tmpdir("playbad")
        junk = os.path.join(d, "junk.lcmlog")
        with open(junk, "wb") as f:
            f.write(b"not a log at all")
        r = H.handeye("play", junk, "--lcm-url", H.url(PLAY))
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("is not an LCM log", r.stderr)
        r = H.handeye("play", junk, "--speed", "0", "--lcm-url", H.url(PLAY))
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("speed 0 loses messages", r.stderr)
        r = H.handeye("record", "-o", junk, "--duration", "1", "--lcm-url", H.url(REC))
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("exists (--force overwrites)", r.stderr)


if __name__ == "__main__":
    unittest.main(verbosity=2)
