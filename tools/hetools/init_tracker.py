"""tools/handeye init-tracker: place the tracker's corner features from the simulator's truth.

In the simulated lab this plays the operator who clicks on the corners at start-up: it waits for
one HANDEYE_SIM_TRUTH, projects every named corner '<obj>.<bl|br|tl|tr>' with the TRUE cameras
(never the daemon's calibration), and sends HANDEYE_TRACKER_COMMAND CMD_INIT_CORNER for each
corner in each camera, with the directions of its two arms towards the neighbouring corners.
A real system does the same from clicks or a detector; the tracker then tracks on its own.
"""
import argparse
import math
import os
import select
import sys
import time

from hetools import channels, command, paths

NEIGHBOURS = {"bl": ("br", "tl"), "br": ("bl", "tr"), "tl": ("tr", "bl"), "tr": ("tl", "br")}


def quat_to_R(q):
    """Unit quaternion (w, x, y, z) -> row-major 3x3 rotation (list of rows)."""
    w, x, y, z = q
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]


def project(truth, cam, p):
    """Pixel (u, v) of world point p (mm) in TRUE camera cam (eq. 1 + intrinsics), or None."""
    R = quat_to_R(truth.cam_q[cam])
    c = truth.cam_c_mm[cam]
    d = [p[i] - c[i] for i in range(3)]
    x, y, z = (sum(R[r][k] * d[k] for k in range(3)) for r in range(3))
    if z <= 1e-6:
        return None
    return (truth.cam_fx_px[cam] * x / z + truth.cam_cx_px[cam],
            truth.cam_fy_px[cam] * y / z + truth.cam_cy_px[cam])


def corner_commands(truth, objects=None, width=640, height=480, margin=12):
    """tracker_command_t messages for every named corner visible in both true cameras."""
    from handeye import tracker_command_t
    pts = {name: truth.points_mm[i] for i, name in enumerate(truth.point_names)}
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
            m = tracker_command_t()
            m.id = len(cmds) + 1
            m.command = tracker_command_t.CMD_INIT_CORNER
            m.name = name
            m.camera = cam
            m.x_px = [uv[0], 0.0]
            m.y_px = [uv[1], 0.0]
            m.angle_rad = [math.atan2(a[1] - uv[1], a[0] - uv[0]) for a in arms]
            m.d1 = 0.0
            m.d2 = 0.0
            cmds.append(m)
    return cmds, skipped


def wait_truth(lc, channel, timeout_s):
    from handeye import sim_truth_t
    got = []

    def on(ch, data):
        try:
            got.append(sim_truth_t.decode(data))
        except ValueError:
            pass
    sub = lc.subscribe(channel, on)
    end = time.time() + timeout_s
    while not got and time.time() < end:
        r, _, _ = select.select([lc.fileno()], [], [], 0.1)
        if r:
            lc.handle()
    lc.unsubscribe(sub)
    return got[0] if got else None


def main(argv):
    ap = argparse.ArgumentParser(prog="tools/handeye init-tracker", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--lcm-url", default=os.environ.get("LCM_DEFAULT_URL", paths.DEFAULT_LCM_URL))
    ap.add_argument("--prefix", default="", help="channel prefix (default none)")
    ap.add_argument("--objects", default="tool,target", help="comma-separated objects (default %(default)s)")
    ap.add_argument("--timeout", type=float, default=10.0, help="seconds to wait for SIM_TRUTH")
    a = ap.parse_args(argv)
    paths.use_types()
    import lcm
    lc = lcm.LCM(a.lcm_url)
    truth = wait_truth(lc, a.prefix + "HANDEYE_SIM_TRUTH", a.timeout)
    if truth is None:
        print(f"init-tracker: no HANDEYE_SIM_TRUTH within {a.timeout} s on {a.lcm_url}", file=sys.stderr)
        return 1
    cmds, skipped = corner_commands(truth, set(a.objects.split(",")) if a.objects else None)
    cm = command.Commander(lc, a.prefix, name="handeye-init-tracker")
    try:
        cm.send_all([(channels.TRACKER_COMMAND, m, f"corner {m.name} camera {m.camera}")
                     for m in cmds])
    except command.CommandError as e:
        print(f"init-tracker: {e}", file=sys.stderr)
        return 1
    print(f"init-tracker: placed {len(cmds)} corner trackers ({cm.retries()} copies resent)"
          + (f"; not visible: {', '.join(skipped)}" if skipped else ""))
    return 0 if cmds else 1
