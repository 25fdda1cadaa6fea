"""config/system.ini: the supervisor's process table, the system's one LCM URL, and the host
checks that URL needs (../shared/FIELD-NOTES.md: rmem_max for recv_buf_size, a multicast route).

The file format is in docs/system.md; load() turns it into a SystemConfig and names file, line,
section and key on any error.
"""
import math
import os
import re
import shlex
import socket
import struct
import subprocess

from hetools import ini, paths

DEFAULT_CONFIG = os.path.join(paths.ROOT, "config", "system.ini")
POLICIES = ("always", "on-failure", "never")
NAME_RE = re.compile(r"^[A-Za-z0-9_.-]{1,40}$")

LCM_KEYS = {"address", "port", "ttl", "recv_buf_size", "channel_prefix", "images_port"}
SUPERVISOR_KEYS = {"ready_timeout_s", "hang_timeout_s", "stop_grace_s", "restart", "crash_limit",
                   "crash_window_s", "backoff_initial_s", "backoff_max_s", "backoff_reset_s",
                   "status_period_s", "foreign_check_s"}
# keys of [supervisor] that a [process.NAME] may override
PER_PROCESS = {"ready_timeout_s", "hang_timeout_s", "stop_grace_s", "restart", "crash_limit",
               "crash_window_s", "backoff_initial_s", "backoff_max_s", "backoff_reset_s"}
PROCESS_KEYS = {"command", "args", "env", "cwd", "order", "group", "images", "required",
                "heartbeat", "enabled", "wait_ready", "nice"} | PER_PROCESS


# [rates]: the rate keys of each program a system config runs (by its command's file name),
# and which rate each takes: 'feature' = feature_hz, the frame rate (images, arm state,
# features), 'control' = control_hz, the daemon's control rate. The daemon's staleness bound is
# in frame periods (safety.feature_stale_frames), so it follows feature_hz.
RATE_KEYS = {
    "handeye-plant": (("sim.image_hz", "feature"), ("sim.state_hz", "feature"),
                      ("sim.truth_hz", "feature")),
    "handeye-tracker": (("tracker.rate_hz", "feature"),),
    "handeyed": (("control.feature_rate_hz", "feature"), ("control.rate_hz", "control")),
}
MAX_RATE_HZ = 100
SCENE_SECTION_KEYS = ("file", "tracker", "plant")
RATE_SECTION_KEYS = {"feature_hz", "control_hz"}


class ConfigError(Exception):
    """A bad system config or override; the message names what was wrong."""


class NetError(Exception):
    """The host cannot carry the system's LCM traffic, and it could not be fixed."""


class Policy:
    """Timing and restart policy (the [supervisor] defaults, or a process's own)."""

    def __init__(self):
        self.ready_timeout_s = 10.0    # first HEARTBEAT within this after spawn, s
        self.hang_timeout_s = 3.0      # no HEARTBEAT for this long once ready: hung, s
        self.stop_grace_s = 3.0        # SIGTERM, then SIGKILL after this long, s
        self.restart = "on-failure"    # always | on-failure | never
        self.crash_limit = 5           # give up after this many failures ...
        self.crash_window_s = 60.0     # ... within this window, s
        self.backoff_initial_s = 0.5   # first restart delay, doubled per consecutive failure, s
        self.backoff_max_s = 8.0       # restart delay cap, s
        self.backoff_reset_s = 10.0    # ready this long: the failure streak is forgotten, s

    def copy(self):
        p = Policy()
        p.__dict__.update(self.__dict__)
        return p

    def read(self, sec, keys):
        f = ini.get_float
        for k in keys:
            if k not in sec.items:
                continue
            if k == "restart":
                self.restart = ini.get_choice(sec, k, self.restart, POLICIES)
            elif k == "crash_limit":
                self.crash_limit = ini.get_int(sec, k, self.crash_limit, 1, 1000)
            elif k == "stop_grace_s":
                self.stop_grace_s = f(sec, k, 0, 0.1, 60)
            elif k == "hang_timeout_s":
                self.hang_timeout_s = f(sec, k, 0, 0.5, 600)
            elif k == "ready_timeout_s":
                self.ready_timeout_s = f(sec, k, 0, 0.1, 600)
            else:
                setattr(self, k, f(sec, k, 0, 0.0, 3600))

    def backoff_s(self, streak):
        """Restart delay after the streak-th consecutive failure (streak >= 1), s."""
        return min(self.backoff_initial_s * (2.0 ** max(streak - 1, 0)), self.backoff_max_s)


class ProcessSpec:
    """One [process.NAME] section, with placeholders expanded."""

    def __init__(self, name):
        self.name = name
        self.argv = []            # command + args
        self.env = {}             # added to the supervisor's environment
        self.cwd = paths.ROOT
        self.order = 0
        self.index = 0            # position in the file (ties of order)
        self.group = ""
        self.images = False       # receives images: recv_buf_size goes into its URL
        self.required = True
        self.heartbeat = name     # HEARTBEAT.process it publishes; None = it does not
        self.enabled = True       # started by 'up' (else only by 'proc start')
        self.wait_ready = True    # the next process starts only once this one is ready
        self.nice = 0             # scheduling priority (nice value; < 0 needs root)
        self.lcm_url = ""
        self.policy = Policy()


class SystemConfig:
    def __init__(self):
        self.path = None
        self.address = "239.255.76.67"
        self.port = 7667
        self.ttl = 0
        self.recv_buf_size = 4194304
        self.images_port = 0       # HANDEYE_IMAGES on a port of their own (0 = on the bus)
        self.channel_prefix = ""
        self.status_period_s = 5.0
        self.foreign_check_s = 1.5
        self.policy = Policy()
        self.processes = []        # ProcessSpec, in start order
        self.rates = None          # {"feature": Hz, "control": Hz} of [rates], or None
        self.scene = {"file": "", "tracker": "", "plant": []}   # [scene]

    @property
    def lcm_url(self):
        """The URL of processes that do not receive images."""
        return lcm_url(self.address, self.port, self.ttl)

    @property
    def lcm_url_images(self):
        """The URL of image receivers (and of the tools' listeners, which share the socket
        traffic of the whole port): with recv_buf_size."""
        return lcm_url(self.address, self.port, self.ttl, self.recv_buf_size)

    @property
    def images_url(self):
        """The URL HANDEYE_IMAGES travel on: a port of their own ([lcm] images_port), so that
        only their receivers get 600 KB a frame, or the bus (images_port = 0)."""
        if not self.images_port or self.images_port == self.port:
            return self.lcm_url_images
        return lcm_url(self.address, self.images_port, self.ttl, self.recv_buf_size)

    def channel(self, base):
        return self.channel_prefix + base

    def needs_rmem(self):
        """recv_buf_size the host must allow (0 = none)."""
        return self.recv_buf_size


def lcm_url(address, port, ttl, recv_buf_size=0):
    url = f"udpm://{address}:{port}?ttl={ttl}"
    if recv_buf_size:
        url += f"&recv_buf_size={recv_buf_size}"
    return url


def split_override(text):
    """'process.handeyed.restart=never' -> ('process.handeyed', 'restart', 'never')."""
    if "=" not in text:
        raise ConfigError(f"--set {text}: expected SECTION.KEY=VALUE")
    lhs, value = text.split("=", 1)
    if "." not in lhs:
        raise ConfigError(f"--set {text}: expected SECTION.KEY=VALUE")
    section, key = lhs.rsplit(".", 1)
    if not section or not key:
        raise ConfigError(f"--set {text}: expected SECTION.KEY=VALUE")
    return section, key.strip(), value.strip()


def parse_rates(text):
    """'100/50' -> (100, 50): the feature (frame) rate and the control rate, Hz. Both are whole
    numbers in 1..MAX_RATE_HZ and the control rate is at most the feature rate (a cycle needs
    a fresh frame). Raises ConfigError naming what was wrong."""
    m = re.match(r"^\s*(\d+)\s*/\s*(\d+)\s*$", text or "")
    if not m:
        raise ConfigError(f"--rates {text}: expected FEATURE_HZ/CONTROL_HZ, e.g. 100/50")
    feature, control = int(m[1]), int(m[2])
    for what, v in (("feature", feature), ("control", control)):
        if not 1 <= v <= MAX_RATE_HZ:
            raise ConfigError(f"--rates {text}: the {what} rate {v} Hz is outside "
                              f"1..{MAX_RATE_HZ} Hz")
    if control > feature:
        raise ConfigError(f"--rates {text}: the control rate {control} Hz is above the feature "
                          f"rate {feature} Hz")
    return feature, control


def rate_overrides(feature_hz, control_hz):
    """The overrides of [rates] for load() or 'tools/handeye up --set' ('--rates F/C')."""
    return [f"rates.feature_hz={feature_hz}", f"rates.control_hz={control_hz}"]


def _apply_rates(cfg, s):
    """[rates]: appends '--set KEY=RATE' for each of RATE_KEYS to the args of every process
    that runs one of their programs. Raises IniError naming the key of a bad rate."""
    ini.check_keys(s, RATE_SECTION_KEYS)
    rate = {"feature": ini.get_int(s, "feature_hz", 20, 1, MAX_RATE_HZ),
            "control": ini.get_int(s, "control_hz", 10, 1, MAX_RATE_HZ)}
    if rate["control"] > rate["feature"]:
        raise s.error("control_hz", f"{rate['control']} Hz is above feature_hz "
                                    f"{rate['feature']} Hz (a control cycle needs a fresh frame)")
    cfg.rates = rate
    for p in cfg.processes:
        for key, which in RATE_KEYS.get(os.path.basename(p.argv[0]), ()):
            p.argv += ["--set", f"{key}={rate[which]}"]


def _apply_scene(cfg, s):
    """[scene]: the world the processes run: file (the plant's sim.scene), tracker (the
    tracker's --config), plant (blank-separated KEY=VALUE plant settings), appended to the
    args of the processes that run those programs. Paths are relative to the repository."""
    ini.check_keys(s, SCENE_SECTION_KEYS)
    plant = [f"sim.scene={ini.get_str(s, 'file', '')}"] if ini.get_str(s, "file", "") else []
    for kv in ini.get_str(s, "plant", "").split():
        if "=" not in kv or kv.startswith("="):
            raise s.error("plant", f"'{kv}' is not KEY=VALUE")
        plant.append(kv)
    tracker = ini.get_str(s, "tracker", "")
    cfg.scene = {"file": ini.get_str(s, "file", ""), "tracker": tracker, "plant": plant}
    daemon = []
    if cfg.scene["file"]:
        try:
            pts = scene_tool_points(os.path.join(paths.ROOT, cfg.scene["file"]))
        except OSError as e:
            raise s.error("file", f"{cfg.scene['file']}: {e.strerror}") from None
        daemon = (["--set", "online.offsets_mm=" + ",".join(f"{v:g}" for v in pts)] if pts
                  else ["--set", "online.enabled=false"])   # no tool plate: nothing to fit
    for p in cfg.processes:
        prog = os.path.basename(p.argv[0])
        if prog == "handeye-plant":
            for kv in plant:
                p.argv += ["--set", kv]
        elif prog == "handeye-tracker" and tracker:
            p.argv += ["--config", tracker]
        elif prog == "handeyed":
            p.argv += daemon


def _numbers(sec, key, n, default):
    text = ini.get_str(sec, key, "")
    if not text:
        return default
    try:
        v = [float(x) for x in text.replace(",", " ").split()]
    except ValueError:
        v = []
    if len(v) != n:
        raise sec.error(key, f"'{text}': expected {n} numbers")
    return v


def scene_tool_points(path):
    """The tool plate's corners bl, br, tr, tl in the tool frame (12 numbers, mm) of a scene
    file's [object.tool] held by the tool (its origin_mm the front face's centre, rpy_deg
    turned z·y·x as plant_sim does), or None when the scene has no such plate. This is the
    tool's model the daemon's online calibration needs (online.offsets_mm)."""
    sec = ini.load(path).get("object.tool")
    if sec is None or ini.get_str(sec, "attach", "world") != "tool":
        return None
    w = ini.get_float(sec, "width_mm", 0.0) / 2
    h = ini.get_float(sec, "height_mm", 0.0) / 2
    o = _numbers(sec, "origin_mm", 3, [0.0, 0.0, 0.0])
    r, p, y = (math.radians(a) for a in _numbers(sec, "rpy_deg", 3, [0.0, 0.0, 0.0]))
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    R = [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
         [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
         [-sp, cp * sr, cp * cr]]
    out = []
    for dy, dz in ((-w, -h), (w, -h), (w, h), (-w, h)):
        out += [round(o[i] + R[i][1] * dy + R[i][2] * dz, 4) for i in range(3)]
    return out


def task_world(text):
    """The world a task file is written for, from its header lines 'scene FILE', 'tracker
    FILE', 'plant KEY VALUE' (the daemon's task language): [scene] overrides for load()."""
    out, plant = [], []
    for line in text.splitlines():
        w = line.split("#", 1)[0].replace("=", " ").split()
        if not w:
            continue
        if w[0] == "step":
            break
        if w[0] == "scene" and len(w) == 2:
            out.append(f"scene.file={w[1]}")
        elif w[0] == "tracker" and len(w) == 2:
            out.append(f"scene.tracker={w[1]}")
        elif w[0] == "plant" and len(w) == 3:
            plant.append(f"{w[1]}={w[2]}")
    return out + ([f"scene.plant={' '.join(plant)}"] if plant else [])


def load(path=None, overrides=(), port=None, run_dir=""):
    """Loads the system config. overrides: 'SECTION.KEY=VALUE' strings applied over the file;
    port: the LCM port to use instead of the file's. Raises ConfigError."""
    path = path or DEFAULT_CONFIG
    try:
        secs = ini.load(path)
        for o in overrides:
            sname, key, value = split_override(o)
            sec = secs.get(sname)
            if sec is None:
                sec = secs[sname] = ini.Section("--set", sname, 0)
            sec.items[key] = ini.Value(value, 0)
        return _build(path, secs, port, run_dir)
    except ini.IniError as e:
        raise ConfigError(str(e)) from None


def _build(path, secs, port, run_dir):
    cfg = SystemConfig()
    cfg.path = path
    if "lcm" in secs:
        s = secs["lcm"]
        ini.check_keys(s, LCM_KEYS)
        cfg.address = ini.get_str(s, "address", cfg.address)
        try:
            a = socket.inet_aton(cfg.address)
        except OSError:
            raise s.error("address", f"'{cfg.address}' is not an IPv4 address") from None
        if not 224 <= a[0] <= 239:
            raise s.error("address", f"{cfg.address} is not a multicast address (224-239.x.x.x)")
        cfg.port = ini.get_int(s, "port", cfg.port, 1024, 65535)
        cfg.ttl = ini.get_int(s, "ttl", cfg.ttl, 0, 255)
        cfg.recv_buf_size = ini.get_int(s, "recv_buf_size", cfg.recv_buf_size, 0, 1 << 30)
        cfg.images_port = ini.get_int(s, "images_port", 0, 0, 65535)
        if cfg.images_port and cfg.images_port < 1024:
            raise s.error("images_port", f"{cfg.images_port}: must be 0 (the bus) or in 1024..65535")
        cfg.channel_prefix = ini.get_str(s, "channel_prefix", "")
        if not re.match(r"^[A-Za-z0-9_]{0,32}$", cfg.channel_prefix):
            raise s.error("channel_prefix", "must be at most 32 characters of [A-Za-z0-9_]")
    if port is not None:
        if not 1024 <= port <= 65535:
            raise ConfigError(f"--port {port}: must be in 1024..65535")
        if cfg.images_port and cfg.images_port != cfg.port:
            # the images port keeps its offset from the bus port: two systems on two ports
            # never share an images port by accident
            moved = cfg.images_port - cfg.port + port
            if not 1024 <= moved <= 65535:
                raise ConfigError(f"--port {port}: the images port ({cfg.images_port} - "
                                  f"{cfg.port} + {port}) would be outside 1024..65535")
            cfg.images_port = moved
        cfg.port = port
    if "supervisor" in secs:
        s = secs["supervisor"]
        ini.check_keys(s, SUPERVISOR_KEYS)
        cfg.policy.read(s, PER_PROCESS)
        cfg.status_period_s = ini.get_float(s, "status_period_s", cfg.status_period_s, 0.5, 3600)
        cfg.foreign_check_s = ini.get_float(s, "foreign_check_s", cfg.foreign_check_s, 0, 30)
    subst = {"root": paths.ROOT, "build": paths.BUILD, "bin": paths.BIN,
             "config_dir": os.path.dirname(os.path.abspath(path)), "run_dir": run_dir}
    for idx, (name, s) in enumerate(secs.items()):
        if name in ("lcm", "supervisor", "rates", "scene"):
            continue
        if not name.startswith("process."):
            raise ini.IniError(f"{s.path}:{s.line}: unknown section [{name}] "
                               "(known: [lcm], [supervisor], [rates], [scene], [process.NAME])")
        cfg.processes.append(_process(cfg, name[len("process."):], s, idx, subst))
    if not cfg.processes:
        raise ConfigError(f"{path}: no [process.NAME] section: nothing to supervise")
    cfg.processes.sort(key=lambda p: (p.order, p.index))
    if "rates" in secs:
        _apply_rates(cfg, secs["rates"])
    if "scene" in secs:
        _apply_scene(cfg, secs["scene"])
    return cfg


def _process(cfg, name, s, idx, subst):
    if not NAME_RE.match(name):
        raise ini.IniError(f"{s.path}:{s.line}: [{s.name}]: process name '{name}' must be "
                           "1-40 characters of [A-Za-z0-9_.-]")
    ini.check_keys(s, PROCESS_KEYS)
    p = ProcessSpec(name)
    p.index = idx
    p.order = ini.get_int(s, "order", 0, -1000, 1000)
    p.group = ini.get_str(s, "group", "")
    p.images = ini.get_bool(s, "images", False)
    p.required = ini.get_bool(s, "required", True)
    p.enabled = ini.get_bool(s, "enabled", True)
    p.wait_ready = ini.get_bool(s, "wait_ready", True)
    p.nice = ini.get_int(s, "nice", 0, -20, 19)
    hb = ini.get_str(s, "heartbeat", name)
    p.heartbeat = None if hb.lower() == "none" else hb
    p.policy = cfg.policy.copy()
    p.policy.read(s, PER_PROCESS)
    p.lcm_url = cfg.lcm_url_images if p.images else cfg.lcm_url
    sub = dict(subst, lcm_url=p.lcm_url, images_url=cfg.images_url, name=name)

    def expand(key, text):
        try:
            return text.format_map(sub)
        except KeyError as e:
            raise s.error(key, f"unknown placeholder {{{e.args[0]}}} "
                               f"(known: {', '.join('{%s}' % k for k in sorted(sub))})") from None
        except (ValueError, IndexError) as e:
            raise s.error(key, f"bad placeholder syntax: {e} (write {{{{ }}}} for braces)") \
                from None

    def words(key):
        try:
            return shlex.split(expand(key, ini.get_str(s, key, "")))
        except ValueError as e:
            raise s.error(key, f"cannot split into words: {e}") from None

    if "command" not in s.items or not ini.get_str(s, "command", "").strip():
        raise s.error("command", "missing: the executable to run")
    cmd = words("command")
    p.argv = cmd + words("args")
    for w in words("env"):
        k, eq, v = w.partition("=")
        if not eq or not re.match(r"^[A-Za-z_][A-Za-z0-9_]*$", k):
            raise s.error("env", f"'{w}' is not NAME=VALUE")
        p.env[k] = v
    p.cwd = expand("cwd", ini.get_str(s, "cwd", "{root}"))
    return p


def check_executables(cfg, only=None):
    """Raises ConfigError naming the first process whose command is not an executable file."""
    for p in cfg.processes:
        if only is not None and p.name not in only:
            continue
        exe = p.argv[0]
        if os.sep not in exe:
            continue        # looked up on PATH at spawn time
        if not (os.path.isfile(exe) and os.access(exe, os.X_OK)):
            hint = " (run 'make' first)" if exe.startswith(paths.BUILD) else ""
            raise ConfigError(f"{cfg.path}: [process.{p.name}] command: {exe} is not an "
                              f"executable file{hint}")


# ---- host checks (FIELD-NOTES) -----------------------------------------------------------

RMEM_MAX = "/proc/sys/net/core/rmem_max"
ROUTE = "/proc/net/route"


def check_rmem(required, path=RMEM_MAX, is_root=None, log=print):
    """net.core.rmem_max must allow a socket buffer of `required` bytes. If it is smaller and we
    are root, raise it to max(2 * required, 8388608); otherwise raise NetError saying what to do.
    Returns the value in force afterwards."""
    if required <= 0:
        return None
    try:
        with open(path) as f:
            cur = int(f.read().split()[0])
    except (OSError, ValueError, IndexError) as e:
        raise NetError(f"cannot read net.core.rmem_max from {path}: {e}") from None
    if cur >= required:
        return cur
    want = max(2 * required, 8388608)
    fix = (f"net.core.rmem_max is {cur}, below recv_buf_size={required} of the LCM URL "
           f"(images would be lost): run 'sysctl -w net.core.rmem_max={want}' as root, or lower "
           "[lcm] recv_buf_size")
    if is_root is None:
        is_root = os.geteuid() == 0
    if not is_root:
        raise NetError(fix)
    try:
        with open(path, "w") as f:
            f.write(f"{want}\n")
        with open(path) as f:
            now = int(f.read().split()[0])
    except (OSError, ValueError, IndexError) as e:
        raise NetError(f"{fix} (writing {path} as root failed: {e})") from None
    if now < required:
        raise NetError(f"{fix} (wrote {want} to {path}, but it reads {now})")
    log(f"raised net.core.rmem_max from {cur} to {now} for recv_buf_size={required}")
    return now


def routes(path=ROUTE):
    """IPv4 routes of the main table as (iface, dest, mask) integers in host order."""
    out = []
    with open(path) as f:
        next(f, None)
        for line in f:
            w = line.split()
            if len(w) < 8:
                continue
            # /proc/net/route prints the network-order u32 as hex of a little-endian host:
            # reading those bytes as little-endian gives the address in host order
            dest = struct.unpack("<I", bytes.fromhex(w[1]))[0]
            mask = struct.unpack("<I", bytes.fromhex(w[7]))[0]
            out.append((w[0], dest, mask))
    return out


def has_route(group, table):
    g = struct.unpack("!I", socket.inet_aton(group))[0]
    return any((g & mask) == dest for _, dest, mask in table)


MCAST_FIX = ["ip link set lo up", "ip link set lo multicast on", "ip route add 224.0.0.0/4 dev lo"]


def check_multicast_route(group, path=ROUTE, is_root=None, run=None, log=print):
    """LCM udpm cannot start without a route for its group (no default route: e.g. a fresh
    network namespace). If there is none and we are root, add one through lo; else NetError."""
    try:
        table = routes(path)
    except OSError as e:
        raise NetError(f"cannot read the routing table {path}: {e}") from None
    if has_route(group, table):
        return False
    fix = (f"no route for the LCM multicast group {group} (no default route): run as root "
           + "; ".join(f"'{c}'" for c in MCAST_FIX))
    if is_root is None:
        is_root = os.geteuid() == 0
    if not is_root:
        raise NetError(fix)
    run = run or (lambda argv: subprocess.run(argv, capture_output=True, text=True))
    for c in MCAST_FIX:
        r = run(c.split())
        if r.returncode != 0 and "File exists" not in (r.stderr or ""):
            raise NetError(f"{fix} ('{c}' failed: {(r.stderr or '').strip()})")
    if not has_route(group, routes(path)):
        raise NetError(f"{fix} (added it, but the routing table still has no route)")
    log(f"added the multicast route 224.0.0.0/4 dev lo for {group} (there was no default route)")
    return True
