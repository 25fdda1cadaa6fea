"""Shared by the system tests: paths, temporary run directories, configs, waiting."""
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import time

ROOT = os.environ.get("HANDEYE_ROOT") or os.path.abspath(os.path.join(os.path.dirname(__file__),
                                                                        "..", ".."))
BUILD = os.environ.get("HANDEYE_BUILD") or os.path.join(ROOT, "build")
PY = os.path.join(ROOT, ".venv", "bin", "python")
HANDEYE = os.path.join(ROOT, "tools", "handeye")
FAKE = os.path.join(ROOT, "test", "system", "fake_proc.py")
sys.path.insert(0, os.path.join(ROOT, "tools"))
sys.path.insert(0, os.path.join(BUILD, "lcmtypes", "python"))

from hetools import channels  # noqa: E402

# one stamped line per output line: 2026-12-12T20:56:44.451Z NAME[PID] STREAM: text
LOG_LINE = re.compile(r"^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z (?P<name>[A-Za-z0-9_.-]+)"
                      r"\[(?P<pid>\d+|-)\] (?P<stream>out|err|supervisor): ")


def url(port, images=False):
    u = f"udpm://239.255.76.67:{port}?ttl=0"
    return u + "&recv_buf_size=4194304" if images else u


def tmpdir(name, length=0):
    """A fresh directory under build/test/sys; with length, nested so that its absolute path
    is at least that many characters (users' checkouts are deep: a UNIX socket path holds only
    107 bytes)."""
    base = os.path.join(BUILD, "test", "sys")
    os.makedirs(base, exist_ok=True)
    d = tempfile.mkdtemp(prefix=name + "-", dir=base)
    while len(d) < length:
        d = os.path.join(d, "a-deep-checkout-directory"[:max(1, min(25, length - len(d) - 1))])
    os.makedirs(d, exist_ok=True)
    return d


def env():
    e = dict(os.environ)
    e["HANDEYE_ROOT"] = ROOT
    e["HANDEYE_BUILD"] = BUILD
    e.pop("LCM_DEFAULT_URL", None)
    return e


def write_config(d, port, processes, supervisor=None):
    """processes: list of (name, dict of keys). Returns the path."""
    sup = {"ready_timeout_s": 5, "hang_timeout_s": 3, "stop_grace_s": 1, "crash_limit": 3,
           "crash_window_s": 30, "backoff_initial_s": 0.2, "backoff_max_s": 1,
           "status_period_s": 1, "foreign_check_s": 0.5}
    sup.update(supervisor or {})
    lines = ["[lcm]", f"port = {port}", "ttl = 0", "", "[supervisor]"]
    lines += [f"{k} = {v}" for k, v in sup.items()]
    for name, keys in processes:
        lines += ["", f"[process.{name}]"] + [f"{k} = {v}" for k, v in keys.items()]
    path = os.path.join(d, "system.ini")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    return path


def fake(name, *args):
    """command/args keys of a fake_proc.py process."""
    return {"command": PY, "args": " ".join([FAKE, "--name", name] + list(args))}


def stubs():
    return [("handeye-plant", {"command": "{bin}/handeye-plant", "args": "--lcm-url {lcm_url}",
                               "order": 10, "group": "sim", "images": "true",
                               "restart": "always"}),
            ("handeye-tracker", {"command": "{bin}/handeye-tracker",
                                 "args": "--lcm-url {lcm_url}", "order": 20, "group": "vision",
                                 "images": "true", "restart": "always"}),
            ("handeyed", {"command": "{bin}/handeyed", "args": "--lcm-url {lcm_url}",
                          "order": 30, "group": "control", "images": "true",
                          "restart": "always"})]


def up(cfg, run_dir, *extra):
    """Starts 'tools/handeye up' in its own process group; stdout+stderr to run_dir/up.out."""
    out = open(os.path.join(run_dir, "up.out"), "w")
    p = subprocess.Popen([HANDEYE, "up", "--config", cfg, "--run-dir", run_dir] + list(extra),
                         stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                         env=env(), start_new_session=True)
    out.close()
    return p


def handeye(*args, timeout=60, check=False):
    r = subprocess.run([HANDEYE] + list(args), capture_output=True, text=True, env=env(),
                       timeout=timeout)
    if check and r.returncode != 0:
        raise AssertionError(f"tools/handeye {' '.join(args)} exited {r.returncode}:\n"
                             f"{r.stdout}\n{r.stderr}")
    return r


def status(run_dir):
    try:
        with open(os.path.join(run_dir, "status.json")) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def proc(st, name):
    for p in st["processes"]:
        if p["name"] == name:
            return p
    raise KeyError(name)


def wait_for(pred, timeout, what, interval=0.1):
    end = time.monotonic() + timeout
    last = None
    while time.monotonic() < end:
        last = pred()
        if last:
            return last
        time.sleep(interval)
    raise AssertionError(f"timed out after {timeout} s waiting for {what} (last: {last!r})")


def alive(pid):
    """True if pid exists and is not a zombie."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            s = f.read()
    except OSError:
        return False
    return s[s.rfind(")") + 2] != "Z"


def group_alive(pgid):
    try:
        os.killpg(pgid, 0)
        return True
    except ProcessLookupError:
        return False


def read_log(run_dir, name):
    with open(os.path.join(run_dir, name + ".log")) as f:
        return f.read().splitlines()


def text(path):
    with open(path) as f:
        return f.read()


def stop_group(p, timeout=10):
    """Ends a process started with start_new_session: SIGTERM to its group, SIGKILL after
    timeout s."""
    if p.poll() is None:
        os.killpg(p.pid, signal.SIGTERM)
        try:
            p.wait(timeout)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()


def start_plant(d, port, images_port):
    """handeye-plant on the bus of port, its images on images_port; output to d/plant.log."""
    log = open(os.path.join(d, "plant.log"), "w")
    p = subprocess.Popen([os.path.join(BUILD, "bin", "handeye-plant"), "--lcm-url", url(port),
                          "--set", f"sim.images_lcm_url={url(images_port)}"],
                         stdout=log, stderr=subprocess.STDOUT, cwd=ROOT, start_new_session=True)
    log.close()
    return p


def serve(lc, seconds, until=None, each=None):
    """Handles LCM instance lc for up to `seconds` (20 ms waits), calling each() after every
    wait; returns True as soon as until() is true, False at the end."""
    import select
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        r, _, _ = select.select([lc.fileno()], [], [], 0.02)
        if r:
            lc.handle()
        if each:
            each()
        if until and until():
            return True
    return False


def stop(p, sig=signal.SIGTERM, timeout=20):
    """Signals the supervisor and waits; kills its group if it hangs (a test failure)."""
    if p.poll() is None:
        p.send_signal(sig)
        try:
            p.wait(timeout)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
            raise AssertionError(f"supervisor did not exit within {timeout} s of {sig}")
    return p.returncode


def ack(lc, cmd, process, channel, result=0, message=""):
    """Answers a decoded command (skill_request_t, tracker_command_t, sim_control_t) on
    HANDEYE_ACK as its receiver would (hetools.command waits for this)."""
    from handeye import ack_t
    a = ack_t()
    a.utime = int(time.time() * 1e6)
    a.process, a.channel = process, channel
    a.sender, a.seq, a.result, a.message = cmd.sender, cmd.seq, result, message
    lc.publish(channels.ACK, a.encode())

