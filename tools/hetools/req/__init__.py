"""Skill requests (tools/handeye position|pose|align|align-point|gamma|hold|stop|clear).

Each command sends one handeye.skill_request_t on HANDEYE_SKILL (lcmtypes/skill_request_t.lcm)
naming the tracker features that play the report's roles: P, S, T points and L, M lines
(eq. 11), X an in-image setpoint (section 3.3). It is republished until the daemon answers
on HANDEYE_ACK (hetools.command); no answer within --ack-timeout exits 3, a refusal 1. With
--wait it then follows HANDEYE_STATUS for its request id and exits 0 once the skill CONVERGED
(or a task or move is DONE), 1 on FAULT, REJECTED or FAILED, 3 when STATUS stops answering.
"""
import argparse
import os
import re
import sys

from hetools import channels, command, lcmutil, paths, rundir

NAME_RE = re.compile(r"^[A-Za-z0-9_.:-]{1,63}$")

ROLE_HELP = {
    "p": "P: the target point (a feature name, e.g. target.sp)",
    "s": "S: the tool point brought onto P / onto L (e.g. tool.sp)",
    "t": "T: the tool point brought onto M",
    "l": "L: the target line (a line feature, e.g. target.top)",
    "m": "M: the second target line",
    "x": "X: the in-image setpoint along L (section 3.3)",
}

# command -> (SKILL_* name, required roles, optional roles, what it does)
SKILLS = {
    "position": ("SKILL_POSITION", "ps", "",
                 "position skill (alpha, eq. 9-10): put the tool point S on the target point P"),
    "pose": ("SKILL_POSE", "pstlm", "",
             "pose skill (beta, eq. 11-13): P and S on line L, T on line M: full 6 DOF"),
    "align": ("SKILL_ALIGN", "psl", "",
              "alignment skill (kappa, sec. 3.3): the tool points P, S onto the line L "
              "(4 DOF)"),
    "align-point": ("SKILL_ALIGN_POINT", "pslx", "",
                    "alignment + point (sec. 3.3): kappa and |x - p| in one image (5 DOF)"),
    "gamma": ("SKILL_GAMMA", "pstlm", "",
              "gamma split (eq. 23): alignment rows of beta, positioning on L separately"),
    "hold": ("SKILL_HOLD", "", "pstlmx", "hold the current image configuration"),
}


def _name(text):
    if not NAME_RE.match(text):
        raise argparse.ArgumentTypeError(f"'{text}' is not a feature name (1-63 characters of "
                                         "[A-Za-z0-9_.:-])")
    return text


def _parse(text, conv, what):
    """conv(text), or an argparse error "'text' is not <what>"."""
    try:
        return conv(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not {what}") from None


def _nonneg(text):
    v = _parse(text, float, "a number")
    if not (v >= 0 and v < float("inf")):
        raise argparse.ArgumentTypeError(f"{text} must be finite and >= 0")
    return v


def _id(text):
    v = _parse(text, int, "an integer")
    if not 0 < v < 2 ** 31:
        raise argparse.ArgumentTypeError(f"{v}: a request id must be in 1..2^31-1")
    return v


def add_bus_args(ap):
    ap.add_argument("--lcm-url", help="LCM URL (default: the running supervisor's, else "
                                      "$LCM_DEFAULT_URL, else config/system.ini's)")
    ap.add_argument("--prefix", help="channel prefix (default: the system's)")


def add_cameras_arg(ap, what):
    """--cameras FILE, default config/cameras.ini; what says which calibration it is."""
    ap.add_argument("--cameras", default=os.path.join(paths.ROOT, "config", "cameras.ini"),
                    help=f"{what} (default config/cameras.ini)")


def add_wait_args(ap, default_wait=False, default_timeout=120.0):
    if not default_wait:
        ap.add_argument("--wait", action="store_true",
                        help="follow STATUS until the request ends; exit 0 only on success")
    ap.add_argument("--wait-timeout", type=_nonneg, default=default_timeout, metavar="S",
                    help="give up waiting after S seconds and send STOP (default %(default)g)")
    ap.add_argument("--ack-timeout", type=_nonneg, default=3.0, metavar="S",
                    help="fail when the daemon does not answer the request (HANDEYE_ACK) and no "
                         "STATUS names it within S s (default %(default)g)")
    ap.add_argument("--no-stop", action="store_true",
                    help="do not send STOP when giving up or interrupted")


def request(h, cmd, skill=0, req_id=None):
    """A skill_request_t with every field set (roles and text empty, no move)."""
    r = h.skill_request_t()
    r.utime = lcmutil.utime_now()
    r.id = req_id or lcmutil.new_request_id()
    r.command = cmd
    r.skill = skill
    for role in "pstlmx":
        setattr(r, role, "")
    r.task_text = ""
    r.move_mm = [0.0, 0.0, 0.0]
    r.move_rot_rad = [0.0, 0.0, 0.0]
    return r


def commander(lc, prefix, timeout_s=3.0):
    """The tools' command sender (hetools.command) on lc."""
    return command.Commander(lc, prefix, name="handeye-cli", timeout_s=timeout_s)


def deliver(cm, r, what, timeout_s=None):
    """Sends request r through the Commander cm until the daemon answers (raises
    command.CommandError when it refuses or does not answer); a STOP is urgent (a copy every
    50 ms: it lands within 50 ms of a link coming back)."""
    urgent = r.command == cm.h.skill_request_t.CMD_STOP
    return cm.send(channels.SKILL, r, f"request {r.id} ({what})", timeout_s, urgent=urgent)


def send_stop(cm, h, why):
    """STOP through cm; a STOP that cannot be delivered is reported, never raised (the
    daemon's stale checks and the plant's dead-man stop the arm without it)."""
    try:
        deliver(cm, request(h, h.skill_request_t.CMD_STOP), "STOP", timeout_s=1.5)
        print(f"sent STOP ({why})", file=sys.stderr)
    except command.CommandError as e:
        print(f"STOP not acknowledged ({why}): {e}", file=sys.stderr)


def follow(f, cm, h, r, a):
    """Waits on the Follower f of request r; sends STOP on timeout or Ctrl-C unless --no-stop.
    Returns the exit code."""
    try:
        code, msg = f.wait()
    except KeyboardInterrupt:
        if not a.no_stop:
            send_stop(cm, h, "interrupted")
        print(f"request {r.id}: interrupted", file=sys.stderr)
        return lcmutil.EXIT_FAILED
    if code == lcmutil.EXIT_OK:
        print(f"request {r.id}: {msg}")
    else:
        print(f"request {r.id}: {msg}", file=sys.stderr)
        if code == lcmutil.EXIT_NO_ANSWER and f.last is not None and not a.no_stop:
            send_stop(cm, h, "gave up waiting")
    return code


def skill_main(cmd, argv):
    """main() of the skill command cmd (a key of SKILLS)."""
    const, required, optional, text = SKILLS[cmd]
    ap = argparse.ArgumentParser(prog=f"tools/handeye {cmd}", description=text + ". " +
                                 "Publishes one skill_request_t on HANDEYE_SKILL.")
    for role in required:
        ap.add_argument(f"--{role}", required=True, type=_name, metavar="NAME",
                        help=ROLE_HELP[role])
    for role in optional:
        ap.add_argument(f"--{role}", type=_name, metavar="NAME", help=ROLE_HELP[role])
    ap.add_argument("--k1", type=_nonneg, default=0.0, help="proportional gain, 1/s "
                                                           "(0 = the daemon's default)")
    ap.add_argument("--k2", type=_nonneg, default=0.0, help="integral gain, 1/s^2 (0 = none)")
    ap.add_argument("--kd", type=_nonneg, default=0.0, help="derivative gain (0 = none)")
    ap.add_argument("--tol-px", type=_nonneg, default=0.0,
                    help="converged when every image error is below this, px (0 = default)")
    ap.add_argument("--dwell", type=_nonneg, default=0.0, help="converged must hold this long, s")
    ap.add_argument("--timeout", type=_nonneg, default=0.0,
                    help="the daemon gives up after this long, s (0 = its default)")
    if cmd == "pose":
        ap.add_argument("--approach", action="store_true",
                        help="open-loop approach move first (Appendix B)")
    ap.add_argument("--id", type=_id, help="request id (default: a fresh one)")
    add_bus_args(ap)
    add_wait_args(ap)
    a = ap.parse_args(argv)
    h = lcmutil.types()
    r = request(h, h.skill_request_t.CMD_SKILL, getattr(h.skill_request_t, const), a.id)
    for role in "pstlmx":
        setattr(r, role, getattr(a, role, None) or "")
    r.k1, r.k2, r.kd = a.k1, a.k2, a.kd
    r.tolerance_px, r.dwell_s, r.timeout_s = a.tol_px, a.dwell, a.timeout
    r.approach = bool(getattr(a, "approach", False))
    return send(r, h, a, (h.status_t.STATE_CONVERGED, h.status_t.STATE_DONE),
                f"{cmd} " + " ".join(f"{k.upper()}={getattr(r, k)}" for k in "pstlmx"
                                     if getattr(r, k)))


def send(r, h, a, success, what, on_status=None, lc=None):
    """Delivers request r (republished until the daemon answers); with a.wait, follows it
    (see follow). Returns the exit code."""
    url = rundir.lcm_url(a.lcm_url)
    prefix = a.prefix if a.prefix is not None else rundir.channel_prefix()
    lc = lc or lcmutil.connect(url)
    wait = getattr(a, "wait", True)
    f = None
    if wait:   # subscribed before sending: the first STATUS is not missed
        f = lcmutil.Follower(lc, prefix, r.id, success, a.wait_timeout, a.ack_timeout,
                             on_status=on_status)
    cm = commander(lc, prefix, getattr(a, "ack_timeout", 3.0) or 3.0)
    try:
        ack = deliver(cm, r, what)
    except command.CommandError as e:
        print(f"request {r.id}: {e}", file=sys.stderr)
        return lcmutil.EXIT_NO_ANSWER if "no answer" in str(e) else lcmutil.EXIT_FAILED
    extra = f" after {cm.copies[-1]} copies" if cm.copies and cm.copies[-1] > 1 else ""
    print(f"request {r.id}: {what} {command.result_name(ack.result)} by "
          f"{ack.process}{extra} on {prefix}HANDEYE_SKILL ({url})")
    if not wait:
        return 0
    return follow(f, cm, h, r, a)


def command_main(cmd, argv):
    """main() of stop and clear: a control command without roles."""
    doc = {"stop": ("CMD_STOP", "stop whatever runs: zero twist, state IDLE"),
           "clear": ("CMD_CLEAR", "clear a latched fault")}[cmd]
    ap = argparse.ArgumentParser(prog=f"tools/handeye {cmd}",
                                 description=doc[1] + " (skill_request_t." + doc[0] + ").")
    ap.add_argument("--id", type=_id, help="request id (default: a fresh one)")
    ap.add_argument("--ack-timeout", type=_nonneg, default=3.0, metavar="S",
                    help="republish until the daemon answers, at most S s (default %(default)g)")
    add_bus_args(ap)
    a = ap.parse_args(argv)
    a.wait = False
    h = lcmutil.types()
    r = request(h, getattr(h.skill_request_t, doc[0]), 0, a.id)
    return send(r, h, a, (), cmd.upper())
