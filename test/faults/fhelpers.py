"""Shared by the fault tests (test/faults/): the real system under the supervisor on a
test-private port, a background LCM listener that keeps ARM_STATE / SIM_TRUTH / STATUS /
FEATURES with their times, and the true error of a station from SIM_TRUTH.

Ports 7800-7819 (each test its own), udpm ttl=0."""
import contextlib
import math
import os
import signal
import subprocess
import sys
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "lib"))
import helpers as H  # noqa: E402  (paths, env, up, status, wait_for, ...)

from hetools import channels, paths  # noqa: E402

paths.use_types()
import lcm  # noqa: E402
from handeye import (arm_state_t, features_t, feature_t, sim_truth_t,  # noqa: E402
                     status_t, twist_t)

# the report's target: the TRUE corner distance (SIM_TRUTH) at a touch station, mm
TRUE_TOL_MM = 1.0

# at rest: tool speed below this, every joint rate below that
REST_V_MMPS = 0.5
REST_QD_RADPS = 1e-3


SYSTEM_INI = os.path.join(H.ROOT, "config", "system.ini")


def up_args(port, ttl=0):
    """'tools/handeye up' arguments for the shipped system (config/system.ini: its processes,
    their arguments and staleness bounds, the images on a port of their own = port + 1) on the
    test's port, with the test's supervisor policy (short backoff, 0.5 s foreign check)."""
    a = ["--config", SYSTEM_INI, "--port", str(port), "--headless"]
    for k, v in (("foreign_check_s", 0.5), ("backoff_initial_s", 0.3), ("stop_grace_s", 2),
                 ("ready_timeout_s", 15), ("status_period_s", 1)):
        a += ["--set", f"supervisor.{k}={v}"]
    if ttl:
        a += ["--set", f"lcm.ttl={ttl}"]
    return a


def up(run_dir, port, *extra, ttl=0):
    """The shipped system under 'tools/handeye up --headless' (see up_args)."""
    argv = [H.HANDEYE, "up", "--run-dir", run_dir] + up_args(port, ttl) + list(extra)
    out = open(os.path.join(run_dir, "up.out"), "w")
    p = subprocess.Popen(argv, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                         env=H.env(), start_new_session=True)
    out.close()
    return p


class Bus:
    """A background thread handling one LCM instance; keeps what the tests look at."""

    def __init__(self, url):
        self.lc = lcm.LCM(url)
        self.lock = threading.Lock()
        self.arm = []          # (receive wall time s, arm_state_t)
        self.truth = None
        self.status = []       # status_t
        self.features = None   # last features_t
        self.nfeatures_msgs = 0
        self.feature_times = []   # (receive wall time s, image capture utime) of each FEATURES
        self.feature_msgs = []    # (receive wall time s, features_t), the last 2000
        self.twists = []          # (receive wall time s, twist_t)
        self.lc.subscribe(channels.ARM_STATE, self._arm)
        self.lc.subscribe(channels.SIM_TRUTH, self._truth)
        self.lc.subscribe(channels.STATUS, self._status)
        self.lc.subscribe(channels.FEATURES, self._features)
        self.lc.subscribe(channels.TWIST, self._twist)
        self.run = True
        self.t = threading.Thread(target=self._loop, daemon=True)
        self.t.start()

    def _loop(self):
        while self.run:
            self.lc.handle_timeout(50)

    def close(self):
        self.run = False
        self.t.join(2)

    def _arm(self, ch, data):
        m = arm_state_t.decode(data)
        with self.lock:
            self.arm.append((time.time(), m))

    def _truth(self, ch, data):
        self.truth = sim_truth_t.decode(data)

    def _status(self, ch, data):
        m = status_t.decode(data)
        with self.lock:
            self.status.append(m)
            if len(self.status) > 2000:
                del self.status[:1000]

    def _features(self, ch, data):
        self.features = features_t.decode(data)
        self.nfeatures_msgs += 1
        with self.lock:
            self.feature_times.append((time.time(), self.features.utime))
            self.feature_msgs.append((time.time(), self.features))
            if len(self.feature_times) > 2000:
                del self.feature_times[:1000]
            if len(self.feature_msgs) > 2000:
                del self.feature_msgs[:1000]

    def _twist(self, ch, data):
        m = twist_t.decode(data)
        with self.lock:
            self.twists.append((time.time(), m))
            if len(self.twists) > 2000:
                del self.twists[:1000]

    def stop_timeline(self, t_kill):
        """What happened around a kill at t_kill (wall s), each time in ms from the kill:
        the capture and the arrival of the last FEATURES before it, the daemon's first zero
        twist after it (computed, received), the first DEADMAN ARM_STATE. A line for the log:
        when a stop is slow, it says which link of the chain was."""
        with self.lock:
            feats = [f for f in self.feature_times if f[0] <= t_kill]
            tw = [(rx, m) for (rx, m) in self.twists if m.utime / 1e6 >= t_kill
                  and not any(m.v_mmps) and not any(m.w_radps)]
            arm = [m for (_, m) in self.arm if m.utime / 1e6 >= t_kill]
        dm = [m for m in arm if m.state == arm_state_t.STATE_DEADMAN]

        def ms(t):
            return "-" if t is None else f"{(t - t_kill) * 1e3:.0f}"
        cap = feats[-1][1] / 1e6 if feats else None
        arr = feats[-1][0] if feats else None
        zc = tw[0][1].utime / 1e6 if tw else None
        zr = tw[0][0] if tw else None
        d = dm[0].utime / 1e6 if dm else None
        stops = [t for t in (zc, d) if t is not None]   # the daemon's zero twist, the dead-man
        t_stop = min(stops) if stops else None
        after = [m for m in arm if t_stop is not None and m.utime / 1e6 >= t_stop - 0.06]
        trace = " ".join(f"{ms(m.utime / 1e6)}:{speed(m):.2f}/{max(abs(q) for q in m.qd_radps):.4f}"
                         for m in after[:6])
        return (f"last frame captured {ms(cap)} ms, received {ms(arr)} ms; zero twist computed "
                f"{ms(zc)} ms, received {ms(zr)} ms; first DEADMAN state {ms(d)} ms; "
                f"ARM_STATE ms:mm/s/max rad/s {trace}")

    def publish(self, ch, msg):
        self.lc.publish(ch, msg.encode())

    def arm_since(self, t):
        with self.lock:
            return [m for (_, m) in self.arm if m.utime / 1e6 >= t]

    def features_log(self):
        """[(receive wall time s, features_t)] of the last FEATURES messages."""
        with self.lock:
            return list(self.feature_msgs)

    def arm_before(self, t):
        """The ARM_STATE messages received before wall time t."""
        with self.lock:
            return [m for (rx, m) in self.arm if rx < t]

    def last_arm(self):
        with self.lock:
            return self.arm[-1][1] if self.arm else None

    def all_tracked(self, frames=5):
        """Waits until `frames` FEATURES messages in a row have nothing LOST."""
        run, seen = 0, self.nfeatures_msgs
        end = time.monotonic() + 15
        while time.monotonic() < end and run < frames:
            if self.nfeatures_msgs != seen:
                seen = self.nfeatures_msgs
                f = self.features
                lost = [x.name for x in f.features
                        if any(s == feature_t.STATUS_LOST for s in x.status)]
                run = run + 1 if f.nfeatures and not lost else 0
            time.sleep(0.01)
        return run >= frames


_SLEEPER = r"""
import os, sys, time
try:
    os.nice(-5)
except OSError:
    pass


def run_delay_s():
    try:
        with open("/proc/self/schedstat") as f:
            return int(f.read().split()[1]) / 1e9
    except (OSError, IndexError, ValueError):
        return 0.0


parent = os.getppid()
while os.getppid() == parent:          # ends with the test, whatever happens to it
    t0, q0 = time.time(), run_delay_s()
    time.sleep(0.005)
    stall = time.time() - t0 - 0.005 - (run_delay_s() - q0)
    if stall >= MIN_S:
        print(f"{t0:.4f} {stall:.4f}", flush=True)
"""

# The freeze rule of the processes' loop (he/loop.h): a stall is a wait that ends later than
# asked, less the time spent runnable on a run queue (/proc/self/schedstat), so CPU contention
# is never a freeze; a stall of at least HE_LOOP_FREEZE_MIN_US is a freeze, credited at most
# HE_LOOP_FREEZE_CAP_US. The processes' own HEARTBEAT counters (`frozen_ms`) follow that rule
# but count whole runs, not the span a stop time is judged in, so the fault tests use this
# sleeper with the same rule, and cap the credit within one judged span at FREEZE_TOTAL_CAP_S.
FREEZE_MIN_S = 0.040
FREEZE_CAP_S = 0.250
FREEZE_TOTAL_CAP_S = 0.5


class FreezeWatch:
    """A separate sleeper process (5 ms sleeps) that reports the host's freezes: its wake-ups
    later than asked by at least FREEZE_MIN_S beyond its own time on a run queue. A virtual
    machine can stall every process at the same moment; the simulated arm does not move while
    that lasts (plant_sim resumes from the present), so a stop time is judged less the frozen
    time within it: each freeze credited at most FREEZE_CAP_S, all of them together at most
    FREEZE_TOTAL_CAP_S."""

    def __init__(self):
        code = _SLEEPER.replace("MIN_S", repr(FREEZE_MIN_S))
        self.p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                                  text=True)
        self.freezes = None

    def stop(self):
        """Ends the sleeper; returns [(wall start s, stall s)], the stalls uncapped."""
        if self.freezes is None:
            self.p.terminate()
            out, _ = self.p.communicate(timeout=5)
            self.freezes = [tuple(float(x) for x in ln.split()) for ln in out.splitlines()
                            if len(ln.split()) == 2]
        return self.freezes

    def frozen_within(self, t0, t1):
        """The freeze credit of [t0, t1] (wall clock) in s: the capped freezes' overlap with
        it, at most FREEZE_TOTAL_CAP_S."""
        return frozen_credit(self.stop(), t0, t1)


def frozen_credit(freezes, t0, t1):
    """The credit of freezes [(wall start s, stall s)] within [t0, t1]: each stall capped at
    FREEZE_CAP_S, then its overlap with the span; the sum capped at FREEZE_TOTAL_CAP_S."""
    total = 0.0
    for ts, d in freezes:
        d = min(d, FREEZE_CAP_S)
        total += max(0.0, min(t1, ts + d) - max(t0, ts))
    return min(total, FREEZE_TOTAL_CAP_S)


def speed(m):
    return math.sqrt(sum(v * v for v in m.tool_v_mmps))


def at_rest(m):
    return speed(m) < REST_V_MMPS and all(abs(q) < REST_QD_RADPS for q in m.qd_radps)


def rest_time(msgs, t0):
    """Seconds from t0 (wall, s) to the first ARM_STATE after which the arm stays at rest in
    every message of msgs (which must extend past it); None if it never does."""
    last_moving = None
    for m in msgs:
        if not at_rest(m):
            last_moving = m
    after = [m for m in msgs if last_moving is None or m.utime > last_moving.utime]
    if not after:
        return None
    return after[0].utime / 1e6 - t0


def touch_error(truth, tool="tool.bl", target="target.tr"):
    pts = dict(zip(truth.point_names, (tuple(p) for p in truth.points_mm)))
    return math.dist(pts[tool], pts[target])


def pid_of(run_dir, name):
    st = H.status(run_dir)
    p = H.proc(st, name)
    return p["pid"] if p["state"] == "READY" else None


def wait_ready(run_dir, sup, timeout=40):
    def ready():
        if sup.poll() is not None:
            raise AssertionError(f"supervisor exited {sup.returncode}: "
                                 + tail(os.path.join(run_dir, "up.out")))
        st = H.status(run_dir)
        return st and all(p["state"] == "READY" for p in st["processes"] if p["enabled"])
    H.wait_for(ready, timeout, "every process READY")


def images_url(url):
    """The images' URL of a bus URL of the shipped system (images on the next port)."""
    import re
    m = re.match(r"(udpm://[0-9.]+):(\d+)\?(.*)", url)
    base, port, q = m.group(1), int(m.group(2)), m.group(3)
    if "recv_buf_size" not in q:
        q += "&recv_buf_size=4194304"
    return f"{base}:{port + 1}?{q}"


def init_tracker(url):
    """The corners found in the images (init-tracker: a jog through the daemon, the
    acquisition, the commands) on the shipped system of bus url."""
    r = H.handeye("init-tracker", "--lcm-url", url, "--images-url", images_url(url),
                  "--timeout", "10", timeout=60)
    if r.returncode != 0:
        raise AssertionError(f"init-tracker exit {r.returncode}: {r.stdout}{r.stderr}")
    return r.stdout.strip()


def position(url, p, s, wait=False, timeout=60, tol_px=None):
    args = ["position", "--lcm-url", url, "--p", p, "--s", s]
    if tol_px is not None:
        args += ["--tol-px", str(tol_px)]
    if wait:
        args += ["--wait", "--wait-timeout", str(timeout)]
    return H.handeye(*args, timeout=timeout + 30)


def start_task(tc, run_dir, sup, url, bus, min_mmps=30.0):
    """The common start of the fault tests: every process READY, the corners placed
    (init-tracker), a position skill moving tool.bl onto target.tr faster than min_mmps."""
    wait_ready(run_dir, sup)
    print(init_tracker(url))
    tc.assertTrue(bus.all_tracked(), "tracker locked on after init-tracker")
    r = position(url, "target.tr", "tool.bl")
    tc.assertEqual(r.returncode, 0, r.stdout + r.stderr)
    H.wait_for(lambda: (bus.last_arm() and speed(bus.last_arm()) > min_mmps), 10,
               f"the arm moving faster than {min_mmps:g} mm/s")


def move_then_sigkill(tc, run_dir, sup, url, bus, name, settle_s=1.5, arm_goes_on=True):
    """start_task, then SIGKILL of process `name`, and settle_s of ARM_STATE collected after
    it. Returns (speed at the kill in mm/s, the killed pid, the kill time in s since the epoch,
    the ARM_STATE messages since the kill)."""
    start_task(tc, run_dir, sup, url, bus)
    v_kill = speed(bus.last_arm())
    pid = pid_of(run_dir, name)
    t_kill = time.time()
    os.kill(pid, signal.SIGKILL)
    time.sleep(settle_s)
    msgs = bus.arm_since(t_kill)
    if arm_goes_on:
        tc.assertGreater(len(msgs), 20, "ARM_STATE kept coming after the kill")
    return v_kill, pid, t_kill, msgs


def assert_rest_within(tc, watch, msgs, t0, bound_s, what):
    """The arm at rest (and staying so in msgs) within bound_s of t0, less the time the whole
    host was frozen in that span (FreezeWatch); prints 'MEASURED <what>_s'. Returns the time to
    rest in s."""
    t_rest = rest_time(msgs, t0)
    print(f"MEASURED {what}_s {t_rest if t_rest is None else round(t_rest, 3)}")
    tc.assertIsNotNone(t_rest, "the arm came to rest")
    frozen = watch.frozen_within(t0, t0 + t_rest)
    print(f"MEASURED {what}.host_frozen_s {frozen:.3f}")
    tc.assertLessEqual(t_rest - frozen, bound_s,
                       f"at rest within {bound_s} s ({t_rest:.3f} s, of which the host was "
                       f"frozen {frozen:.3f} s)")
    return t_rest


def wait_fault_after(bus, t, timeout=10):
    """The STATUS messages in FAULT stamped after wall time t (waits for the first)."""
    def faults():
        fs = [m for m in list(bus.status) if m.utime / 1e6 > t
              and m.state == status_t.STATE_FAULT]
        return fs or None
    return H.wait_for(faults, timeout, "the daemon latched a FAULT")


def wait_restarted(run_dir, name, pid, timeout=20):
    """The supervisor's status entry of process `name` once it runs again (READY, a pid other
    than pid)."""
    def restarted():
        p = H.proc(H.status(run_dir), name)
        return p if (p["state"] == "READY" and p["pid"] != pid) else None
    return H.wait_for(restarted, timeout, f"{name} restarted and READY")


def rerun_converges(tc, url, bus, measured, tol_mm=1.0):
    """The position skill tool.bl onto target.tr, followed to CONVERGED (exit 0), then the TRUE
    corner distance from SIM_TRUTH below tol_mm, printed as 'MEASURED <measured>'."""
    r = position(url, "target.tr", "tool.bl", wait=True, timeout=60)
    tc.assertEqual(r.returncode, 0, r.stdout[-2000:] + r.stderr)
    time.sleep(0.3)
    err = touch_error(bus.truth)
    print(f"MEASURED {measured} {err:.3f}")
    tc.assertLess(err, tol_mm)
    return err


def converged_after(tc, bus, t, timeout, what, tol_mm=1.0, measured=None):
    """Waits for a STATUS CONVERGED stamped after wall time t, then (after 0.5 s) asserts the
    TRUE corner distance tool.bl - target.tr below tol_mm (printed as 'MEASURED <measured>')."""
    def converged():
        ok = [s for s in list(bus.status) if s.utime / 1e6 > t
              and s.state == status_t.STATE_CONVERGED]
        return ok or None
    H.wait_for(converged, timeout, what)
    time.sleep(0.5)
    err = touch_error(bus.truth)
    if measured:
        print(f"MEASURED {measured} {err:.3f}")
    tc.assertLess(err, tol_mm)
    return err


def shut(tc, run_dir, sup, bus=None, watch=None):
    """The end of every fault test: the freeze watch and the bus closed, the supervisor
    stopped, exit 0 (else its output's tail)."""
    if watch:
        watch.stop()
    if bus:
        bus.close()
    code = H.stop(sup)
    tc.assertEqual(code, 0, tail(os.path.join(run_dir, "up.out")))


class Run:
    """One fault test's shipped system (see system()): the run directory d, the bus url, the
    supervisor sup, the listener bus and the freeze watch (or None)."""

    def __init__(self, d, url, sup):
        self.d, self.url, self.sup = d, url, sup
        self.bus = self.watch = None


@contextlib.contextmanager
def system(tc, tag, port, length=0, watch=False):
    """The shipped system under the supervisor on port (images port + 1) in a fresh run
    directory (at least `length` characters deep), with a Bus on it and, with watch, a
    FreezeWatch; yields a Run, and shuts it all down after (shut)."""
    d = H.tmpdir(f"faults-{tag}", length=length)
    r = Run(d, H.url(port, images=True), None)
    r.sup = up(d, port)
    try:
        r.bus = Bus(r.url)
        if watch:
            r.watch = FreezeWatch()
        yield r
    finally:
        shut(tc, d, r.sup, r.bus, r.watch)


def kill_and_reap(sup, run_dir):
    """Stops the supervisor (SIGTERM, then SIGKILL of its group on a hang); returns its code."""
    try:
        return H.stop(sup, timeout=30)
    except AssertionError:
        return None


def signal_name(sig):
    return signal.Signals(sig).name


def tail(path, n=3000):
    try:
        with open(path) as f:
            return f.read()[-n:]
    except OSError as e:
        return str(e)
