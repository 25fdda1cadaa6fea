"""tools/handeye calibrate: calibrate both cameras by tracking the arm (report section 5).

  1. takes the arm's pose at rest (ARM_STATE) and plans >= 12 well-spread poses about it
     ('handeye-calib-solve --plan': every tool corner inside both NOMINAL images, inside the
     box, <= 15 s of motion at the speed limits);
  2. moves the arm through them (skill_request_t CMD_MOVE through handeyed, so its workspace
     and speed limits apply) and back, recording every HANDEYE_FEATURES frame with the tool
     corners tracked, each paired with the arm pose at its capture time (ARM_STATE,
     interpolated);
  3. solves for both cameras' poses (and with --intrinsics their focal lengths, principal
     points and k1) and the tool points' offsets ('handeye-calib-solve': Levenberg-Marquardt,
     analytic Jacobians, vs_calib.h), prints per camera the reprojection RMS and the
     condition, and writes a cameras file in the format of config/cameras.ini (--out) unless
     the poses leave a parameter unobservable (it says which).

The tracker's tool corners must be placed first ('tools/handeye init-tracker'). In the
simulation --score also prints each camera's error against the cameras the plant really has
(SIM_TRUTH: scoring only; nothing above reads it).
Exit 0 written; 1 refused or failed (the reason on stderr); 2 bad arguments.
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

from hetools import cameras, channels, command, geom, lcmutil, paths, req, rundir

SOLVER = os.path.join(paths.BUILD, "bin", "handeye-calib-solve")


def log(text):
    print(f"calibrate: {text}", flush=True)


# ---- recording -----------------------------------------------------------------------------

class Recorder:
    """Keeps ARM_STATE poses and the FEATURES frames of the tool points (subscribed on lc;
    messages are handled wherever lc is handled)."""

    def __init__(self, lc, prefix, h, points):
        self.h = h
        self.points = set(points)
        self.arm = []               # (utime, p, q, at rest)
        self.frames = []            # (utime, {(name, cam): (u, v)})
        self.on = False
        self.subs = [lc.subscribe(channels.name(channels.ARM_STATE, prefix), self._arm),
                     lc.subscribe(channels.name(channels.FEATURES, prefix), self._features)]
        self.lc = lc

    def close(self):
        for s in self.subs:
            self.lc.unsubscribe(s)

    def _arm(self, ch, data):
        try:
            m = self.h.arm_state_t.decode(data)
        except Exception:
            return
        rest = math.sqrt(sum(v * v for v in m.tool_v_mmps)) < 0.5
        self.arm.append((m.utime, tuple(m.tool_p_mm), tuple(m.tool_q), rest))

    def _features(self, ch, data):
        if not self.on:
            return
        try:
            f = self.h.features_t.decode(data)
        except Exception:
            return
        seen = {}
        for x in f.features:
            if x.name not in self.points:
                continue
            for c in (0, 1):
                if x.status[c] == self.h.feature_t.STATUS_OK:
                    seen[(x.name, c)] = (x.u_px[c], x.v_px[c])
        if seen:
            self.frames.append((f.utime, seen))

    def last_pose(self):
        return self.arm[-1] if self.arm else None

    def pose_at(self, t, max_gap_us=120000):
        """The arm pose (p, q) at time t (us), interpolated between the ARM_STATEs around it
        (None when t is outside them or they are more than max_gap_us apart)."""
        a = self.arm
        lo, hi = 0, len(a) - 1
        if not a or t < a[0][0] or t > a[-1][0]:
            return None
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if a[mid][0] <= t:
                lo = mid
            else:
                hi = mid
        t0, p0, q0, _ = a[lo]
        t1, p1, q1, _ = a[hi]
        if t1 - t0 > max_gap_us:
            return None
        s = 0.0 if t1 == t0 else (t - t0) / (t1 - t0)
        return (tuple(x + s * (y - x) for x, y in zip(p0, p1)), geom.q_slerp(q0, q1, s))


def wait_rest(lc, rec, timeout_s):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        lc.handle_timeout(50)
        last = rec.last_pose()
        if last and last[3]:
            return last
    return None


def move_to(lc, prefix, h, cm, rec, goal_p, goal_q, timeout_s):
    """One CMD_MOVE from where the arm is to (goal_p, goal_q), followed to DONE."""
    now = wait_rest(lc, rec, timeout_s)
    if now is None:
        raise RuntimeError(f"the arm is not at rest within {timeout_s:g} s")
    _, p, q, _ = now
    r = req.request(h, h.skill_request_t.CMD_MOVE)
    r.move_mm = [g - x for g, x in zip(goal_p, p)]
    r.move_rot_rad = list(geom.q_rotvec(geom.q_mul(goal_q, geom.q_conj(q))))
    f = lcmutil.Follower(lc, prefix, r.id, (h.status_t.STATE_DONE,), timeout_s, timeout_s,
                         out=open(os.devnull, "w"))
    req.deliver(cm, r, "calibration move")
    code, msg = f.wait()
    if code != lcmutil.EXIT_OK:
        raise RuntimeError(f"calibration move: {msg}")


# ---- the solver ----------------------------------------------------------------------------

def solver(args, timeout=120):
    try:
        r = subprocess.run([SOLVER] + args, capture_output=True, text=True, timeout=timeout)
    except FileNotFoundError:
        raise RuntimeError(f"{SOLVER} is not built (run 'make')") from None
    return r


def plan(a, start, workdir):
    path = os.path.join(workdir, "plan.json")
    p, q = start
    args = ["--plan", "--start"] + [f"{x:.6f}" for x in p] + [f"{x:.9f}" for x in q] + [
        "--cameras", a.cameras, "--json", path]
    args += ["--points", a.points] if a.points else ["--scene", a.scene]
    r = solver(args)
    if r.returncode != 0:
        raise RuntimeError(f"no calibration plan: {r.stderr.strip()}")
    with open(path) as f:
        return json.load(f)


def write_obs(path, points, rec):
    """The observation file: the tool points, then each frame as a pose with its corners."""
    n = 0
    with open(path, "w") as f:
        f.write("# tools/handeye calibrate: FEATURES frames with the arm pose at capture time\n")
        for name, off in points:
            f.write(f"point {name} {off[0]:.6f} {off[1]:.6f} {off[2]:.6f}\n")
        k = 0
        for t, seen in rec.frames:
            pose = rec.pose_at(t)
            if pose is None:
                continue
            p, q = pose
            f.write(f"pose {k} " + " ".join(f"{x:.6f}" for x in p) + " "
                    + " ".join(f"{x:.12f}" for x in q) + "\n")
            for (name, cam), (u, v) in sorted(seen.items()):
                f.write(f"obs {k} {name} {cam} {u:.4f} {v:.4f}\n")
                n += 1
            k += 1
    return k, n


def truth_file(lc, prefix, h, path, timeout_s):
    """A cameras file whose [true.cameraN] are the plant's real cameras (SIM_TRUTH), for the
    solver's --truth (scoring only). False when no SIM_TRUTH comes."""
    from hetools import init_tracker as it
    t = it.wait_one(lc, channels.name(channels.SIM_TRUTH, prefix), h.sim_truth_t.decode, timeout_s)
    if t is None:
        return False
    with open(path, "w") as f:
        for i in (0, 1):
            intr = {"width": 640, "height": 480, "fx_px": t.cam_fx_px[i], "fy_px": t.cam_fy_px[i],
                    "cx_px": t.cam_cx_px[i], "cy_px": t.cam_cy_px[i], "k1": 0, "k2": 0, "p1": 0,
                    "p2": 0}
            f.write(cameras.section_text(f"true.camera{i}", t.cam_c_mm[i],
                                         geom.quat_matrix(t.cam_q[i]), intr,
                                         "bump_mm = 0, 0, 0\nbump_rot_deg = 0, 0, 0\n"))
    return True


# ---- main ----------------------------------------------------------------------------------

def parse(argv):
    ap = argparse.ArgumentParser(prog="tools/handeye calibrate", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    req.add_bus_args(ap)
    req.add_cameras_arg(ap, "the nominal calibration to start from")
    ap.add_argument("--out", default=os.path.join(paths.BUILD, "calib", "cameras.ini"),
                    help="the calibrated cameras file to write (default build/calib/cameras.ini)")
    ap.add_argument("--intrinsics", action="store_true",
                    help="also solve focal lengths, principal points and k1")
    ap.add_argument("--fix-tool", action="store_true", help="keep the tool points' offsets")
    ap.add_argument("--points", help="the tool points' nominal offsets ('point' lines)")
    ap.add_argument("--scene", default=os.path.join(paths.ROOT, "config", "scene.ini"),
                    help="else the corners of the scene's [object.tool] (default config/scene.ini)")
    ap.add_argument("--apply", action="store_true",
                    help="then send the written calibration to the daemon (CMD_SET_CAMERAS)")
    ap.add_argument("--score", action="store_true",
                    help="print each camera's error against the plant's cameras (SIM_TRUTH)")
    ap.add_argument("--json", metavar="FILE", help="write the solver's report and the timings")
    ap.add_argument("--timeout", type=float, default=10.0, help="seconds per wait")
    return ap.parse_args(argv)


def run(a, lc, h, cm, workdir):
    """Plan, move and record, solve. Returns the report (dict)."""
    rec = Recorder(lc, a.prefix, h, [])
    start = wait_rest(lc, rec, a.timeout)
    if start is None:
        raise RuntimeError(f"no ARM_STATE at rest within {a.timeout:g} s")
    pl = plan(a, (start[1], start[2]), workdir)
    points = [(p["name"], p["offset_mm"]) for p in pl["points"]]
    rec.points = {n for n, _ in points}
    log(f"{len(pl['poses'])} poses planned, {pl.get('time_s', 0):.1f} s of motion")
    t0 = time.monotonic()
    rec.on = True
    for pose in pl["poses"] + [{"p_mm": start[1], "q": start[2]}]:
        move_to(lc, a.prefix, h, cm, rec, pose["p_mm"], pose["q"], a.timeout)
    wait_rest(lc, rec, a.timeout)
    lc.handle_timeout(200)
    rec.on = False
    moved_s = time.monotonic() - t0
    obs = os.path.join(workdir, "calibrate.obs")
    nposes, nobs = write_obs(obs, points, rec)
    log(f"arm moved for {moved_s:.1f} s: {len(rec.frames)} frames, {nposes} poses, {nobs} "
        f"tracked corner views")
    rep_path = os.path.join(workdir, "report.json")
    args = [obs, "--cameras", a.cameras, "--out", a.out, "--json", rep_path]
    args += ["--intrinsics"] if a.intrinsics else []
    args += ["--fix-tool"] if a.fix_tool else []
    if a.score and truth_file(lc, a.prefix, h, os.path.join(workdir, "truth.ini"), a.timeout):
        args += ["--truth", os.path.join(workdir, "truth.ini")]
    t1 = time.monotonic()
    r = solver(args)
    sys.stdout.write(r.stdout)
    rep = {}
    if os.path.exists(rep_path):
        with open(rep_path) as f:
            rep = json.load(f)
    rep.update({"exit": r.returncode, "stderr": r.stderr.strip(), "motion_s": round(moved_s, 2),
                "solve_wall_s": round(time.monotonic() - t1, 3), "frames": len(rec.frames),
                "poses": nposes, "observations": nobs, "planned_poses": len(pl["poses"])})
    return rep


def main(argv):
    a = parse(argv)
    a.lcm_url = rundir.lcm_url(a.lcm_url)
    a.prefix = a.prefix if a.prefix is not None else rundir.channel_prefix()
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    h = lcmutil.types()
    lc = lcmutil.connect(a.lcm_url)
    cm = command.Commander(lc, a.prefix, name="handeye-calibrate")
    t0 = time.monotonic()
    try:
        with tempfile.TemporaryDirectory(prefix="handeye-calibrate-") as d:
            rep = run(a, lc, h, cm, d)
    except (RuntimeError, command.CommandError) as e:
        print(f"calibrate: {e}", file=sys.stderr)
        return 1
    rep["seconds"] = round(time.monotonic() - t0, 2)
    if a.json:
        rundir.write_json(a.json, rep)
    if rep["exit"] != 0:
        print(f"calibrate: not written: {rep['stderr']}", file=sys.stderr)
        return 1
    log(f"wrote {a.out} in {rep['seconds']:.1f} s (motion {rep['motion_s']:.1f} s)")
    if a.apply:
        try:
            cameras.set_daemon_cameras(cm, h, a.out)
        except command.CommandError as e:
            print(f"calibrate: written, but not applied: {e}", file=sys.stderr)
            return 1
        log("the daemon uses it")
    return 0
