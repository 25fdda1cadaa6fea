"""tools/handeye perturb: change the simulated world while it runs (HANDEYE_SIM_CONTROL).

  perturb move --camera 1 --dp 30 0 0 --rot 0 0 3   move camera 1 by 30 mm along x (world) and
                                                    rotate it 3 deg about world z (about its centre)
  perturb reset                                     cameras back to their configured true poses
  perturb occlude --camera 0 --rect 300 200 80 60 [--grey 0]   paint a rectangle (px)
  perturb clear [--camera 0|1|-1]                   remove occlusions (default both)
  perturb noise SIGMA                               image noise, grey levels
  perturb freeze [SECONDS]                          motors stuck (0 = until unfreeze)
  perturb unfreeze
  perturb backlash DEG                              joint backlash, degrees
  perturb delay FRAMES                              extra image delay, frames
  perturb truth on|off                              HANDEYE_SIM_TRUTH (scoring only) on or off

Units at this edge: mm and degrees; the message carries mm and radians (lcmtypes/sim_control_t).
"""
import argparse
import math
import sys

from hetools import channels, command, lcmutil, req


def _finite(text):
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{text} is not finite")
    return v


def _nonneg(text):
    v = _finite(text)
    if v < 0:
        raise argparse.ArgumentTypeError(f"{text} must be >= 0")
    return v


# WHAT: the sim_control_t command and its fields from the parsed arguments (the rest stay at
# camera -1 and zeros)
COMMANDS = {
    "move": ("CMD_MOVE_CAMERA", lambda a: dict(camera=a.camera, dp_mm=list(a.dp),
                                               drot_rad=[math.radians(x) for x in a.rot])),
    "reset": ("CMD_RESET_CAMERAS", lambda a: {}),
    "occlude": ("CMD_OCCLUDE", lambda a: dict(camera=a.camera, rect_px=list(a.rect),
                                              value=a.grey)),
    "clear": ("CMD_CLEAR_OCCLUSION", lambda a: dict(camera=a.camera)),
    "noise": ("CMD_SET_NOISE", lambda a: dict(value=a.sigma)),
    "freeze": ("CMD_FREEZE_ARM", lambda a: dict(value=a.seconds)),
    "unfreeze": ("CMD_UNFREEZE_ARM", lambda a: {}),
    "backlash": ("CMD_SET_BACKLASH", lambda a: dict(value=math.radians(a.deg))),
    "delay": ("CMD_SET_DELAY", lambda a: dict(value=float(a.frames))),
    "truth": ("CMD_SET_TRUTH", lambda a: dict(value=1.0 if a.state == "on" else 0.0)),
}


def build(h, a):
    """The sim_control_t for the parsed arguments a."""
    C = h.sim_control_t
    m = C()
    m.utime = lcmutil.utime_now()
    m.id = a.id or lcmutil.new_request_id()
    m.camera = -1
    m.dp_mm = [0.0, 0.0, 0.0]
    m.drot_rad = [0.0, 0.0, 0.0]
    m.rect_px = [0, 0, 0, 0]
    m.value = 0.0
    name, fields = COMMANDS[a.what]
    m.command = getattr(C, name)
    for k, v in fields(a).items():
        setattr(m, k, v)
    return m


def parser():
    ap = argparse.ArgumentParser(prog="tools/handeye perturb", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="what", required=True, metavar="WHAT")
    p = sub.add_parser("move", help="move and/or rotate a camera")
    p.add_argument("--camera", type=int, choices=(0, 1), required=True)
    p.add_argument("--dp", type=_finite, nargs=3, default=[0.0, 0.0, 0.0],
                   metavar=("X", "Y", "Z"), help="translation, world frame, mm")
    p.add_argument("--rot", type=_finite, nargs=3, default=[0.0, 0.0, 0.0],
                   metavar=("RX", "RY", "RZ"),
                   help="rotation vector, world frame, about the camera centre, degrees")
    sub.add_parser("reset", help="cameras back to their configured true poses")
    p = sub.add_parser("occlude", help="paint a rectangle into a camera's images")
    p.add_argument("--camera", type=int, choices=(0, 1), required=True)
    p.add_argument("--rect", type=int, nargs=4, required=True, metavar=("X", "Y", "W", "H"),
                   help="rectangle, px")
    p.add_argument("--grey", type=_nonneg, default=0.0, help="grey value 0..255 (default 0)")
    p = sub.add_parser("clear", help="remove occlusions")
    p.add_argument("--camera", type=int, choices=(-1, 0, 1), default=-1,
                   help="0, 1 or -1 = both (default)")
    p = sub.add_parser("noise", help="image noise sigma")
    p.add_argument("sigma", type=_nonneg, help="grey levels")
    p = sub.add_parser("freeze", help="motors stuck")
    p.add_argument("seconds", type=_nonneg, nargs="?", default=0.0,
                   help="how long, s (default 0 = until unfreeze)")
    sub.add_parser("unfreeze", help="motors free again")
    p = sub.add_parser("backlash", help="joint backlash")
    p.add_argument("deg", type=_nonneg, help="degrees")
    p = sub.add_parser("delay", help="extra image delay")
    p.add_argument("frames", type=int, help="frames (integer >= 0)")
    p = sub.add_parser("truth", help="HANDEYE_SIM_TRUTH on or off (scoring only)")
    p.add_argument("state", choices=("on", "off"))
    for p in sub.choices.values():
        p.add_argument("--id", type=req._id, help="request id (default: a fresh one)")
        req.add_bus_args(p)
    return ap


def main(argv):
    a = parser().parse_args(argv)
    if a.what == "occlude" and (a.rect[2] <= 0 or a.rect[3] <= 0 or min(a.rect[:2]) < 0):
        sys.exit("handeye perturb occlude: --rect needs x, y >= 0 and w, h > 0")
    if a.what == "occlude" and a.grey > 255:
        sys.exit("handeye perturb occlude: --grey must be 0..255")
    if a.what == "delay" and a.frames < 0:
        sys.exit("handeye perturb delay: FRAMES must be >= 0")
    h = lcmutil.types()
    m = build(h, a)
    rc, ack, url, prefix = command.send_one(a, channels.SIM_CONTROL, m, f"perturb {a.what}",
                                            "perturb")
    if rc:
        return rc
    print(f"perturb {a.what}: sim_control_t id {m.id} command {m.command} "
          f"{command.result_name(ack.result)} by {ack.process} on "
          f"{prefix}HANDEYE_SIM_CONTROL ({url})")
    return 0
