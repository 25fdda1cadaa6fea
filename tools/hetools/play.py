"""tools/handeye play LOG: replay an LCM log onto the bus (Debian's lcm-logplayer).

Runs /usr/bin/lcm-logplayer --lcm-url=URL (never the venv's). Playing a log onto the bus of a
running system would feed it old TWIST, SKILL and SIM_CONTROL messages (and move the arm), so
that needs --channels or --force. Speed 0 ("as fast as possible") loses messages over udpm
(FIELD-NOTES): for deterministic playback into one process use the file:// provider instead
(lcm_create("file:///abs/log?speed=0")).
"""
import argparse
import os
import signal
import subprocess
import sys

from hetools import rundir

PLAYER = "/usr/bin/lcm-logplayer"
LOG_MAGIC = bytes.fromhex("EDA1DA01")


def main(argv):
    ap = argparse.ArgumentParser(prog="tools/handeye play", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("log", help="the LCM log file")
    ap.add_argument("--speed", type=float, default=1.0, help="speed factor (default 1)")
    ap.add_argument("--channels", metavar="REGEX",
                    help="play only channels matching REGEX (anchored: 'HANDEYE_ARM.*', not "
                         "'ARM')")
    ap.add_argument("--lcm-url", help="LCM URL (default: the system's)")
    ap.add_argument("--force", action="store_true",
                    help="play every channel even onto a running system's bus")
    ap.add_argument("-v", "--verbose", action="store_true", help="print every message played")
    a = ap.parse_args(argv)
    if not a.speed > 0 or a.speed > 1000:
        sys.exit("handeye play: --speed must be in (0, 1000]; speed 0 loses messages over udpm "
                 "(use the file:// provider for as-fast-as-possible playback)")
    try:
        with open(a.log, "rb") as f:
            magic = f.read(4)
    except OSError as e:
        sys.exit(f"handeye play: cannot read {a.log}: {e.strerror}")
    if magic != LOG_MAGIC:
        sys.exit(f"handeye play: {a.log} is not an LCM log (no event sync word at its start)")
    if not os.path.exists(PLAYER):
        sys.exit(f"handeye play: {PLAYER} is missing: run 'tools/deps' (package liblcm-bin)")
    url = rundir.lcm_url(a.lcm_url)
    d = rundir.resolve()
    st = rundir.read_status(d)
    if (st and rundir.supervisor_pid(d) and url in (st.get("lcm_url"), st.get("lcm_url_images"))
            and not a.channels and not a.force):
        sys.exit(f"handeye play: a system is running on {url} (supervisor in {d}); replaying "
                 "every channel would drive it: give --channels REGEX, another --lcm-url, or "
                 "--force")
    argv = [PLAYER, f"--lcm-url={url}", f"--speed={a.speed:g}"]
    if a.channels:
        argv.append(f"--regexp={a.channels}")
    if a.verbose:
        argv.append("--verbose")
    argv.append(os.path.abspath(a.log))
    print(f"handeye play: {a.log} onto {url} at speed {a.speed:g}", flush=True)
    p = subprocess.Popen(argv, stdin=subprocess.DEVNULL)
    try:
        rc = p.wait()
    except KeyboardInterrupt:
        p.send_signal(signal.SIGINT)
        rc = p.wait()
    if rc != 0:
        print(f"handeye play: lcm-logplayer exit {rc}", file=sys.stderr)
        return 1
    return 0
