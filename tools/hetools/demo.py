"""tools/handeye demo: the main job (make demo) — the simulated system under the supervisor.

 1. starts config/system.ini under 'tools/handeye up --headless' (run dir build/run/demo-<time>)
    and waits until every required process is READY (first HEARTBEAT);
 2. records the bus with lcm-logger to build/demo/demo.lcmlog;
 3. reports the cameras the plant really has (its SIM_TRUTH) against the daemon's calibration
    (--cameras);
 4. finds the tracker's corners in the images ('tools/handeye init-tracker': a jog of the arm
    tells the tool from the target; --from-truth places them from SIM_TRUTH instead) and
    waits until they are tracked; the placement is scored against SIM_TRUTH;
 5. runs the task (default config/tasks/square.task) as 'tools/handeye run' does, and prints at
    every station the TRUE positioning error from SIM_TRUTH (see SQUARE_STATIONS: e.g. at
    touch_right the distance from the true tool.bl to the true target.tr) and the time of the
    move; --bump moves camera 1 by 30 mm and rotates it 3 deg (about world z) when half the
    stations are done (--bump-mm DX DY DZ and --bump-rot-deg RX RY RZ, in the world frame about
    the camera centre, set the move instead, and imply --bump); when there is no task file, or
    the daemon does not answer, the bus is only recorded for --duration s;
 6. plots the log (tools/handeye plot) into build/demo/plots/;
 7. stops everything ('tools/handeye down') and checks that no process is left;
 8. writes build/demo/summary.json:
      {"completed": bool, "camera_offset": {"translation_mm", "rotation_deg"},
       "acquisition": {"source", "seconds", "max_corner_error_px", "corners"},
       "stations": [{"name", "true_error_mm", "move_time_s", "converged_s", "overshoot_mm",
                     "measured"}...],
       "latency_ms": {"p50", "p95", "p99", "split": {"capture_to_features", "tracking",
                      "features_to_twist", "capture_to_twist"}},
       "host_stalls": {"count", "worst_ms", "by_process"}, "rates": {...}, ...,
       "final": {"lateral_error_mm", "angle_error_deg", "inserted", ...}, "disk": {...}}
    (a task's end state: "final" and "disk" for a scene with a slot, hetools.score_disk;
    "final" for a scene with a screw, hetools.score_screw)
    and, on a scene of blocks ([scene] file with [block.NAME], e.g. a task's 'scene' line):
      "blocks": [{"name", "placement_error_mm", "placement_error_deg", "seconds", "on"}...],
      "tower_standing": bool, "tower_settled_s"
    from SIM_TRUTH 5 s after the last release (hetools.score_tower says how).
    "completed" is true only when STATUS said DONE for the task's request id. latency_ms p50,
    p95, p99 are STATUS.latency_ms (capture -> TWIST as the daemon measures it); the split and
    host_stalls come from the log of the task's span (hetools.timing says how).
    overshoot_mm: how far the tool went past where the station's move ended, along the move
    (ARM_STATE tool positions from the step's start to CONVERGED; hetools.timing.overshoot_mm).
    "calibration_online": the daemon's online calibration (its CALIBRATION against the plant's
    true cameras; hetools.score_online says what): {"enabled", "updates", "rollbacks",
    "cameras": [{"final_translation_error_mm", "final_rotation_error_deg", ...}], "trace"}.
    --no-adapt runs the daemon with the online calibration off (--set online.enabled=false).

SIM_TRUTH is used only to score: nothing in the control path reads it.
Exit 0 when the system came up, was recorded and went down cleanly and the task either
completed or could not be attempted; 1 otherwise. --strict (make demo) also fails when the
task did not complete, a touch station is more than 1 mm off, or a touch move took more than
3 s.
"""
import argparse
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time

from hetools import (cameras, channels, command, corner, geom, ini, lcmutil, paths, plot, record,
                     req, rundir, score_disk, score_online, score_screw, score_tower, sysconfig,
                     timing)

TOLERANCE_MM = 1.0      # report §5.2: corners touch within 1 mm at every station
MOVE_TIME_S = 3.0       # report §5.2: each point-to-point move in <= 3 s
BUMP_DP_MM = (0.0, 30.0, 0.0)
BUMP_ROT_DEG = (0.0, 0.0, 3.0)


def log(text):
    print(f"demo: {text}", flush=True)


# ---- camera offsets of config/cameras.ini ------------------------------------------------

def _vec(sec, key, default=None):
    if key not in sec.items:
        if default is None:
            raise sysconfig.ConfigError(f"{sec.path}:{sec.line}: [{sec.name}] {key}: missing")
        return default
    try:
        v = [float(x) for x in str(sec.items[key]).replace(",", " ").split()]
    except ValueError:
        raise sec.error(key, "not a list of numbers") from None
    if len(v) != 3:
        raise sec.error(key, "needs 3 numbers")
    return v


def nominal_rotations(path):
    """{camera index: (c, R)} of the [nominal.cameraN] sections of a cameras file (what the
    daemon believes)."""
    from hetools import ini
    secs = ini.load(path)
    out = {}
    for i in (0, 1):
        n = secs.get(f"nominal.camera{i}")
        if n is not None:
            out[i] = (_vec(n, "c_mm"), geom.look_at(_vec(n, "c_mm"), _vec(n, "look_at_mm"),
                                                    _vec(n, "up")))
    return out


def camera_offsets(truth, cameras_path):
    """Per camera: (translation_mm, rotation_deg) of the camera the plant really has (its
    SIM_TRUTH) from the daemon's nominal calibration (cameras_path)."""
    import numpy as np
    nom = nominal_rotations(cameras_path)
    out = []
    for i in (0, 1):
        if i not in nom:
            continue
        cn, Rn = nom[i]
        Rt = geom.quat_matrix(truth.cam_q[i])
        dt = float(np.linalg.norm(np.asarray(truth.cam_c_mm[i]) - np.asarray(cn)))
        out.append((dt, geom.rotation_angle_deg(Rt, Rn)))
    return out


percentile = timing.percentile


# ---- the system --------------------------------------------------------------------------

class System:
    """The supervisor as a child process ('tools/handeye up --headless')."""

    def __init__(self, cfg_path, port, out_dir, run_dir=None, overrides=()):
        stamp = time.strftime("%Y%m%d-%H%M%S")
        self.run_dir = run_dir or os.path.join(rundir.RUN_ROOT, f"demo-{stamp}")
        self.out_path = os.path.join(out_dir, "supervisor.out")
        argv = [sys.executable, "-m", "hetools", "up", "--headless", "--run-dir", self.run_dir,
                "--config", cfg_path]
        if port:
            argv += ["--port", str(port)]
        for o in overrides:
            argv += ["--set", o]
        self.out = open(self.out_path, "w")
        env = dict(os.environ, PYTHONPATH=os.path.join(paths.ROOT, "tools"))
        self.p = subprocess.Popen(argv, stdout=self.out, stderr=subprocess.STDOUT,
                                  stdin=subprocess.DEVNULL, env=env)
        self.pids = {}

    def status(self):
        return rundir.read_status(self.run_dir)

    def wait_ready(self, timeout):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self.p.poll() is not None:
                return False, f"the supervisor exited ({self.p.returncode}); see {self.out_path}"
            st = self.status()
            if st:
                procs = [p for p in st["processes"] if p["enabled"]]
                for p in procs:
                    if p["pid"]:
                        self.pids.setdefault(p["name"], set()).add(p["pid"])
                if procs and all(p["state"] == "READY" for p in procs if p["required"]):
                    return True, ", ".join(f"{p['name']} pid {p['pid']}" for p in procs)
            time.sleep(0.1)
        return False, f"not all required processes READY within {timeout:g} s"

    def stop(self, timeout=30.0):
        """'tools/handeye down': SIGTERM to the supervisor, wait. Returns (exit code, leftover
        pids)."""
        st = self.status() or {}
        for p in st.get("processes", []):
            if p["pid"]:
                self.pids.setdefault(p["name"], set()).add(p["pid"])
        if self.p.poll() is None:
            self.p.send_signal(signal.SIGTERM)
            try:
                self.p.wait(timeout)
            except subprocess.TimeoutExpired:
                self.p.kill()
                self.p.wait()
        self.out.close()
        left = []
        for name, pids in self.pids.items():
            for pid in pids:
                for check in (lambda: os.kill(pid, 0), lambda: os.killpg(pid, 0)):
                    try:
                        check()
                        left.append(f"{name} pid {pid}")
                        break
                    except ProcessLookupError:
                        pass
                    except PermissionError:
                        left.append(f"{name} pid {pid}")
                        break
        return self.p.returncode, left


# ---- the task ----------------------------------------------------------------------------

# What "the true error" means at each station of config/tasks/square.task (the daemon's
# docs/daemon.md): the tool corner, the target corner, and how far above that target corner the
# tool corner is to be, in disk lengths (the task's 'up' = half a disk length, |p| = the
# target's width tl -> tr, along the target's up direction bl -> tl). A step name not listed
# here (another task) is measured as the distance between the closest tool and target corners.
SQUARE_STATIONS = {
    "touch_right": ("tool.bl", "target.tr", 0.0),
    "above_right": ("tool.bl", "target.tr", 0.5),
    "above_left": ("tool.br", "target.tl", 0.5),
    "touch_left": ("tool.br", "target.tl", 0.0),
}


def truth_rig(truth):
    """The true cameras SIM_TRUTH carries [(R, c, fx, fy, cx, cy)], or None when it carries none
    (zero quaternions)."""
    if truth is None or any(abs(sum(x * x for x in truth.cam_q[i]) - 1.0) > 1e-6 for i in (0, 1)):
        return None
    return corner.true_rig(truth)


def station_error(points, step_name, rig=None):
    """(true error in mm or None, what was measured) for a station, from SIM_TRUTH points. An
    'above' station's goal is defined in the images (Figure 6: target.sp at d1 = -up, d2 = 1 at
    target.tr or 0 at target.tl): with the true cameras (rig) it is built in their images and
    triangulated (the two images' setpoints are one 3-D point only up to the construction's
    stereo residual, about a pixel); without them it is approximated in 3-D along the target's
    up edge, millimetres off, and says so."""
    import numpy as np
    key = step_name[5:] if step_name.startswith("back_") else step_name
    if key in SQUARE_STATIONS:
        tool, target, up = SQUARE_STATIONS[key]
        need = [tool, target, "target.tl", "target.tr", "target.bl"]
        if all(n in points for n in need):
            tl, tr, bl = (np.asarray(points[n]) for n in ("target.tl", "target.tr", "target.bl"))
            what = f"{tool} to {target}"
            if not up:
                goal = np.asarray(points[target])
            else:
                d2 = 1.0 if target == "target.tr" else 0.0
                goal = corner.true_setpoint(tl, tr, (-up, d2), rig) if rig else None
                if goal is not None:
                    what = f"{tool} to target.sp (d1 {-up:g}, d2 {d2:g}) in the true images"
                else:
                    up_hat = (tl - bl) / np.linalg.norm(tl - bl)
                    goal = np.asarray(points[target]) + up * np.linalg.norm(tr - tl) * up_hat
                    what += f" + {up:g} disk length up (approximate)"
            return float(np.linalg.norm(np.asarray(points[tool]) - goal)), what
    d = plot.closest_corners(points)
    return d, "closest tool and target corners"


def task_dwells(text):
    """{step name: dwell s} of a task text (docs/daemon.md: keys before the first step are
    defaults; `let` variables). A step without a dwell in the text gets 0: its move time is
    then the time to CONVERGED, never shorter than the truth."""
    vars_, default, out, step = {}, 0.0, {}, None

    def num(w):
        neg = w.startswith("-")
        w = w[1:] if neg else w
        v = vars_.get(w[1:]) if w.startswith("$") else float(w)
        return -v if neg else v
    for line in text.splitlines():
        words = line.split("#", 1)[0].replace("=", " ").split()
        try:
            if len(words) >= 3 and words[0] == "let":
                vars_[words[1]] = num(words[2])
            elif len(words) >= 2 and words[0] == "step":
                step = words[1]
                out[step] = default
            elif len(words) >= 2 and words[0] == "dwell":
                if step is None:
                    default = num(words[1])
                else:
                    out[step] = num(words[1])
        except (TypeError, ValueError):
            continue
    return out


class TaskRun:
    """Runs the task file on the daemon and measures every station on SIM_TRUTH.

    A station is one visit of a task step (steps repeat with 'repeat'): it is measured when
    STATUS first says CONVERGED in that visit, or, if the daemon moves on without saying so,
    when the step changes. The move time is the time from the step's start until the tool
    arrived: CONVERGED minus the step's dwell (the daemon says CONVERGED once the error has
    stayed within tolerance for the dwell); `converged_s` is the time to CONVERGED;
    `overshoot_mm` how far the tool (ARM_STATE) went past where it was at CONVERGED, along the
    move from where it was at the step's start."""

    def __init__(self, lc, prefix, text, timeout_s, ack_timeout_s, bump, bump_camera,
                 bump_move=(BUMP_DP_MM, BUMP_ROT_DEG)):
        self.h = lcmutil.types()
        self.lc, self.prefix = lc, prefix
        self.text = text
        self.dwell = task_dwells(text)
        self.timeout_s, self.ack_timeout_s = timeout_s, ack_timeout_s
        self.bump, self.bump_camera, self.bump_move = bump, bump_camera, bump_move
        self.truth = None
        self.stations = []
        self.visit = None          # [step, step name, start time, measured?]
        self.latency = []
        self.bumped_at = None
        self.bump_due = False
        self.total = None
        self.t_first = self.t_last = None
        self.tool_p = None         # the last ARM_STATE tool position, mm
        self.path = []             # the tool positions of the visit so far
        self.sub = lc.subscribe(channels.name(channels.SIM_TRUTH, prefix), self._on_truth)
        self.sub_arm = lc.subscribe(channels.name(channels.ARM_STATE, prefix), self._on_arm)
        self.cm = req.commander(lc, prefix, ack_timeout_s)

    def _on_truth(self, channel, data):
        try:
            self.truth = self.h.sim_truth_t.decode(data)
        except Exception:
            pass

    def _on_arm(self, channel, data):
        try:
            self.tool_p = tuple(self.h.arm_state_t.decode(data).tool_p_mm)
        except Exception:
            return
        if self.visit is not None and not self.visit[3]:
            self.path.append(self.tool_p)

    def measure(self, now, converged=False):
        v = self.visit
        if v is None or v[3]:
            return
        v[3] = True
        name = v[1] or f"step {v[0] + 1}"
        err, what = None, "no SIM_TRUTH"
        if self.truth is not None:
            pts = dict(zip(self.truth.point_names, (tuple(p) for p in self.truth.points_mm)))
            err, what = station_error(pts, v[1], truth_rig(self.truth))
        conv = now - v[2]
        move = max(0.0, conv - self.dwell.get(v[1], 0.0)) if converged else conv
        over = timing.overshoot_mm(self.path)
        self.stations.append({"name": name, "true_error_mm": err, "move_time_s": round(move, 3),
                              "converged_s": round(conv, 3),
                              "overshoot_mm": None if over is None else round(over, 3),
                              "measured": what})
        e = f"{err:.2f} mm" if err is not None else "n/a"
        o = f", overshoot {over:.2f} mm" if over is not None else ""
        judge = ""
        if err is not None and judged_station(name, what):
            ok = err <= TOLERANCE_MM and move <= MOVE_TIME_S
            judge = "" if ok else (f"  (outside the report's targets: {TOLERANCE_MM:g} mm, "
                                   f"{MOVE_TIME_S:g} s)")
        print(f"\ndemo: station {len(self.stations)} '{name}': true error {e} ({what}), move "
              f"{move:.2f} s{o}{judge}", flush=True)
        if (self.bump and self.bumped_at is None and self.total
                and len(self.stations) >= max(1, self.total // 2)):
            self.bumped_at = len(self.stations)   # sent from idle(), outside this handler
            self.bump_due = True

    def idle(self):
        if self.bump_due:
            self.bump_due = False
            send_bump(self.cm, self.h, self.bump_camera, *self.bump_move)

    def on_status(self, st):
        now = st.utime / 1e6           # the daemon's cycle time: not our receive delays
        self.t_last = now
        if self.t_first is None:
            self.t_first = now
        if st.latency_ms > 0:
            self.latency.append(st.latency_ms)
        if st.nsteps > 0 and self.total is None:
            # the repeat count: the task's 'repeat N' line, else "task 'square' rep 1/2 step
            # 3/7 ..." (docs/daemon.md; the first STATUS of a task may not say it yet)
            m = (re.search(r"^\s*repeat\s+(\d+)", self.text, re.M)
                 or re.search(r"rep \d+/(\d+)", st.message))
            self.total = st.nsteps * (int(m.group(1)) if m else 1)
        if self.visit is None or st.step != self.visit[0]:
            self.measure(now, converged=True)  # a task steps on once converged
            self.visit = [st.step, st.step_name, now, False]
            self.path = [self.tool_p] if self.tool_p is not None else []
        if st.state == self.h.status_t.STATE_CONVERGED:
            self.measure(now, converged=True)

    def run(self):
        from hetools import run as runcmd
        r = runcmd.task_request(self.h, self.text)
        f = lcmutil.Follower(self.lc, self.prefix, r.id, (self.h.status_t.STATE_DONE,),
                             self.timeout_s, self.ack_timeout_s, on_status=self.on_status)
        try:
            req.deliver(self.cm, r, "task", timeout_s=self.ack_timeout_s)
        except command.CommandError as e:
            self.unsubscribe()
            return lcmutil.EXIT_NO_ANSWER, str(e), False
        log(f"task sent as request {r.id} ({self.cm.copies[-1]} copies)")
        try:
            code, msg = f.wait(idle=self.idle)
        except KeyboardInterrupt:
            req.send_stop(self.cm, self.h, "interrupted")
            raise
        if code != lcmutil.EXIT_OK and f.last is not None:
            req.send_stop(self.cm, self.h, "task did not complete")
        if code == lcmutil.EXIT_OK and self.t_last is not None:
            self.measure(self.t_last, converged=True)  # the last station, if DONE came first
        self.unsubscribe()
        return code, msg, f.last is not None

    def unsubscribe(self):
        self.lc.unsubscribe(self.sub)
        self.lc.unsubscribe(self.sub_arm)

    def window(self):
        """(first, last) STATUS utime of the task, us, or None before any STATUS."""
        if self.t_first is None:
            return None
        return int(self.t_first * 1e6), int(self.t_last * 1e6)


def send_bump(cm, h, camera, dp_mm=BUMP_DP_MM, rot_deg=BUMP_ROT_DEG):
    m = h.sim_control_t()
    m.id = lcmutil.new_request_id()
    m.command = h.sim_control_t.CMD_MOVE_CAMERA
    m.camera = camera
    m.dp_mm = list(dp_mm)
    m.drot_rad = [math.radians(x) for x in rot_deg]
    m.rect_px = [0, 0, 0, 0]
    m.value = 0.0
    try:
        cm.send(channels.SIM_CONTROL, m, f"bump of camera {camera}")
    except command.CommandError as e:
        log(f"bump: {e}")
        return
    log(f"bump: camera {camera} moved by {tuple(dp_mm)} mm and rotated by {tuple(rot_deg)} deg "
        "(SIM_CONTROL)")


def init_tracker(cfg, a, notes):
    """'tools/handeye init-tracker': the corners found in the images (or, with --from-truth,
    placed from SIM_TRUTH), scored against SIM_TRUTH. Returns its JSON result, or None when it
    failed (the reason in notes)."""
    out = os.path.join(a.out, "acquisition.json")
    argv = [sys.executable, "-m", "hetools", "init-tracker", "--lcm-url", cfg.lcm_url_images,
            "--images-url", cfg.images_url, "--prefix", cfg.channel_prefix,
            "--timeout", f"{a.init_timeout:g}", "--cameras", a.cameras,
            "--tracker-config", a.tracker_config, "--score", "--json", out]
    if a.from_truth:
        argv += ["--from-truth", "--objects", a.init_objects]
    if cfg.scene["file"]:             # a scene of blocks: their corners for --from-truth, --score
        argv += ["--scene", os.path.join(paths.ROOT, cfg.scene["file"])]
        argv += [f"--plant-set={kv}" for kv in cfg.scene["plant"]]
    env = dict(os.environ, PYTHONPATH=os.path.join(paths.ROOT, "tools"))
    try:
        os.remove(out)
    except FileNotFoundError:
        pass
    r = subprocess.run(argv, capture_output=True, text=True, env=env,
                       timeout=6 * a.init_timeout + 30)
    text = (r.stdout + r.stderr).strip()
    log(text or f"init-tracker exit {r.returncode}")
    if r.returncode != 0 or not os.path.exists(out):
        notes.append(f"task not run: init-tracker failed: {text}")
        return None
    with open(out) as f:
        return json.load(f)


def listen(lc, seconds):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        lc.handle_timeout(100)


def first_truth(lc, prefix, h, seconds=1.5):
    """The first SIM_TRUTH within seconds, or None (the plant may run without it)."""
    box = {}

    def on(ch, data):
        try:
            box.setdefault("t", h.sim_truth_t.decode(data))
        except Exception:
            pass
    sub = lc.subscribe(channels.name(channels.SIM_TRUTH, prefix), on)
    end = time.monotonic() + seconds
    while "t" not in box and time.monotonic() < end:
        lc.handle_timeout(50)
    lc.unsubscribe(sub)
    return box.get("t")


# ---- main --------------------------------------------------------------------------------

def parse_args(argv):
    ap = argparse.ArgumentParser(prog="tools/handeye demo", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default=sysconfig.DEFAULT_CONFIG, help="system config")
    ap.add_argument("--port", type=int, help="LCM port (default: the config's)")
    ap.add_argument("--rates", metavar="F/C",
                    help="the config's [rates]: every process at the feature (frame) rate F Hz, "
                         "the daemon at the control rate C Hz, e.g. 100/50 or 60/30 (C <= F, "
                         "both 1..100; default: config/system.ini's, 20/10)")
    ap.add_argument("--task", default=os.path.join(paths.ROOT, "config", "tasks", "square.task"),
                    help="task file (default config/tasks/square.task)")
    ap.add_argument("--bump", action="store_true",
                    help="move camera 1 by 3 cm and rotate it 3 deg mid-run")
    ap.add_argument("--bump-camera", type=int, choices=(0, 1), default=1)
    ap.add_argument("--bump-mm", type=float, nargs=3, metavar=("DX", "DY", "DZ"),
                    help="the bump's move of the camera, W, mm (default 0 30 0; implies --bump)")
    ap.add_argument("--bump-rot-deg", type=float, nargs=3, metavar=("RX", "RY", "RZ"),
                    help="the bump's rotation vector, W, degrees, about the camera centre "
                         "(default 0 0 3; implies --bump)")
    ap.add_argument("--no-adapt", action="store_true",
                    help="run the daemon with the online calibration off (online.enabled=false)")
    ap.add_argument("--duration", type=float, default=5.0, metavar="S",
                    help="record this long when no task runs (default %(default)g s)")
    ap.add_argument("--task-timeout", type=float, default=600.0, metavar="S")
    ap.add_argument("--ack-timeout", type=float, default=3.0, metavar="S",
                    help="the daemon must answer the task within S s (default %(default)g)")
    ap.add_argument("--ready-timeout", type=float, default=30.0, metavar="S")
    ap.add_argument("--init-timeout", type=float, default=5.0, metavar="S",
                    help="init-tracker's waits (default %(default)g s)")
    ap.add_argument("--out", default=os.path.join(paths.BUILD, "demo"),
                    help="output directory (default build/demo)")
    ap.add_argument("--run-dir", help="the supervisor's run directory (default "
                                      "build/run/demo-<time>, linked as build/run/latest)")
    req.add_cameras_arg(ap, "the daemon's nominal calibration")
    ap.add_argument("--tracker-config",
                    help="the tracker's config (its corners and [acquire] names; default the "
                         "task's 'tracker FILE', else config/tracker.ini)")
    ap.add_argument("--from-truth", action="store_true",
                    help="place the corners from SIM_TRUTH instead of finding them in the images")
    ap.add_argument("--init-objects", default="tool,target", metavar="LIST",
                    help="--from-truth: the objects whose corners are placed")
    ap.add_argument("--calibrate", action="store_true",
                    help="calibrate the cameras by tracking the arm first ('tools/handeye "
                         "calibrate', from --cameras) and run the task on the result")
    ap.add_argument("--intrinsics", action="store_true",
                    help="--calibrate: solve the focal lengths, principal points and k1 too")
    ap.add_argument("--strict", action="store_true",
                    help=f"exit 1 unless the task completed with every touch station within "
                         f"{TOLERANCE_MM:g} mm and every touch move within --max-move-s")
    ap.add_argument("--max-move-s", type=float, default=MOVE_TIME_S, metavar="S",
                    help="--strict: the longest touch move, s (default %(default)g: the "
                         "report's 3 s)")
    a = ap.parse_args(argv)
    if not a.duration > 0:
        sys.exit("handeye demo: --duration must be > 0")
    a.bump = a.bump or a.bump_mm is not None or a.bump_rot_deg is not None
    a.bump_move = (tuple(a.bump_mm or BUMP_DP_MM), tuple(a.bump_rot_deg or BUMP_ROT_DEG))
    return a


def prepare_out(a):
    os.makedirs(a.out, exist_ok=True)
    for stale in ("summary.json", "demo.lcmlog", "acquisition.json"):
        try:
            os.remove(os.path.join(a.out, stale))
        except FileNotFoundError:
            pass
    shutil.rmtree(os.path.join(a.out, "plots"), ignore_errors=True)


def report_cameras(summary, truth, a, notes):
    """The plant's true cameras (its SIM_TRUTH) against the daemon's calibration."""
    if truth is None:
        notes.append("camera offset not measured: no SIM_TRUTH (sim.publish_truth off?)")
        return
    try:
        offs = camera_offsets(truth, a.cameras)
    except (sysconfig.ConfigError, ValueError, OSError) as e:
        notes.append(f"camera offset not computed: {e}")
        return
    worst = max(offs, key=lambda x: (x[0], x[1]))
    summary["camera_offset"] = {"translation_mm": round(worst[0], 2),
                                "rotation_deg": round(worst[1], 2)}
    log(f"true cameras (the plant's SIM_TRUTH) vs calibration ({a.cameras}): " + "; ".join(
        f"camera {i}: {d:.1f} mm, {r:.2f} deg" for i, (d, r) in enumerate(offs)))


def calibrate(cfg, a, summary, notes):
    """'tools/handeye calibrate' from --cameras, applied to the daemon. Returns the
    calibrated cameras file, or None (the reason in notes)."""
    out = os.path.join(a.out, "cameras-calibrated.ini")
    rep = os.path.join(a.out, "calibration.json")
    argv = [sys.executable, "-m", "hetools", "calibrate", "--lcm-url", cfg.lcm_url_images,
            "--prefix", cfg.channel_prefix, "--cameras", a.cameras, "--out", out, "--apply",
            "--score", "--json", rep] + (["--intrinsics"] if a.intrinsics else [])
    env = dict(os.environ, PYTHONPATH=os.path.join(paths.ROOT, "tools"))
    r = subprocess.run(argv, capture_output=True, text=True, env=env, timeout=300)
    for line in (r.stdout + r.stderr).strip().splitlines():
        log(line)
    if r.returncode != 0 or not os.path.exists(rep):
        notes.append(f"calibration failed: {r.stderr.strip()}")
        return None
    with open(rep) as f:
        j = json.load(f)
    cams = []
    for c in j.get("cameras", []):
        t = c.get("truth") or {}
        cams.append({"translation_error_mm": t.get("translation_mm"),
                     "rotation_error_deg": t.get("rotation_deg"),
                     "focal_error_pct": t.get("focal_pct"), "reprojection_rms_px": c.get("rms_px")})
    summary["calibration"] = {"seconds": j.get("seconds"), "motion_s": j.get("motion_s"),
                              "solve_ms": j.get("time_ms"), "poses": j.get("poses"),
                              "intrinsics": a.intrinsics, "from": a.cameras, "cameras": cams}
    return out


REST_HOLD_S = 0.3   # at rest this long without a moving ARM_STATE: longer than the dead-man


def wait_at_rest(lc, prefix, h, notes, timeout_s=3.0, hold_s=REST_HOLD_S):
    """After the task: waits (at most timeout_s) until every ARM_STATE for hold_s has the arm at
    rest (tool < 0.5 mm/s, every joint < 1e-3 rad/s), so that the system is not stopped, nor
    its log ended, while the arm still settles (on a lossy link a lost zero twist leaves it to
    the dead-man, and one still message between two moving ones is not rest). Notes it when
    the arm does not come to rest."""
    box = {"since": None}

    def on(channel, data):
        m = h.arm_state_t.decode(data)
        v = math.sqrt(sum(x * x for x in m.tool_v_mmps))
        still = v < 0.5 and all(abs(q) < 1e-3 for q in m.qd_radps)
        if not still:
            box["since"] = None
        elif box["since"] is None:
            box["since"] = time.monotonic()
    sub = lc.subscribe(channels.name(channels.ARM_STATE, prefix), on)
    end = time.monotonic() + timeout_s

    def rested():
        return box["since"] is not None and time.monotonic() - box["since"] >= hold_s
    while not rested() and time.monotonic() < end:
        lc.handle_timeout(50)
    lc.unsubscribe(sub)
    if not rested():
        notes.append(f"the arm was not at rest for {hold_s:g} s within {timeout_s:g} s of the "
                     "task's end")


def run_task(lc, cfg, a, h, summary, notes):
    """Acquisition (and calibration), then the task. Returns (attempted, acked)."""
    prefix = cfg.channel_prefix
    acq = init_tracker(cfg, a, notes)
    if acq is None:
        log("the tracker's corners could not be placed: the task is not run")
        return False, False
    summary["acquisition"] = {"source": acq.get("source"), "seconds": acq.get("seconds"),
                              "max_corner_error_px": acq.get("max_corner_error_px"),
                              "corners": len(acq.get("corners", []))}
    if a.calibrate:
        calibrated = calibrate(cfg, a, summary, notes)
        if calibrated is None:
            log("the calibration failed: the task is not run")
            return False, False
        truth = first_truth(lc, prefix, h)
        if truth is not None:
            offs = camera_offsets(truth, calibrated)
            worst = max(offs, key=lambda x: (x[0], x[1]))
            summary["camera_offset_calibrated"] = {"translation_mm": round(worst[0], 3),
                                                   "rotation_deg": round(worst[1], 3)}
            log("true cameras vs the calibration: " + "; ".join(
                f"camera {i}: {d:.2f} mm, {r:.3f} deg" for i, (d, r) in enumerate(offs)))
    from hetools import run as runcmd
    text = runcmd.read_task(a.task)
    tr = TaskRun(lc, prefix, text, a.task_timeout, a.ack_timeout, a.bump, a.bump_camera,
                 a.bump_move)
    scene = cfg.scene["file"] and os.path.join(paths.ROOT, cfg.scene["file"])
    tower = score_tower.watch(lc, prefix, h, scene)   # a scene of blocks: the tower's score
    online = score_online.OnlineScore(lc, prefix, h)
    log(f"running {a.task}")
    code, msg, acked = tr.run()
    wait_at_rest(lc, prefix, h, notes)
    final = score_screw.final(first_truth(lc, prefix, h))   # None unless the scene has a screw
    if final is not None:
        summary["final"] = final
        log(score_screw.describe(final))
    if tower is not None:
        summary.update(tower.summary(notes))
    listen(lc, 1.2)                   # the daemon's CALIBRATION comes once a second
    summary["calibration_online"] = online.summary()
    summary["calibration_online"]["file"] = online.save(os.path.join(a.out, "cameras-online.ini"))
    online.close()
    log_online(summary["calibration_online"])
    summary["completed"] = code == lcmutil.EXIT_OK
    summary["stations"] = tr.stations
    summary["latency_ms"] = {"p50": percentile(tr.latency, 50), "p95": percentile(tr.latency, 95),
                             "p99": percentile(tr.latency, 99)}
    summary["task_span_utime"] = tr.window()
    summary.update(score_disk.final(tr.truth, cfg.scene["file"], tr.window()) or {})
    if a.bump:
        summary["bump"]["at_station"] = tr.bumped_at
    log(f"task: {msg}")
    if not acked:
        notes.append(f"task not run: {msg}")
    elif not summary["completed"]:
        notes.append(f"task did not complete: {msg}")
    return True, acked


def judged_station(name, measured):
    """Whether a station is judged against the report's targets (1 mm, 3 s): a touch station of
    the square (the report's positioning accuracy), or a station of another task measured
    between corners; the square's 'above' stations are reported, not judged."""
    if "approximate" in measured:
        return False
    key = name[5:] if name.startswith("back_") else name
    return key not in SQUARE_STATIONS or SQUARE_STATIONS[key][2] == 0.0


def judged(stations):
    """The stations judged against the report's targets (judged_station) that have a true
    error."""
    return [st for st in stations if st["true_error_mm"] is not None and
            judged_station(st["name"], st["measured"])]


def strict_failures(summary, max_move_s=MOVE_TIME_S):
    """Why --strict fails: not completed, a touch station beyond TOLERANCE_MM, a touch move
    beyond max_move_s."""
    why = [] if summary["completed"] else ["the task did not complete"]
    for st in judged(summary["stations"]):
        if st["true_error_mm"] > TOLERANCE_MM:
            why.append(f"station '{st['name']}' {st['true_error_mm']:.2f} mm > {TOLERANCE_MM:g} mm")
        if st["move_time_s"] > max_move_s:
            why.append(f"station '{st['name']}' move {st['move_time_s']:.2f} s > {max_move_s:g} s")
    return why


def process_report(sysm, summary, notes):
    st = sysm.status() or {}
    summary["processes"] = {
        p["name"]: {"state": p["state"], "restarts": p["restarts"],
                    "cpu_pct": round(100.0 * p["cpu_s"] / p["up_s"], 2) if p["up_s"] else None}
        for p in st.get("processes", [])}
    for n, p in summary["processes"].items():
        if p["state"] != "READY" or p["restarts"]:
            notes.append(f"{n} was {p['state']} with {p['restarts']} restarts at the end")


def run_system(cfg, a, sysm, summary, notes, log_path):
    """With the system up: record, report the cameras, run the task (or record only), verify
    the bump. Returns False when something went wrong."""
    logger_err = open(os.path.join(a.out, "logger.err"), "w")
    logger = record.start(log_path, cfg.lcm_url_images, force=True, stderr=logger_err)
    try:
        h = lcmutil.types()
        lc = lcmutil.connect(cfg.lcm_url_images)
        prefix = cfg.channel_prefix
        listen(lc, 0.5)               # the logger joins the bus
        truth0 = first_truth(lc, prefix, h)
        report_cameras(summary, truth0, a, notes)
        try:                          # the daemon's calibration is --cameras
            cameras.set_daemon_cameras(req.commander(lc, prefix), h, a.cameras)
        except command.CommandError as e:
            notes.append(f"the daemon did not take {a.cameras}: {e}")
        attempted = acked = False
        if os.path.isfile(a.task):
            attempted, acked = run_task(lc, cfg, a, h, summary, notes)
        else:
            notes.append(f"task not run: {a.task} does not exist")
            log(f"no task file {a.task}: recording only")
        if not acked:
            log(f"recording {a.duration:g} s of what the processes publish")
            listen(lc, a.duration / 2 if a.bump else a.duration)
            if a.bump:
                send_bump(req.commander(lc, prefix), h, a.bump_camera, *a.bump_move)
                listen(lc, a.duration / 2)
        if a.bump:
            verify_bump(lc, prefix, h, a, truth0, summary, notes)
        process_report(sysm, summary, notes)
        return not (attempted and acked and not summary["completed"])
    finally:
        record.stop(logger)
        logger_err.close()


def log_online(s):
    if s["enabled"] is None:
        log("online calibration: no CALIBRATION from the daemon")
        return
    log(f"online calibration {'on' if s['enabled'] else 'off'}: {s['updates']} updates, "
        f"{s['rollbacks']} rollbacks; against the true cameras at the end: " + "; ".join(
            f"camera {i}: {c['final_translation_error_mm']} mm, {c['final_rotation_error_deg']} deg"
            for i, c in enumerate(s["cameras"])))


def verify_bump(lc, prefix, h, a, truth0, summary, notes):
    truth1 = first_truth(lc, prefix, h)
    if truth0 is None or truth1 is None:
        notes.append("bump not verified: no SIM_TRUTH camera poses on the bus")
        return
    moved = math.dist(truth0.cam_c_mm[a.bump_camera], truth1.cam_c_mm[a.bump_camera])
    summary["bump"]["measured_translation_mm"] = round(moved, 2)
    turn = geom.q_rotvec(geom.q_mul(truth1.cam_q[a.bump_camera],
                                    geom.q_conj(truth0.cam_q[a.bump_camera])))
    summary["bump"]["measured_rotation_deg"] = round(math.degrees(math.hypot(*turn)), 2)
    log(f"bump: SIM_TRUTH camera {a.bump_camera} centre moved {moved:.1f} mm")


def plot_log(a, cfg, log_path, summary, notes):
    if not os.path.exists(log_path):
        notes.append("no LCM log was written")
        return False
    s = plot.plot(log_path, os.path.join(a.out, "plots"), cfg.channel_prefix,
                  "handeye demo" + (" (camera bumped mid-run)" if a.bump else ""),
                  cameras_path=a.cameras, tracker_path=a.tracker_config)
    notes += [f"plot: {n}" for n in s["notes"]]
    summary["log"] = log_path
    summary["log_counts"] = s["counts"]
    summary["plots"] = [os.path.join(s["out"], f) for f in s["figures"]]
    log(f"log {log_path}: " + ", ".join(f"{k} {v}" for k, v in sorted(s["counts"].items())))
    log(f"plots in {s['out']}")
    return True


def report_timing(log_path, cfg, summary, notes):
    """The latency split and the host stalls of the task's span of the log (the whole log when
    no task ran) into the summary, and printed."""
    if not os.path.exists(log_path):
        return
    span = summary.get("task_span_utime")
    t = timing.analyse(log_path, cfg.channel_prefix, tuple(span) if span else None)
    summary["latency_ms"]["split"] = sp = t["latency_split"]
    summary["host_stalls"] = hs = t["host_stalls"]

    def fig(key):
        v = sp[key]
        if v["p50"] is None:
            return f"{key.replace('_', ' ')} n/a"
        return (f"{key.replace('_', ' ')} p50 {v['p50']:.1f} p95 {v['p95']:.1f} "
                f"p99 {v['p99']:.1f}")
    log("latency, ms (FEATURES at the recorder's receive time): " + "; ".join(
        fig(k) for k in ("capture_to_features", "tracking", "features_to_twist",
                         "capture_to_twist")))
    p99 = sp["capture_to_twist"]["p99"]
    log(f"host stalls in the same span: {hs['count']}, worst {hs['worst_ms']} ms"
        + (f" (beside capture to twist p99 {p99:.1f} ms)" if p99 is not None else ""))
    if sp["capture_to_twist"]["n"] == 0:
        notes.append("no TWIST computed from a frame in the log: no latency split")


def stop_system(sysm, notes):
    rc, left = sysm.stop()
    log(f"system stopped: supervisor exit {rc}"
        + (f"; LEFT RUNNING: {', '.join(left)}" if left else "; no process left"))
    if rc != 0:
        notes.append(f"the supervisor exited {rc} (see {sysm.out_path})")
    if left:
        notes.append(f"processes left running: {', '.join(left)}")
    return rc == 0 and not left


def load_config(a):
    """(the system config with --rates applied, the supervisor's --set overrides for them);
    exits with the error of a bad config or --rates."""
    try:
        overrides = sysconfig.rate_overrides(*sysconfig.parse_rates(a.rates)) if a.rates else []
        if os.path.isfile(a.task):
            with open(a.task, encoding="utf-8", errors="replace") as f:
                overrides += sysconfig.task_world(f.read())
        if a.no_adapt:
            overrides.append(no_adapt_override(a.config))
        cfg = sysconfig.load(a.config, overrides, port=a.port)
        sysconfig.check_executables(cfg)
    except sysconfig.ConfigError as e:
        sys.exit(f"handeye demo: {e}")
    if a.tracker_config is None:
        a.tracker_config = os.path.join(paths.ROOT, cfg.scene["tracker"] or "config/tracker.ini")
    return cfg, overrides


def no_adapt_override(path):
    """The system config override that runs handeyed with the online calibration off: its
    [process.handeyed] args with --set online.enabled=false appended."""
    try:
        s = ini.load(path or sysconfig.DEFAULT_CONFIG)["process.handeyed"]
        args = str(s.items["args"])
    except (ini.IniError, KeyError, OSError) as e:
        raise sysconfig.ConfigError(f"--no-adapt: no [process.handeyed] args: {e}") from None
    return f"process.handeyed.args={args} --set online.enabled=false"


def rates_text(cfg):
    """', rates F/C Hz' of the config's [rates], or ''."""
    return f", rates {cfg.rates['feature']}/{cfg.rates['control']} Hz" if cfg.rates else ""


def main(argv):
    a = parse_args(argv)
    cfg, overrides = load_config(a)
    pid = None if a.run_dir else rundir.supervisor_pid(rundir.resolve())
    if pid:
        sys.exit(f"handeye demo: a system is already running (supervisor pid {pid}, "
                 f"{rundir.resolve()}): 'tools/handeye down' first")
    prepare_out(a)
    log_path = os.path.join(a.out, "demo.lcmlog")
    notes = []
    summary = {"completed": False, "camera_offset": {"translation_mm": None, "rotation_deg": None},
               "stations": [], "latency_ms": {"p50": None, "p95": None, "p99": None},
               "rates": cfg.rates and {f"{k}_hz": v for k, v in cfg.rates.items()}}
    if a.bump:
        summary["bump"] = {"camera": a.bump_camera, "mm": list(a.bump_move[0]),
                           "rot_deg": list(a.bump_move[1]),
                           "translation_mm": round(math.hypot(*a.bump_move[0]), 3),
                           "rotation_deg": round(math.hypot(*a.bump_move[1]), 3),
                           "at_station": None}
    t_start = time.monotonic()
    log(f"starting the system ({cfg.path}, LCM {cfg.lcm_url}{rates_text(cfg)})")
    sysm = System(cfg.path, a.port, a.out, a.run_dir and os.path.abspath(a.run_dir), overrides)
    clean = False
    try:
        ok, what = sysm.wait_ready(a.ready_timeout)
        if ok:
            log(f"system up in {time.monotonic() - t_start:.1f} s: {what} (run dir {sysm.run_dir})")
            clean = run_system(cfg, a, sysm, summary, notes, log_path)
        else:
            notes.append(f"system did not come up: {what}")
            log(f"system did not come up: {what}")
    except KeyboardInterrupt:
        notes.append("interrupted")
    finally:
        clean = stop_system(sysm, notes) and clean
    clean = plot_log(a, cfg, log_path, summary, notes) and clean
    report_timing(log_path, cfg, summary, notes)
    if os.path.exists(log_path):
        from hetools import score_stability
        summary["stability"] = score_stability.score(log_path, cfg.channel_prefix,
                                                     station_error=station_error, rig_of=truth_rig)
    if a.strict:
        why = strict_failures(summary, a.max_move_s)
        notes += [f"strict: {w}" for w in why]
        clean = clean and not why
    summary["targets"] = {"true_error_mm": TOLERANCE_MM, "move_time_s": MOVE_TIME_S}
    summary["run_dir"] = sysm.run_dir
    summary["wall_time_s"] = round(time.monotonic() - t_start, 1)
    summary["notes"] = notes
    rundir.write_json(os.path.join(a.out, "summary.json"), summary)
    for n in notes:
        log(f"note: {n}")
    log(f"completed: {str(summary['completed']).lower()} — summary in "
        f"{os.path.join(a.out, 'summary.json')}")
    return 0 if clean else 1
