"""tools/handeye init-tracker: place the tracker's corners, found in the images.

What an operator of the report's system did by pointing at features, from the images alone:

  1. takes a stereo frame from HANDEYE_IMAGES while the arm is at rest;
  2. jogs the arm a few millimetres (skill_request_t CMD_MOVE through handeyed: the daemon's
     workspace and speed limits apply), takes a second frame, and moves back;
  3. runs build/bin/handeye-acquire on the two pairs with the NOMINAL calibration (--cameras):
     the plates' corners to sub-pixel, matched between the cameras, the moving plate named the
     tool and the static ones the targets, corners named bl/br/tr/tl by the image-geometry rule
     of docs/tracker.md ("Acquisition from images");
  4. sends CMD_INIT_CORNER for every corner (republished until the tracker answers), and
  5. waits until FEATURES show every placed corner tracked, or says which is not and why.

Nothing here reads HANDEYE_SIM_TRUTH, unless --from-truth (the simulator's truth places the
corners: for tests that need it) or --score (the placement error against the true projections
is printed and written to --json: scoring only, after the placement).
Exit 0 when every corner is placed and tracked; 1 otherwise (the reason on stderr).
"""
import argparse
import json
import math
import os
import select
import subprocess
import sys
import tempfile
import time

from hetools import channels, command, geom, lcmutil, paths, req, rundir

NEIGHBOURS = {"bl": ("br", "tl"), "br": ("bl", "tr"), "tl": ("tr", "bl"), "tr": ("tl", "br")}
JOG_MM = (0.0, 0.0, 4.0)      # up: seen across both cameras' rays, away from the table


def log(text):
    print(f"init-tracker: {text}", flush=True)


# ---- the simulator's truth (--from-truth, --score) ------------------------------------------

def project(truth, cam, p):
    """Pixel (u, v) of world point p (mm) in TRUE camera cam (eq. 1 + intrinsics), or None."""
    return geom.project(geom.quat_matrix(truth.cam_q[cam]), truth.cam_c_mm[cam],
                        truth.cam_fx_px[cam], truth.cam_fy_px[cam], truth.cam_cx_px[cam],
                        truth.cam_cy_px[cam], p)


def truth_points(truth, scene=None, plant_sets=()):
    """{name: (x, y, z) mm}: SIM_TRUTH's named points and, with a scene file of blocks, the
    corners of the blocks' and the fingers' faces (hetools.tower_truth)."""
    pts = {name: truth.points_mm[i] for i, name in enumerate(truth.point_names)}
    if scene:
        from hetools import tower_truth
        pts.update(tower_truth.points(truth, scene, plant_sets))
    return pts


def corner_commands(truth, objects=None, width=640, height=480, margin=12, scene=None,
                    plant_sets=()):
    """tracker_command_t messages for every named corner visible in both true cameras."""
    from handeye import tracker_command_t
    pts = truth_points(truth, scene, plant_sets)
    cmds, skipped = [], []
    for name in sorted(pts):
        if "." not in name:
            continue
        obj, corner = name.rsplit(".", 1)
        if corner not in NEIGHBOURS or (objects and obj not in objects):
            continue
        nbr = [f"{obj}.{n}" for n in NEIGHBOURS[corner]]
        if not all(n in pts for n in nbr):
            continue
        for cam in (0, 1):
            uv = project(truth, cam, pts[name])
            arms = [project(truth, cam, pts[n]) for n in nbr]
            if uv is None or None in arms or not (margin <= uv[0] <= width - 1 - margin
                                                  and margin <= uv[1] <= height - 1 - margin):
                skipped.append(f"{name}@cam{cam}")
                continue
            cmds.append(corner_command(tracker_command_t, name, cam, uv,
                                       [math.atan2(a[1] - uv[1], a[0] - uv[0]) for a in arms]))
    return cmds, skipped


def config_corners(path):
    """The names of the corner features of a tracker config ([feature NAME] type = corner)."""
    from hetools import ini
    return {name.split(None, 1)[1] for name, sec in ini.load(path).items()
            if name.startswith("feature ") and str(sec.items.get("type", "")) == "corner"}


def corner_command(T, name, cam, uv, angles):
    m = T()
    m.id = 1
    m.command = T.CMD_INIT_CORNER
    m.name, m.camera = name, cam
    m.x_px, m.y_px = [float(uv[0]), 0.0], [float(uv[1]), 0.0]
    m.angle_rad = [float(angles[0]), float(angles[1])]
    m.d1 = m.d2 = 0.0
    return m


def wait_one(lc, channel, decode, timeout_s, accept=lambda m: True):
    """The first message on channel (decoded, accepted) within timeout_s, else None."""
    got = []

    def on(ch, data):
        try:
            m = decode(data)
        except Exception:
            return
        if not got and accept(m):
            got.append(m)
    sub = lc.subscribe(channel, on)
    end = time.monotonic() + timeout_s
    try:
        while not got and time.monotonic() < end:
            r, _, _ = select.select([lc.fileno()], [], [], 0.05)
            if r:
                lc.handle()
    finally:
        lc.unsubscribe(sub)
    return got[0] if got else None


# ---- images and the arm ------------------------------------------------------------------

def write_pgm(path, im):
    """One camera_image_t (GRAY8) as a binary PGM."""
    rows = bytes(im.data)
    with open(path, "wb") as f:
        f.write(f"P5\n{im.width} {im.height}\n255\n".encode())
        for r in range(im.height):
            f.write(rows[r * im.stride:r * im.stride + im.width])


def grab_pair(lc_img, prefix, h, after_utime, timeout_s):
    """A stereo pair captured after after_utime (us), or None."""
    return wait_one(lc_img, channels.name(channels.IMAGES, prefix), h.stereo_image_t.decode,
                    timeout_s, lambda m: m.utime > after_utime)


def arm_at_rest(lc, prefix, h, timeout_s, speed_mmps=0.5):
    """The first ARM_STATE with the tool at rest (utime), or None."""
    def rest(m):
        return (math.sqrt(sum(v * v for v in m.tool_v_mmps)) < speed_mmps and
                max((abs(q) for q in m.qd_radps), default=0.0) < 1e-3)
    m = wait_one(lc, channels.name(channels.ARM_STATE, prefix), h.arm_state_t.decode,
                 timeout_s, rest)
    return m.utime if m else None


def jog(lc, prefix, h, cm, dp, timeout_s):
    """CMD_MOVE by dp (mm) through the daemon, followed to DONE. Raises RuntimeError."""
    r = req.request(h, h.skill_request_t.CMD_MOVE)
    r.move_mm = [float(x) for x in dp]
    f = lcmutil.Follower(lc, prefix, r.id, (h.status_t.STATE_DONE,), timeout_s, timeout_s,
                         out=open(os.devnull, "w"))
    try:
        req.deliver(cm, r, f"jog by {dp} mm")
    except command.CommandError as e:
        raise RuntimeError(f"the jog needs handeyed: {e}") from None
    code, msg = f.wait()
    if code != lcmutil.EXIT_OK:
        raise RuntimeError(f"jog by {dp} mm: {msg}")


def acquire(before, after, cameras, tracker_config, sets, workdir):
    """Runs handeye-acquire on the two pairs; returns its JSON (corners at the 'before' pair:
    the arm is back there). Raises RuntimeError with its reason."""
    files = []
    for tag, pair in (("before", before), ("after", after)):
        for i in (0, 1):
            p = os.path.join(workdir, f"{tag}{i}.pgm")
            write_pgm(p, pair.images[i])
            files.append(p)
    exe = os.path.join(paths.BUILD, "bin", "handeye-acquire")
    argv = [exe, "--before", files[0], files[1], "--after", files[2], files[3],
            "--cameras", cameras, "--config", tracker_config, "--positions", "before"]
    for s in sets:
        argv += ["--set", s]
    try:
        r = subprocess.run(argv, capture_output=True, text=True, timeout=30)
    except FileNotFoundError:
        raise RuntimeError(f"{exe} is not built (run 'make')") from None
    try:
        out = json.loads(r.stdout) if r.stdout.strip() else None
    except ValueError:
        out = None
    if r.returncode == 2 or out is None:
        raise RuntimeError(f"handeye-acquire failed (exit {r.returncode}): {r.stderr.strip()}")
    out["exit"] = r.returncode
    out["stderr"] = r.stderr.strip()
    return out


# ---- the tracker's answer ------------------------------------------------------------------

def wait_locked(lc, prefix, h, wanted, timeout_s, frames=3):
    """Waits until `frames` FEATURES in a row show every (name, camera) of wanted tracked
    (OK or WEAK). Returns (True, features) or (False, reason naming what is not)."""
    box = {"run": 0, "last": None, "n": 0}
    ok_states = (h.feature_t.STATUS_OK, h.feature_t.STATUS_WEAK)

    def on(ch, data):
        try:
            f = h.features_t.decode(data)
        except Exception:
            return
        by = {x.name: x for x in f.features}
        bad = [(n, c) for n, c in wanted if n not in by or by[n].status[c] not in ok_states]
        box["last"] = (f, bad)
        box["run"] = box["run"] + 1 if not bad else 0
        box["n"] += 1
    sub = lc.subscribe(channels.name(channels.FEATURES, prefix), on)
    end = time.monotonic() + timeout_s
    try:
        while time.monotonic() < end and box["run"] < frames:
            lc.handle_timeout(50)
    finally:
        lc.unsubscribe(sub)
    if box["run"] >= frames:
        return True, box["last"][0]
    if box["last"] is None:
        return False, f"no HANDEYE_FEATURES within {timeout_s:g} s (is the tracker running?)"
    f, bad = box["last"]
    if not bad:
        return False, (f"every corner tracked in the last FEATURES, but only {box['n']} "
                       f"FEATURES arrived in {timeout_s:g} s ({frames} in a row wanted)")
    names = {x.name for x in f.features}
    why = [f"{n} in camera {c}: " + ("not a feature of the tracker's config" if n not in names
                                     else "lost (the tracker did not lock on it)")
           for n, c in bad]
    return False, "not tracked after %g s: %s" % (timeout_s, "; ".join(why))


def score(lc, prefix, h, feats, timeout_s, scene=None, plant_sets=()):
    """Per-corner distance (px) of the tracked positions from the true projections
    (SIM_TRUTH: scoring only). Returns a list of {name, camera, error_px} or None."""
    truth = wait_one(lc, channels.name(channels.SIM_TRUTH, prefix), h.sim_truth_t.decode,
                     timeout_s)
    if truth is None:
        return None
    pts = truth_points(truth, scene, plant_sets)
    out = []
    for x in feats.features:
        if x.name not in pts:
            continue
        for c in (0, 1):
            if x.status[c] == h.feature_t.STATUS_LOST:
                continue
            uv = project(truth, c, pts[x.name])
            if uv is not None:
                out.append({"name": x.name, "camera": c,
                            "error_px": round(math.hypot(x.u_px[c] - uv[0],
                                                         x.v_px[c] - uv[1]), 4)})
    return out


# ---- main ----------------------------------------------------------------------------------

def from_images(a, lc, lc_img, h, cm):
    """Steps 1-4. Returns (the commands sent, the acquisition's JSON)."""
    t_rest = arm_at_rest(lc, a.prefix, h, a.timeout)
    if t_rest is None:
        raise RuntimeError(f"no ARM_STATE at rest within {a.timeout:g} s")
    before = grab_pair(lc_img, a.prefix, h, t_rest, a.timeout)
    if before is None:
        raise RuntimeError(f"no HANDEYE_IMAGES within {a.timeout:g} s on {a.images_url}")
    jog(lc, a.prefix, h, cm, JOG_MM, a.timeout)
    t_after = arm_at_rest(lc, a.prefix, h, a.timeout)
    after = grab_pair(lc_img, a.prefix, h, t_after or before.utime, a.timeout)
    jog(lc, a.prefix, h, cm, [-x for x in JOG_MM], a.timeout)
    if after is None:
        raise RuntimeError(f"no HANDEYE_IMAGES after the jog within {a.timeout:g} s")
    with tempfile.TemporaryDirectory(prefix="handeye-acquire-") as d:
        res = acquire(before, after, a.cameras, a.tracker_config, a.set or [], d)
    if res["exit"] != 0:
        raise RuntimeError("acquisition incomplete: " + (res["stderr"] or "see its JSON"))
    cmds = [corner_command(h.tracker_command_t, c["name"], c["camera"], (c["u"], c["v"]),
                           c["angles"]) for c in res["corners"]]
    return cmds, res


def main(argv):
    ap = argparse.ArgumentParser(prog="tools/handeye init-tracker", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    req.add_bus_args(ap)
    ap.add_argument("--images-url", help="LCM URL of HANDEYE_IMAGES (default: the running "
                                         "supervisor's, else config/system.ini's)")
    ap.add_argument("--cameras", default=os.path.join(paths.ROOT, "config", "cameras.ini"),
                    help="the NOMINAL calibration the acquisition matches with (default "
                         "config/cameras.ini)")
    ap.add_argument("--tracker-config", default=os.path.join(paths.ROOT, "config", "tracker.ini"),
                    help="the tracker's config: its corner features and [acquire] names")
    ap.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE",
                    help="override a key of the tracker config for the acquisition")
    ap.add_argument("--from-truth", action="store_true",
                    help="place the corners from SIM_TRUTH instead (tests that need it)")
    ap.add_argument("--objects", default="", help="--from-truth: objects (default: all)")
    ap.add_argument("--scene", help="--from-truth, --score: the plant's scene file; its blocks' "
                                    "and the fingers' face corners count as SIM_TRUTH points "
                                    "(hetools.tower_truth)")
    ap.add_argument("--plant-set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                    help="--scene: a setting the plant runs with (its gripper.finger_mm)")
    ap.add_argument("--score", action="store_true",
                    help="print each corner's error against SIM_TRUTH (simulation only)")
    ap.add_argument("--json", metavar="FILE", help="write the result as JSON")
    ap.add_argument("--timeout", type=float, default=10.0, help="seconds per wait")
    a = ap.parse_args(argv)
    a.lcm_url = rundir.lcm_url(a.lcm_url)
    a.images_url = rundir.images_url(a.images_url, a.lcm_url)
    a.prefix = a.prefix if a.prefix is not None else rundir.channel_prefix()
    h = lcmutil.types()
    lc = lcmutil.connect(a.lcm_url)
    cm = command.Commander(lc, a.prefix, name="handeye-init-tracker")
    t0 = time.monotonic()
    result = {"source": "truth" if a.from_truth else "images"}
    try:
        if a.from_truth:
            truth = wait_one(lc, channels.name(channels.SIM_TRUTH, a.prefix), h.sim_truth_t.decode,
                             a.timeout)
            if truth is None:
                raise RuntimeError(f"no HANDEYE_SIM_TRUTH within {a.timeout:g} s on {a.lcm_url}")
            cmds, skipped = corner_commands(truth, set(a.objects.split(",")) - {""} or None,
                                            scene=a.scene, plant_sets=a.plant_set)
            if a.scene:               # the corners the tracker config has (not every face's)
                wanted = config_corners(a.tracker_config)
                cmds = [m for m in cmds if m.name in wanted]
            result["skipped"] = skipped
        else:
            lc_img = lc if a.images_url == a.lcm_url else lcmutil.connect(a.images_url)
            cmds, res = from_images(a, lc, lc_img, h, cm)
            result["acquire_seconds"] = res.get("seconds")
            result["objects"] = res.get("objects")
        if not cmds:
            raise RuntimeError("no corner to place")
        cm.send_all([(channels.TRACKER_COMMAND, m, f"corner {m.name} camera {m.camera}")
                     for m in cmds])
        ok, feats = wait_locked(lc, a.prefix, h, [(m.name, m.camera) for m in cmds], a.timeout)
        if not ok:
            raise RuntimeError(feats)
    except (RuntimeError, command.CommandError) as e:
        print(f"init-tracker: {e}", file=sys.stderr)
        return 1
    result["seconds"] = round(time.monotonic() - t0, 3)
    result["corners"] = [{"name": m.name, "camera": m.camera, "u": m.x_px[0], "v": m.y_px[0]}
                         for m in cmds]
    result["copies_resent"] = cm.retries()
    log(f"placed {len(cmds)} corners from {result['source']} in {result['seconds']:.2f} s; all "
        f"tracked ({cm.retries()} command copies resent)")
    if a.score:
        errs = score(lc, a.prefix, h, feats, a.timeout, a.scene, a.plant_set)
        result["errors"] = errs
        if errs:
            worst = max(errs, key=lambda e: e["error_px"])
            result["max_corner_error_px"] = worst["error_px"]
            log(f"against SIM_TRUTH: max {worst['error_px']:.3f} px ({worst['name']} camera "
                f"{worst['camera']}), over {len(errs)} corner views")
    if a.json:
        rundir.write_json(a.json, result)
    return 0
