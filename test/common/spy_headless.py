#!/usr/bin/env python3
"""lcm-spy headless: starts 'tools/handeye spy --probe' under a private Xvfb on a test-private
udpm URL, publishes one valid message of every top-level type on its channel (repeated every
0.3 s, since multicast to a JVM that is still starting is lossy), and asserts that lcm-spy
printed 'Found N LCM types' with N = the number of .lcm files and that lcm-spy's own subscriber
decoded a message on every channel, each with the right type. Bounded (~30 s); stops all it
started. Fails (never skips) when Xvfb, java or the jar is missing."""
import os
import re
import signal
import subprocess
import sys
import time

ROOT = os.environ.get("HANDEYE_ROOT") or os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
BUILD = os.environ.get("HANDEYE_BUILD") or os.path.join(ROOT, "build")
sys.path[:0] = [os.path.join(ROOT, "test", "lib"), os.path.join(BUILD, "lcmtypes", "python")]
URL = "udpm://239.255.76.67:7701?ttl=0"
BOUND_S = 30.0

import lcm  # noqa: E402  (the venv's lcm; the test runs with .venv/bin/python)
import he_samples  # noqa: E402
import helpers as H  # noqa: E402


def fail(msg):
    print("spy_headless: FAIL: " + msg, flush=True)
    sys.exit(1)


def start_xvfb():
    """Xvfb on a free display, chosen by Xvfb itself (-displayfd), so parallel tests never clash."""
    r, w = os.pipe()
    try:
        x = subprocess.Popen(["Xvfb", "-displayfd", str(w), "-nolisten", "tcp", "-screen", "0", "1024x768x24"],
                             pass_fds=(w,), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                             start_new_session=True)
    except FileNotFoundError:
        fail("Xvfb is not installed (tools/deps installs xvfb)")
    os.close(w)
    num = b""
    t0 = time.time()
    os.set_blocking(r, False)
    while not num.endswith(b"\n") and time.time() - t0 < 10 and x.poll() is None:
        try:
            num += os.read(r, 16)
        except BlockingIOError:
            time.sleep(0.05)
    os.close(r)
    if not num.strip():
        x.kill()
        fail("Xvfb did not report a display: " + (x.stderr.read().decode(errors="replace")[-500:] if x.stderr else ""))
    return x, ":" + num.decode().strip()


def stop(p):
    if p:
        H.stop_group(p, 5)


def main():
    ntypes = len([f for f in os.listdir(os.path.join(ROOT, "lcmtypes")) if f.endswith(".lcm")])
    msgs = he_samples.samples()
    xvfb, display = start_xvfb()
    spy = None
    try:
        env = dict(os.environ, DISPLAY=display, HANDEYE_ROOT=ROOT, HANDEYE_BUILD=BUILD)
        spy = subprocess.Popen([os.path.join(ROOT, "tools", "handeye"), "spy", "--lcm-url", URL,
                                "--probe", str(BOUND_S - 5), "--expect", str(len(msgs))],
                               env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True)
        lc = lcm.LCM(URL)
        t0 = time.time()
        rounds = 0
        while spy.poll() is None and time.time() - t0 < BOUND_S:
            for ch, m in msgs:
                lc.publish(ch, m.encode())
            rounds += 1
            time.sleep(0.3)
        timed_out = spy.poll() is None
        stop(spy)
        out = spy.stdout.read().decode(errors="replace")
        print(out, end="")
        print(f"spy_headless: published {rounds} rounds of {len(msgs)} messages in {time.time() - t0:.1f} s")
        if timed_out:
            fail(f"lcm-spy probe did not finish within {BOUND_S} s")
        found = re.search(r"^Found (\d+) LCM types", out, re.M)
        if not found:
            fail("lcm-spy did not print 'Found N LCM types'")
        if int(found.group(1)) != ntypes:
            fail(f"lcm-spy found {found.group(1)} LCM types, lcmtypes/ has {ntypes} .lcm files")
        rows = {m.group(1): m.groups() for m in re.finditer(
            r"^SPY-PROBE channel=(\S+) type=(\S+) received=(\d+) errors=(\d+) decoded=(\w+)", out, re.M)}
        for ch, m in msgs:
            if ch not in rows:
                fail(f"lcm-spy never saw channel {ch}")
            _, typ, nrecv, nerr, dec = rows[ch]
            want = "handeye." + type(m).__name__
            if typ != want:
                fail(f"lcm-spy typed {ch} as {typ}, want {want}")
            if dec != "yes" or int(nerr) != 0:
                fail(f"lcm-spy did not decode {ch} cleanly (received {nrecv}, errors {nerr}, decoded {dec})")
        if spy.returncode != 0:
            fail(f"lcm-spy probe exited {spy.returncode}")
        print(f"spy_headless: OK: lcm-spy found {ntypes} LCM types and decoded all {len(msgs)} channels")
    finally:
        stop(spy)
        stop(xvfb)


if __name__ == "__main__":
    main()
