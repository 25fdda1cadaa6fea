"""The real system under the supervisor for the skill tests: config/system.ini's three
processes on a test-private bus port with HANDEYE_IMAGES on the next port, run by
'tools/handeye demo' (init-tracker, task, stations from SIM_TRUTH, log, clean stop)."""
import json
import os
import sys

import helpers as H

sys.path.insert(0, os.path.join(H.BUILD, "lcmtypes", "python"))

from hetools import channels  # noqa: E402

# the touch station: the position skill bringing tool.bl onto target.tr (the skill tests' task)
TOUCH_TASK = """task touch
skill position
k1 2.0
tolerance_px 1.0
dwell 0.5
timeout 30
step touch_right
  p target.tr
  s tool.bl
"""


def write_config(d, port, plant_args="", tracker_args="", daemon_args=""):
    """config/system.ini as shipped (its staleness bounds included), on `port`, images on
    port + 1, with extra arguments for the plant, the tracker and the daemon."""
    with open(os.path.join(H.ROOT, "config", "system.ini")) as f:
        text = f.read()
    text = text.replace("port = 7667 ", f"port = {port} ").replace(
        "images_port = 7668 ", f"images_port = {port + 1} ")
    assert f"port = {port} " in text and f"images_port = {port + 1} " in text
    text = text.replace("args = --lcm-url {lcm_url} --set sim.images_lcm_url={images_url}",
                        "args = --lcm-url {lcm_url} --set sim.images_lcm_url={images_url} "
                        + plant_args)
    text = text.replace("args = --lcm-url {lcm_url} --set tracker.images_lcm_url={images_url}",
                        "args = --lcm-url {lcm_url} --set tracker.images_lcm_url={images_url} "
                        + tracker_args)
    text = text.replace("--set online.enabled=true", "--set online.enabled=true " + daemon_args)
    text = text.replace("foreign_check_s = 1.5", "foreign_check_s = 0.5")
    path = os.path.join(d, "system.ini")
    with open(path, "w") as f:
        f.write(text)
    return path


def demo(d, cfg, task_text, *extra, timeout=170):
    """Runs 'tools/handeye demo --strict' on cfg with the task; returns (CompletedProcess,
    summary dict)."""
    task = os.path.join(d, "test.task")
    with open(task, "w") as f:
        f.write(task_text)
    out = os.path.join(d, "out")
    r = H.handeye("demo", "--config", cfg, "--task", task, "--out", out, "--strict",
                  "--run-dir", os.path.join(d, "run"), *extra, timeout=timeout)
    with open(os.path.join(out, "summary.json")) as f:
        s = json.load(f)
    return r, s


def first_truth(log_path):
    """The first SIM_TRUTH of an LCM log (the geometry at the start), or None."""
    import lcm
    from handeye import sim_truth_t
    for ev in lcm.EventLog(log_path, "r"):
        if ev.channel == channels.SIM_TRUTH:
            return sim_truth_t.decode(ev.data)
    return None


def last_truth(log_path):
    """The last SIM_TRUTH of an LCM log (the arm at rest after DONE)."""
    import lcm
    from handeye import sim_truth_t
    last = None
    for ev in lcm.EventLog(log_path, "r"):
        if ev.channel == channels.SIM_TRUTH:
            last = ev.data
    return sim_truth_t.decode(last) if last is not None else None
