"""The supervisor's run directory: where 'up' writes, and 'down', 'status', 'proc' and the
LCM tools read.

    build/run/<YYYYmmdd-HHMMSS>/     one per 'tools/handeye up'
        supervisor.pid               pid of the running supervisor (removed when it exits)
        status.json                  the process table, rewritten every second
        (control socket)             a UNIX socket of JSON-line requests (status, start, stop, ...)
                                     at a short path derived from the run directory
                                     (control_socket_path), whatever the checkout's depth
        supervisor.log               the supervisor's own events
        NAME.log                     each child's stdout and stderr, one stamped line per line
    build/run/latest -> <YYYYmmdd-HHMMSS>
"""
import hashlib
import json
import os
import socket
import sys
import time

from hetools import paths

RUN_ROOT = os.path.join(paths.BUILD, "run")
LATEST = os.path.join(RUN_ROOT, "latest")
PID_FILE = "supervisor.pid"
STATUS_FILE = "status.json"
STALE_S = 3.0            # a status file older than this while the pid lives: supervisor stuck


def new_run_dir(explicit=None):
    """Creates the run directory: explicit, or build/run/<timestamp> (then 'latest' points at
    it). Returns its absolute path."""
    if explicit:
        d = os.path.abspath(explicit)
        os.makedirs(d, exist_ok=True)
    else:
        os.makedirs(RUN_ROOT, exist_ok=True)
        stamp = time.strftime("%Y%m%d-%H%M%S")
        d = os.path.join(RUN_ROOT, stamp)
        n = 1
        while os.path.exists(d):
            n += 1
            d = os.path.join(RUN_ROOT, f"{stamp}-{n}")
        os.makedirs(d)
    if os.path.dirname(d) == os.path.abspath(RUN_ROOT):
        tmp = LATEST + ".tmp"
        try:
            os.remove(tmp)
        except FileNotFoundError:
            pass
        os.symlink(os.path.basename(d), tmp)
        os.replace(tmp, LATEST)
    return d


def resolve(run_dir=None):
    """The run directory a client means: run_dir, or what build/run/latest points at."""
    return os.path.realpath(run_dir or LATEST)


def write_json(path, obj):
    """Writes obj as JSON atomically (readers never see a half-written file)."""
    tmp = f"{path}.{os.getpid()}.tmp"
    with open(tmp, "w") as f:
        json.dump(obj, f, indent=1)
        f.write("\n")
    os.replace(tmp, path)


def read_status(run_dir):
    """The last status.json of a run directory, or None."""
    try:
        with open(os.path.join(run_dir, STATUS_FILE)) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def supervisor_pid(run_dir):
    """The pid of the supervisor of run_dir if it is alive (and is a handeye supervisor), or
    None."""
    try:
        with open(os.path.join(run_dir, PID_FILE)) as f:
            pid = int(f.read().strip())
    except (OSError, ValueError):
        return None
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            cmd = f.read().replace(b"\0", b" ")
    except OSError:
        return None
    return pid if b"hetools" in cmd else None


def control_socket_path(run_dir):
    """The supervisor's control socket for run_dir: <runtime dir>/handeye-<uid>/<hash>.sock,
    the hash of the run directory's real path. A UNIX socket path holds at most 107 bytes, and a
    run directory under a deep checkout is longer than that; this path is short (about 50
    bytes) and the same for every tool that knows the run directory."""
    base = os.environ.get("XDG_RUNTIME_DIR") or "/tmp"
    if not os.path.isdir(base) or len(base) > 40:
        base = "/tmp"
    key = hashlib.sha1(os.path.realpath(run_dir).encode()).hexdigest()[:20]
    return os.path.join(base, f"handeye-{os.getuid()}", f"{key}.sock")


def control(run_dir, request, timeout=10.0):
    """Sends one JSON request to the supervisor of run_dir and returns its JSON reply.
    Raises OSError when no supervisor listens there."""
    path = control_socket_path(run_dir)
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    s.settimeout(timeout)
    try:
        s.connect(path)
        s.sendall((json.dumps(request) + "\n").encode())
        buf = b""
        while not buf.endswith(b"\n"):
            chunk = s.recv(65536)
            if not chunk:
                break
            buf += chunk
    finally:
        s.close()
    try:
        return json.loads(buf.decode())
    except ValueError:
        raise OSError(f"bad reply from the supervisor at {path}: {buf[:200]!r}") from None


def lcm_url(explicit=None):
    """The LCM URL the tools use: --lcm-url, else $LCM_DEFAULT_URL, else that of the running
    supervisor (build/run/latest), else the one config/system.ini gives (with recv_buf_size:
    a tool on the bus receives the images' datagrams too)."""
    if explicit:
        return explicit
    if os.environ.get("LCM_DEFAULT_URL"):
        return os.environ["LCM_DEFAULT_URL"]
    d = resolve()
    st = read_status(d)
    if st and supervisor_pid(d) and st.get("lcm_url_images"):
        return st["lcm_url_images"]
    from hetools import sysconfig
    try:
        return sysconfig.load().lcm_url_images
    except sysconfig.ConfigError as e:
        sys.exit(f"handeye: {e}")


def images_url(explicit=None, bus_url=None):
    """The LCM URL HANDEYE_IMAGES travel on (with recv_buf_size): explicit, else the running
    supervisor's images_url, else config/system.ini's ([lcm] images_port; 0 = the bus), else
    bus_url."""
    def with_buf(u):
        if u.startswith("udpm://") and "recv_buf_size" not in u:
            u += ("&" if "?" in u else "?") + "recv_buf_size=4194304"
        return u
    if explicit:
        return with_buf(explicit)
    d = resolve()
    st = read_status(d)
    if st and supervisor_pid(d) and st.get("images_url"):
        return with_buf(st["images_url"])
    from hetools import sysconfig
    try:
        return with_buf(sysconfig.load().images_url)
    except sysconfig.ConfigError:
        return with_buf(bus_url or lcm_url())


def channel_prefix():
    """The channel prefix of the running supervisor or of config/system.ini ('' if none)."""
    d = resolve()
    st = read_status(d)
    if st and supervisor_pid(d):
        return st.get("channel_prefix", "")
    from hetools import sysconfig
    try:
        return sysconfig.load().channel_prefix
    except sysconfig.ConfigError:
        return ""


COLUMNS = [("PROCESS", "name", 16), ("GROUP", "group", 8), ("PID", "pid", 7),
           ("STATE", "state", 12), ("RESTARTS", "restarts", 8), ("LAST EXIT", "last_exit", 14),
           ("HB AGE", "hb_age_s", 6), ("CPU%", "cpu_pct", 5), ("RSS MB", "rss_mb", 6),
           ("MESSAGE", "message", 0)]


HEALTH = {1: "WARN", 2: "ERROR"}


def _cell(key, v, p=None):
    if key == "state" and p and p.get("state") == "READY" and p.get("health") in HEALTH:
        return f"READY/{HEALTH[p['health']]}"       # the process says it is degraded
    if key == "message" and p and p.get("health") in HEALTH and p.get("detail"):
        return p["detail"]
    if v is None or v == "":
        return "-"
    if key in ("hb_age_s", "cpu_pct", "rss_mb"):
        return f"{v:.1f}"
    return str(v)


def render_table(status):
    """The process table of a status.json as text lines."""
    lines = []
    head = "  ".join(f"{t:<{w}}" if w else t for t, _, w in COLUMNS)
    lines.append(head)
    for p in status.get("processes", []):
        row = []
        for _, k, w in COLUMNS:
            c = _cell(k, p.get(k), p)
            if k == "name" and p.get("required"):
                c += "*"
            row.append(f"{c:<{w}}" if w else c)
        lines.append("  ".join(row).rstrip())
    return lines


def render(status, run_dir):
    """Header + table + footer for humans."""
    st = status.get("state", "?")
    age = time.time() - status.get("updated_utime", 0) / 1e6
    out = [f"handeye supervisor pid {status.get('supervisor_pid')}  |  {st}  |  "
           f"LCM {status.get('lcm_url')}  |  run dir {run_dir}"
           + (f"  |  status {age:.0f} s old" if age > STALE_S else "")]
    out += render_table(status)
    out.append("(* required)  logs: " + os.path.join(run_dir, "NAME.log"))
    return "\n".join(out)
