#!/usr/bin/env python3
"""A tiny supervised process for the supervisor's tests (not part of the system).

It joins LCM (--lcm-url or $LCM_DEFAULT_URL), publishes HANDEYE_HEARTBEAT as --name, writes a
line to stdout and one to stderr, and then misbehaves as asked:
  --exit-after S --exit-code N   exit with N after S seconds (a crash when N != 0)
  --heartbeat-for S              stop heartbeating after S seconds, but stay alive (a hang)
  --ignore-term                  ignore SIGTERM (the supervisor must SIGKILL)
  --grandchildren FILE           start two 'sleep 600' grandchildren, one in our process group
                                 and one in a new session (escaping the group); their pids go
                                 to FILE, one a line
"""
import argparse
import os
import signal
import subprocess
import sys
import time

ROOT = os.environ.get("HANDEYE_ROOT") or os.path.abspath(os.path.join(os.path.dirname(__file__),
                                                                        "..", ".."))
BUILD = os.environ.get("HANDEYE_BUILD") or os.path.join(ROOT, "build")
sys.path.insert(0, os.path.join(BUILD, "lcmtypes", "python"))
sys.path.insert(0, os.path.join(ROOT, "tools"))

import lcm                                  # noqa: E402
from handeye import heartbeat_t             # noqa: E402
from hetools import channels                # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--name", required=True)
    ap.add_argument("--lcm-url", default=os.environ.get("LCM_DEFAULT_URL"))
    ap.add_argument("--period", type=float, default=0.2)
    ap.add_argument("--exit-after", type=float)
    ap.add_argument("--exit-code", type=int, default=0)
    ap.add_argument("--heartbeat-for", type=float)
    ap.add_argument("--ignore-term", action="store_true")
    ap.add_argument("--grandchildren")
    ap.add_argument("--no-heartbeat", action="store_true")
    a = ap.parse_args()
    stop = []
    if a.ignore_term:
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
    else:
        signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    print(f"{a.name} pid {os.getpid()} to stdout", flush=True)
    print(f"{a.name} pid {os.getpid()} to stderr", file=sys.stderr, flush=True)
    if a.grandchildren:
        g1 = subprocess.Popen(["sleep", "600"])
        g2 = subprocess.Popen(["sleep", "601"], start_new_session=True)
        with open(a.grandchildren, "w") as f:
            f.write(f"{g1.pid}\n{g2.pid}\n")
    lc = lcm.LCM(a.lcm_url)
    t0 = time.monotonic()
    seq = 0
    while not stop:
        now = time.monotonic() - t0
        if a.exit_after is not None and now >= a.exit_after:
            print(f"{a.name}: exiting with {a.exit_code}", file=sys.stderr, flush=True)
            sys.exit(a.exit_code)
        if not a.no_heartbeat and (a.heartbeat_for is None or now < a.heartbeat_for):
            m = heartbeat_t()
            m.utime = int(time.time() * 1e6)
            m.seq = seq
            m.process = a.name
            m.pid = os.getpid()
            m.health = 0
            m.detail = "fake"
            m.ncounters = 0
            lc.publish(channels.HEARTBEAT, m.encode())
            seq += 1
        time.sleep(a.period)
    print(f"{a.name}: stopping on a signal", file=sys.stderr, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
