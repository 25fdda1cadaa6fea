"""tools/handeye record-testdata: re-record the playback logs of test/data/ from this system.

Starts config/system.ini under the supervisor on its own port (default 7810, udpm ttl=0),
places the corners (init-tracker) and records with lcm-logger (/usr/bin, C: accurate arrival
stamps, which the daemon's replay uses as its clock):

  test/data/tracker.lcmlog.gz  HANDEYE_(TRACKER_COMMAND|IMAGES|FEATURES) while the arm moves
                               (a position skill, tool.bl onto target.tr, stopped after ~2 s):
                               the corners re-placed (init-tracker again: every tracker state
                               starts there), then the next --frames stereo frames and the
                               tracker's FEATURES of each; cut to that, gzipped (images are
                               614 KB each).
  test/data/daemon.lcmlog      HANDEYE_(FEATURES|ARM_STATE|SKILL|TWIST|STATUS|TRACKER_COMMAND)
                               from 0.5 s before config/tasks/point.task (from where the arm
                               stopped: tool.bl to half a disk above target.tr, the setpoint
                               change sent as TRACKER_COMMAND) until 0.5 s after DONE: the
                               daemon's inputs and outputs, as lcm-logger stamped them.

The tracker window is accepted only when the logger and the live tracker saw the same frames
(every kept IMAGES seq has its FEATURES, consecutive seqs): otherwise it is recorded again.
test/faults/test_faults_playback.py replays both (docs/system.md "Log playback").
"""
import argparse
import gzip
import os
import shutil
import subprocess
import sys
import tempfile
import time

from hetools import channels, lcmutil, paths, record

DAEMON_CHANNELS = "HANDEYE_(FEATURES|ARM_STATE|SKILL|TWIST|STATUS|TRACKER_COMMAND)"
TRACKER_CHANNELS = "HANDEYE_(TRACKER_COMMAND|IMAGES|FEATURES)"
# the recorded daemon's settings beyond config/handeyed.ini: a replay must use the same ones.
# A wider staleness bound than the default 3 frames, so that a frame delayed on a loaded
# machine does not fault the recorded skill. Cycles on the timer: the replay runs a cycle at
# each recorded STATUS on the inputs lcm-logger stamped before it, and a cycle triggered by a
# frame (trigger = frame) often runs before the logger has stamped that frame's FEATURES.
DAEMON_SET = ["safety.feature_stale_frames=6", "control.trigger=timer"]


def log(text):
    print(f"record-testdata: {text}", flush=True)


def tool(*args, timeout=90):
    env = dict(os.environ, PYTHONPATH=os.path.join(paths.ROOT, "tools"))
    r = subprocess.run([sys.executable, "-m", "hetools"] + list(args), capture_output=True,
                       text=True, env=env, timeout=timeout)
    if r.returncode != 0:
        raise RuntimeError(f"tools/handeye {' '.join(args[:1])} exit {r.returncode}: "
                           f"{r.stdout[-1500:]}{r.stderr[-1500:]}")
    return r.stdout


def events(path):
    import lcm
    ev = lcm.EventLog(path, "r")
    out = [(e.timestamp, e.channel, e.data) for e in ev]
    ev.close()
    return out


def write(path, evs):
    import lcm
    ev = lcm.EventLog(path, "w", overwrite=True)
    for t, ch, data in evs:
        ev.write_event(t, ch, data)
    ev.close()


def cut_tracker(evs, frames):
    """The window from the first TRACKER_COMMAND to the FEATURES of the frames-th frame after
    the last command; None (with why) when the logger and the tracker disagree on it."""
    h = lcmutil.types()
    i0 = next((i for i, e in enumerate(evs) if e[1] == channels.TRACKER_COMMAND), None)
    if i0 is None:
        return None, "no TRACKER_COMMAND in the log"
    last_cmd = max(i for i, e in enumerate(evs) if e[1] == channels.TRACKER_COMMAND)
    if any(e[1] == channels.IMAGES for e in evs[i0:last_cmd]):
        return None, "a frame arrived in the middle of the commands"
    imgs = [(i, h.stereo_image_t.decode(e[2]).seq) for i, e in enumerate(evs)
            if e[1] == channels.IMAGES and i > last_cmd][:frames]
    if len(imgs) < frames:
        return None, f"only {len(imgs)} frames after the commands"
    seqs = [s for _, s in imgs]
    if seqs != list(range(seqs[0], seqs[0] + frames)):
        return None, f"the logger lost frames: seqs {seqs}"
    feats = {h.features_t.decode(e[2]).seq: i for i, e in enumerate(evs)
             if e[1] == channels.FEATURES}
    missing = [s for s in seqs if s not in feats]
    if missing:
        return None, f"the tracker published no FEATURES for frames {missing}"
    end = feats[seqs[-1]]
    keep = []
    for e in evs[i0:end + 1]:
        # FEATURES of the frame before the commands (published after they arrived) are not
        # part of the window
        if e[1] == channels.FEATURES and h.features_t.decode(e[2]).seq not in seqs:
            continue
        keep.append(e)
    return keep, f"frames {seqs[0]}..{seqs[-1]}"


def start_system(port, run_dir, out):
    """The supervisor with config/system.ini on its own port, output to out."""
    env = dict(os.environ, PYTHONPATH=os.path.join(paths.ROOT, "tools"))
    dargs = "--lcm-url {lcm_url}" + "".join(f" --set {x}" for x in DAEMON_SET)
    return subprocess.Popen([sys.executable, "-m", "hetools", "up", "--headless", "--port",
                             str(port), "--run-dir", run_dir,
                             # images on the bus, so that one logger sees them in order with
                             # the commands and FEATURES
                             "--set", "lcm.images_port=0",
                             "--set", f"process.handeyed.args={dargs}"], stdout=out,
                            stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, env=env)


def wait_ready(sup, run_dir):
    """Until every enabled process is READY (40 s at most)."""
    from hetools import rundir
    end = time.monotonic() + 40
    while time.monotonic() < end:
        st = rundir.read_status(run_dir)
        if st and all(p["state"] == "READY" for p in st["processes"] if p["enabled"]):
            return
        if sup.poll() is not None:
            raise RuntimeError(f"the supervisor exited {sup.returncode}")
        time.sleep(0.2)
    raise RuntimeError("the system did not come up in 40 s")


def record_tracker(a, url, tmp):
    """The tracker's log: the corners re-placed while the arm moves, then a few frames."""
    goals = [("target.tr", "tool.bl"), ("target.tl", "tool.br")]
    for attempt in range(a.tries):
        p, s_ = goals[attempt % 2]
        tool("position", "--lcm-url", url, "--p", p, "--s", s_)
        time.sleep(0.7)
        tlog = os.path.join(tmp, f"tracker{attempt}.lcmlog")
        lg = record.start(tlog, url, TRACKER_CHANNELS)
        try:
            time.sleep(0.5)
            tool("init-tracker", "--lcm-url", url, "--images-url", url)
            time.sleep(0.2 + a.frames / 20.0 + 0.5)
        finally:
            record.stop(lg)
        tool("stop", "--lcm-url", url)
        keep, why = cut_tracker(events(tlog), a.frames)
        if keep is not None:
            cut = os.path.join(tmp, "tracker.lcmlog")
            write(cut, keep)
            dst = os.path.join(a.out, "tracker.lcmlog.gz")
            with open(cut, "rb") as fi, gzip.GzipFile(dst, "wb", mtime=0) as fo:
                shutil.copyfileobj(fi, fo)
            log(f"tracker.lcmlog.gz: {why}, {os.path.getsize(dst)} bytes")
            return
        log(f"tracker window refused ({why}); again")
    raise RuntimeError(f"no usable tracker window in {a.tries} tries")


def record_daemon(a, url, tmp):
    """The daemon's log: config/tasks/point.task to DONE (from where the arm stopped): its
    setpoint change goes out as TRACKER_COMMAND, the tool corner goes above target.tr."""
    dlog = os.path.join(tmp, "daemon.lcmlog")
    lg = record.start(dlog, url, DAEMON_CHANNELS)
    try:
        time.sleep(0.5)
        tool("run", "--lcm-url", url, os.path.join(paths.ROOT, "config", "tasks", "point.task"),
             "--wait-timeout", "60")
        time.sleep(0.5)
    finally:
        record.stop(lg)
    shutil.copyfile(dlog, os.path.join(a.out, "daemon.lcmlog"))
    log(f"daemon.lcmlog: {os.path.getsize(dlog)} bytes")


def main(argv):
    ap = argparse.ArgumentParser(prog="tools/handeye record-testdata", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--port", type=int, default=7810)
    ap.add_argument("--out", default=os.path.join(paths.ROOT, "test", "data"))
    ap.add_argument("--frames", type=int, default=8, help="stereo frames in the tracker log")
    ap.add_argument("--tries", type=int, default=3)
    a = ap.parse_args(argv)
    lcmutil.types()
    url = f"udpm://239.255.76.67:{a.port}?ttl=0&recv_buf_size=4194304"
    tmp = tempfile.mkdtemp(prefix="testdata-", dir=paths.BUILD)
    run_dir = os.path.join(tmp, "run")
    os.makedirs(run_dir)
    out = open(os.path.join(tmp, "up.out"), "w")
    sup = start_system(a.port, run_dir, out)
    rc = 1
    try:
        wait_ready(sup, run_dir)
        # the images are on the bus (lcm.images_port=0), not where config/system.ini puts them
        log(tool("init-tracker", "--lcm-url", url, "--images-url", url).strip())
        time.sleep(1.0)
        record_tracker(a, url, tmp)
        time.sleep(0.5)
        record_daemon(a, url, tmp)
        rc = 0
    finally:
        if sup.poll() is None:
            sup.terminate()
            try:
                sup.wait(30)
            except subprocess.TimeoutExpired:
                sup.kill()
        out.close()
    if rc == 0:
        shutil.rmtree(tmp, ignore_errors=True)
    return rc
