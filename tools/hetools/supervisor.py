"""tools/handeye up: start the handeye processes of config/system.ini and keep them up.

The supervisor runs in the foreground. It gives every child one LCM URL (--lcm-url {lcm_url}
and $LCM_DEFAULT_URL), checks the host for it (net.core.rmem_max, a multicast route), starts the
processes in order, each once the previous one is ready (its first HEARTBEAT, from its own pid or
process group), writes each child's stdout and stderr to <run dir>/NAME.log with a time stamp and
the name on every line, restarts a crashed or hung child (no HEARTBEAT for hang_timeout_s) with
exponential backoff, gives up on a crash loop (crash_limit failures within crash_window_s), and
shows the process table (redrawn on a terminal, periodic lines otherwise). Ctrl-C or SIGTERM
stops the children in reverse order: SIGTERM to the process group, then SIGKILL of the group
and every descendant after the grace period. --headless exits 1 when a required process cannot
be kept up. 'tools/handeye down|status|proc' talk to it through its run directory.
"""
import argparse
import collections
import ctypes
import fcntl
import json
import os
import select
import signal
import socket
import subprocess
import sys
import time

from hetools import channels, paths, rundir, sysconfig

EXIT_OK, EXIT_REQUIRED, EXIT_CONFIG, EXIT_HOST = 0, 1, 2, 3

STOPPED, STARTING, READY, STOPPING = "STOPPED", "STARTING", "READY", "STOPPING"
BACKOFF, FAILED, EXITED = "BACKOFF", "FAILED", "EXITED"
DOWN_STATES = (STOPPED, FAILED, EXITED)

PR_SET_PDEATHSIG, PR_SET_CHILD_SUBREAPER = 1, 36
_libc = ctypes.CDLL(None, use_errno=True)
_CLK_TCK = os.sysconf("SC_CLK_TCK")
_PAGE = os.sysconf("SC_PAGE_SIZE")


def _child_setup(nice=0):
    # runs in the child between fork and exec: die with the supervisor (SIGTERM, so the daemon
    # still gets to command zero velocity)
    _libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
    if nice:
        try:
            os.setpriority(os.PRIO_PROCESS, 0, nice)
        except OSError:
            pass            # not permitted (not root): the default priority (noted at start)


def _stamp(t=None):
    t = time.time() if t is None else t
    return time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime(t)) + f".{int(t * 1000) % 1000:03d}Z"


def describe_exit(rc):
    """Popen returncode -> 'exit 3' / 'SIGKILL'."""
    if rc is None:
        return ""
    if rc < 0:
        try:
            return signal.Signals(-rc).name
        except ValueError:
            return f"signal {-rc}"
    return f"exit {rc}"


def proc_table():
    """Every process of the host: pid -> (ppid, pgid, cpu ticks, rss pages, comm)."""
    out = {}
    for e in os.listdir("/proc"):
        if not e.isdigit():
            continue
        try:
            with open(f"/proc/{e}/stat", "rb") as f:
                s = f.read().decode(errors="replace")
        except OSError:
            continue
        r = s.rfind(")")
        comm = s[s.find("(") + 1:r]
        w = s[r + 2:].split()
        # fields after comm: state ppid pgrp session tty tpgid flags minflt cminflt majflt
        # cmajflt utime stime ... rss is field 24 (index 21 here)
        try:
            out[int(e)] = (int(w[1]), int(w[2]), int(w[11]) + int(w[12]), int(w[21]), comm)
        except (IndexError, ValueError):
            continue
    return out


def descendants(table, root):
    kids = collections.defaultdict(list)
    for pid, (ppid, *_rest) in table.items():
        kids[ppid].append(pid)
    out, todo = [], [root]
    while todo:
        for k in kids.get(todo.pop(), []):
            out.append(k)
            todo.append(k)
    return out


class Child:
    """One supervised process and its state."""

    def __init__(self, spec, log_path):
        self.spec = spec
        self.state = STOPPED
        self.popen = None
        self.pid = None
        self.log_path = log_path
        self.log = open(log_path, "a", buffering=1, encoding="utf-8", errors="replace")
        self.bufs = {}                # fd -> [stream name, pending bytes, file object]
        self.restarts = 0             # restarts by the supervisor (policy, hang, user)
        self.failures = collections.deque()   # monotonic times of failures in the window
        self.streak = 0               # consecutive failures (backoff exponent)
        self.backoff_s = None         # the restart delay chosen at the last failure, s
        self.last_exit = ""
        self.message = ""
        self.stop_intent = None       # why it is being stopped: stop|restart|hang|notready|shutdown
        self.t_start = self.t_ready = self.t_hb = self.t_stop = self.t_kill = self.t_restart = 0.0
        self.hb_health = None
        self.hb_detail = ""
        self.cpu_ticks_prev = None
        self.cpu_t_prev = 0.0
        self.cpu_pct = None
        self.cpu_s_total = 0.0        # CPU seconds of finished incarnations
        self.cpu_s_cur = 0.0
        self.rss_mb = None
        self.uptime_s_total = 0.0

    @property
    def running(self):
        return self.popen is not None

    def write_line(self, stream, text, pid=None):
        self.log.write(f"{_stamp()} {self.spec.name}[{pid or self.pid or '-'}] {stream}: {text}\n")


class Supervisor:
    def __init__(self, cfg, run_dir, headless=False, echo=False, only=None, duration=None,
                 out=sys.stdout):
        self.cfg = cfg
        self.run_dir = run_dir
        self.headless = headless
        self.echo = echo
        self.duration = duration
        self.out = out
        self.tty = (not headless) and (not echo) and out.isatty()
        self.children = [Child(p, os.path.join(run_dir, p.name + ".log")) for p in cfg.processes]
        if only is not None:
            for c in self.children:
                c.spec.enabled = c.spec.name in only
        self.by_fd = {}
        self.seq = [c for c in self.children if c.spec.enabled]
        self.seq_i = 0
        self.order = []               # children in the order they were first started
        self.shutting_down = False
        self.shutdown_reason = ""
        self.exit_code = EXIT_OK
        self.kill_now = False
        self.pending_signal = None
        self.events = collections.deque(maxlen=10)
        self.foreign = set()
        self.our_pids = set()         # every pid we ever started (late heartbeats are ours)
        self.t0 = time.monotonic()
        self.t_status = self.t_display = self.t_proc = 0.0
        self.dirty = True
        self.hb_rejected = 0
        self.lcm_error = None         # the first LCM receive error, if any
        self.slog = open(os.path.join(run_dir, "supervisor.log"), "a", buffering=1)
        self.lc = None
        self.sock = None
        self.sock_path = None
        self.sig_r = None

    # ---- events ----------------------------------------------------------------------------
    def event(self, text, level="info"):
        line = f"{_stamp()} supervisor {level}: {text}"
        self.slog.write(line + "\n")
        self.events.append(line)
        if not self.tty:
            self.say(line)
        self.dirty = True

    def say(self, text):
        """Writes to the console; a closed terminal or pipe (SIGHUP, '| head') is not fatal:
        everything still goes to the log files."""
        if self.out is None:
            return
        try:
            self.out.write(text + ("\n" if not text.endswith("\n") else ""))
            self.out.flush()
        except (OSError, ValueError):
            self.out = None

    # ---- setup -----------------------------------------------------------------------------
    def setup(self):
        """Host checks, LCM, signals, control socket, pid file. Returns an exit code or None."""
        cfg = self.cfg
        try:
            sysconfig.check_rmem(cfg.needs_rmem(), log=self.event)
            sysconfig.check_multicast_route(cfg.address, log=self.event)
        except sysconfig.NetError as e:
            self.event(f"host check failed: {e}", "error")
            return EXIT_HOST
        import lcm
        paths.use_types()
        from handeye import heartbeat_t
        self.heartbeat_t = heartbeat_t
        try:
            self.lc = lcm.LCM(cfg.lcm_url_images)
        except Exception as e:    # the binding raises a bare RuntimeError
            self.event(f"cannot join LCM at {cfg.lcm_url_images}: {e}", "error")
            return EXIT_HOST
        self.lc.subscribe(cfg.channel(channels.HEARTBEAT), self.on_heartbeat)
        # signals: handlers set flags; the wakeup fd breaks select()
        r, w = os.pipe()
        for fd in (r, w):
            fcntl.fcntl(fd, fcntl.F_SETFL, fcntl.fcntl(fd, fcntl.F_GETFL) | os.O_NONBLOCK)
        self.sig_r = r
        signal.set_wakeup_fd(w)
        for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
            signal.signal(s, self.on_signal)
        signal.signal(signal.SIGCHLD, lambda *_: None)
        # orphaned descendants of a child are re-parented to us, so none escapes the stop
        _libc.prctl(PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0)
        sock_path = self.sock_path = rundir.control_socket_path(self.run_dir)
        try:
            os.makedirs(os.path.dirname(sock_path), mode=0o700, exist_ok=True)
            os.remove(sock_path)
        except FileNotFoundError:
            pass
        except OSError as e:
            self.event(f"cannot prepare the control socket {sock_path}: {e.strerror}", "error")
            return EXIT_CONFIG
        self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            self.sock.bind(sock_path)
        except OSError as e:
            self.event(f"cannot bind the control socket {sock_path}: {e.strerror}", "error")
            return EXIT_CONFIG
        self.sock.listen(8)
        self.sock.setblocking(False)
        with open(os.path.join(self.run_dir, rundir.PID_FILE), "w") as f:
            f.write(f"{os.getpid()}\n")
        self.event(f"supervisor pid {os.getpid()}, run dir {self.run_dir}, LCM {cfg.lcm_url} "
                   f"(image receivers: {cfg.lcm_url_images}; HANDEYE_IMAGES on {cfg.images_url})")
        return None

    def check_foreign(self, seconds):
        """Listens for heartbeats of another system on our bus before starting anything."""
        end = time.monotonic() + seconds
        while time.monotonic() < end and not self.pending_signal:
            self.lc.handle_timeout(100)
        return sorted(self.foreign)

    # ---- LCM -------------------------------------------------------------------------------
    def on_heartbeat(self, channel, data):
        try:
            hb = self.heartbeat_t.decode(data)
        except Exception:          # malformed: counted, ignored
            self.hb_rejected += 1
            return
        now = time.monotonic()
        for c in self.children:
            if not c.running or c.spec.heartbeat != hb.process:
                continue
            if hb.pid != c.pid:
                try:
                    if os.getpgid(hb.pid) != c.pid:
                        continue
                except OSError:
                    continue
            c.t_hb = now
            c.hb_health = hb.health
            c.hb_detail = hb.detail
            if c.state == STARTING:
                c.state = READY
                c.t_ready = now
                c.message = f"ready in {now - c.t_start:.1f} s"
                self.event(f"{c.spec.name} pid {c.pid} ready ({c.message})")
            return
        key = (hb.process, hb.pid)
        if key not in self.foreign and hb.pid not in self.our_pids:
            self.foreign.add(key)
            if self.order:
                self.event(f"heartbeat from '{hb.process}' pid {hb.pid}, which is not one of "
                           "ours: another system on this LCM bus?", "warn")

    def on_signal(self, signum, _frame):
        # only flags here: the loop does the work (no I/O inside a signal handler)
        if self.shutting_down or self.pending_signal:
            if signum == signal.SIGINT:
                self.kill_now = True
            return
        self.pending_signal = signal.Signals(signum).name

    # ---- child lifecycle --------------------------------------------------------------------
    def spawn(self, c):
        spec = c.spec
        env = dict(os.environ)
        env.update({"LCM_DEFAULT_URL": spec.lcm_url, "PYTHONUNBUFFERED": "1",
                    "HANDEYE_ROOT": paths.ROOT, "HANDEYE_BUILD": paths.BUILD,
                    "HANDEYE_PROCESS": spec.name, "HANDEYE_RUN_DIR": self.run_dir})
        env.update(spec.env)
        now = time.monotonic()
        try:
            p = subprocess.Popen(spec.argv, cwd=spec.cwd, env=env, stdin=subprocess.DEVNULL,
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                 process_group=0, close_fds=True,
                                 preexec_fn=lambda n=spec.nice: _child_setup(n))
        except OSError as e:
            c.last_exit = "cannot start"
            c.write_line("supervisor", f"cannot start {spec.argv[0]}: {e}")
            self.event(f"{spec.name}: cannot start {spec.argv[0]}: {e.strerror}", "error")
            self.failed(c, f"cannot start: {e.strerror}", now)
            return
        c.popen, c.pid = p, p.pid
        self.our_pids.add(p.pid)
        if spec.nice:
            try:
                got = os.getpriority(os.PRIO_PROCESS, p.pid)
            except OSError:
                got = None
            if got is not None and got != spec.nice:
                self.event(f"{spec.name}: nice {spec.nice} not permitted (runs at {got}; needs "
                           "root or CAP_SYS_NICE)", "warn")
        c.state, c.t_start, c.t_hb, c.stop_intent = STARTING, now, 0.0, None
        c.cpu_ticks_prev, c.cpu_s_cur, c.rss_mb, c.cpu_pct = None, 0.0, None, None
        c.hb_health, c.hb_detail = None, ""
        c.message = "waiting for the first heartbeat" if spec.heartbeat else "started"
        for stream, f in (("out", p.stdout), ("err", p.stderr)):
            fd = f.fileno()
            os.set_blocking(fd, False)
            c.bufs[fd] = [stream, b"", f]
            self.by_fd[fd] = c
        if c not in self.order:
            self.order.append(c)
        c.write_line("supervisor", "started: " + " ".join(spec.argv))
        self.event(f"{spec.name} started, pid {c.pid}")

    def begin_stop(self, c, intent, why=""):
        if not c.running:
            if intent in ("stop", "shutdown"):
                c.state = STOPPED
                c.message = "stopped"
            return
        if c.state == STOPPING:
            c.stop_intent = intent if intent in ("shutdown", "stop") else c.stop_intent
            return
        c.stop_intent = intent
        c.state = STOPPING
        c.t_stop = time.monotonic()
        c.t_kill = 0.0
        if why:
            c.message = why
        c.write_line("supervisor", f"stopping ({intent}{': ' + why if why else ''}): SIGTERM")
        self.event(f"stopping {c.spec.name} pid {c.pid} ({why or intent}): SIGTERM, "
                   f"SIGKILL after {c.spec.policy.stop_grace_s:g} s")
        try:
            os.killpg(c.pid, signal.SIGTERM)
        except ProcessLookupError:
            pass

    def kill_tree(self, c):
        """SIGKILL of the child's process group and of every descendant (also those that left
        the group)."""
        table = proc_table()
        victims = set(descendants(table, c.pid)) if c.pid else set()
        victims |= {pid for pid, v in table.items() if v[1] == c.pid}
        for pid in victims:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        try:
            os.killpg(c.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        return victims

    def on_exit(self, c, rc, now):
        self.drain(c, final=True)
        for fd in list(c.bufs):     # a descendant may still hold the pipe: stop reading it
            self.close_stream(c, fd)
        # whatever the dead child left in its process group goes with it
        left = self.kill_tree(c)
        left.discard(c.pid)
        c.cpu_s_total += c.cpu_s_cur
        c.cpu_s_cur = 0.0
        if c.t_ready:
            c.uptime_s_total += now - c.t_start
        c.last_exit = describe_exit(rc)
        c.write_line("supervisor", f"pid {c.pid} ended: {c.last_exit}"
                     + (f"; killed its leftover processes {sorted(left)}" if left else ""))
        intent, pid = c.stop_intent, c.pid
        c.popen, c.stop_intent, c.pid = None, None, None
        c.cpu_pct, c.rss_mb = None, None
        c.t_ready = 0.0
        if intent in ("stop", "shutdown"):
            c.state = STOPPED
            c.message = "stopped" + (" (SIGKILL after the grace period)" if c.t_kill else "")
            self.event(f"{c.spec.name} pid {pid} stopped ({c.last_exit})")
        elif intent == "restart":
            self.event(f"{c.spec.name} pid {pid} stopped ({c.last_exit}) for a restart")
            c.restarts += 1
            self.spawn(c)
        elif intent in ("hang", "notready"):
            self.failed(c, c.message, now)
        elif rc == 0 and c.spec.policy.restart != "always":
            c.state = EXITED
            c.message = "exited normally"
            self.event(f"{c.spec.name} pid {pid} exited normally")
        else:
            self.event(f"{c.spec.name} pid {pid} died: {c.last_exit}",
                       "warn" if rc == 0 else "error")
            self.failed(c, f"died: {c.last_exit}", now)

    def failed(self, c, why, now):
        """A failure of c (crash, hang, not ready, cannot start): restart with backoff, or give
        up (policy never, or a crash loop)."""
        pol = c.spec.policy
        c.failures.append(now)
        while c.failures and now - c.failures[0] > pol.crash_window_s:
            c.failures.popleft()
        c.streak += 1
        if pol.restart == "never":
            c.state = FAILED
            c.message = f"{why} (restart = never)"
            self.event(f"{c.spec.name} failed: {c.message}", "error")
        elif len(c.failures) >= pol.crash_limit:
            c.state = FAILED
            c.message = (f"gave up: {len(c.failures)} failures within {pol.crash_window_s:g} s "
                         f"(last: {why})")
            self.event(f"{c.spec.name} {c.message}", "error")
        else:
            delay = c.backoff_s = pol.backoff_s(c.streak)
            c.state = BACKOFF
            c.t_restart = now + delay
            c.message = f"{why}; restart in {delay:.1f} s"
            self.event(f"{c.spec.name}: {c.message}", "warn")

    # ---- the loop --------------------------------------------------------------------------
    def tick(self, now):
        for c in self.children:
            if self.shutting_down and c.state != STOPPING:
                continue
            self.tick_child(c, now)
        if self.shutting_down:
            return
        self.start_sequence()
        if self.headless and self.required_down():
            return
        if self.duration is not None and now - self.t_loop > self.duration:
            self.begin_shutdown(f"--duration {self.duration:g} s elapsed")

    def tick_child(self, c, now):
        """One child's timers: ready, heartbeat, stop grace, restart."""
        if c.state == STARTING:
            self.tick_starting(c, now)
        elif c.state == READY:
            self.tick_ready(c, now)
        elif c.state == STOPPING:
            self.tick_stopping(c, now)
        elif c.state == BACKOFF and not self.shutting_down:
            if now >= c.t_restart:
                c.restarts += 1
                self.spawn(c)

    def tick_starting(self, c, now):
        pol = c.spec.policy
        if not c.spec.heartbeat and now - c.t_start >= 0.5:
            c.state, c.t_ready, c.message = READY, now, "running (no heartbeat)"
            self.event(f"{c.spec.name} pid {c.pid} running (no heartbeat configured)")
        elif c.spec.heartbeat and now - c.t_start > pol.ready_timeout_s:
            self.begin_stop(c, "notready", f"no heartbeat within "
                                           f"{pol.ready_timeout_s:g} s of the start")

    def tick_ready(self, c, now):
        pol = c.spec.policy
        if c.spec.heartbeat and now - c.t_hb > pol.hang_timeout_s:
            self.begin_stop(c, "hang", f"hung: no heartbeat for {now - c.t_hb:.1f} s")
        elif c.streak and now - c.t_ready > pol.backoff_reset_s:
            c.streak = 0

    def tick_stopping(self, c, now):
        pol = c.spec.policy
        if not c.t_kill and (self.kill_now or now - c.t_stop > pol.stop_grace_s):
            c.t_kill = now
            victims = self.kill_tree(c)
            c.write_line("supervisor", f"SIGKILL to process group {c.pid} and "
                                       f"descendants {sorted(victims)}")
            self.event(f"{c.spec.name} pid {c.pid} did not stop within "
                       f"{pol.stop_grace_s:g} s: SIGKILL", "warn")

    def start_sequence(self):
        """Starts each enabled process once the previous one is ready (or down)."""
        while self.seq_i < len(self.seq):
            c = self.seq[self.seq_i]
            if c.state == STOPPED and not c.running and c not in self.order:
                self.spawn(c)
            if c.state in (READY, FAILED, EXITED) or not c.spec.wait_ready or c.state == STOPPED:
                self.seq_i += 1
                continue
            break

    def required_down(self):
        """Headless: a required process that cannot be kept up shuts the system down (True)."""
        for c in self.children:
            if c.spec.required and c.spec.enabled and c.state in (FAILED, EXITED):
                self.exit_code = EXIT_REQUIRED
                self.begin_shutdown(f"required process {c.spec.name} cannot be kept up: "
                                    f"{c.message}")
                return True
        return False

    def begin_shutdown(self, reason):
        if self.shutting_down:
            return
        self.shutting_down = True
        self.shutdown_reason = reason
        self.event(f"shutting down: {reason}")
        for c in self.children:
            if c.state == BACKOFF:
                c.state, c.message = STOPPED, "stopped (was waiting to restart)"

    def shutdown_step(self):
        """Stops the children one at a time, in reverse start order. True when all are down."""
        for c in reversed(self.order):
            if c.running:
                if c.state != STOPPING or c.stop_intent not in ("shutdown", "stop"):
                    self.begin_stop(c, "shutdown")
                return False
        return True

    def reap(self, now):
        for c in self.children:
            if c.popen is not None:
                rc = c.popen.poll()
                if rc is not None:
                    self.on_exit(c, rc, now)

    def drain(self, c, final=False):
        """Reads what the child wrote and logs it line by line; final: read to the end."""
        for fd, b in list(c.bufs.items()):
            eof = False
            while True:
                try:
                    chunk = os.read(fd, 65536)
                except BlockingIOError:
                    break
                except OSError:
                    chunk = b""
                if not chunk:
                    eof = True
                    break
                b[1] += chunk
                if not final:
                    break
            *lines, rest = b[1].split(b"\n")
            if (final or eof or len(rest) > 8192) and rest:
                lines.append(rest)
                rest = b""
            b[1] = rest
            for ln in lines:
                text = ln.decode("utf-8", errors="replace").rstrip("\r")
                c.write_line(b[0], text)
                if self.echo:
                    self.say(f"{c.spec.name}[{c.pid}] {b[0]}: {text}")
            if eof:
                self.close_stream(c, fd)

    def close_stream(self, c, fd):
        self.by_fd.pop(fd, None)
        b = c.bufs.pop(fd, None)
        if b is not None:
            b[2].close()

    def handle_control(self):
        while True:
            try:
                conn, _ = self.sock.accept()
            except (BlockingIOError, InterruptedError):
                return
            try:
                conn.settimeout(1.0)
                buf = b""
                while not buf.endswith(b"\n") and len(buf) < 65536:
                    chunk = conn.recv(4096)
                    if not chunk:
                        break
                    buf += chunk
                try:
                    reply = self.control_request(json.loads(buf.decode()))
                except ValueError:
                    reply = {"ok": False, "message": "request is not one JSON object"}
                conn.sendall((json.dumps(reply) + "\n").encode())
            except OSError:
                pass
            finally:
                conn.close()

    def targets(self, names):
        out = []
        for n in names:
            if n in ("all", "@all"):
                out += self.children
            elif n.startswith("@"):
                g = [c for c in self.children if c.spec.group == n[1:]]
                if not g:
                    groups = sorted({c.spec.group for c in self.children} - {""})
                    raise ValueError(f"no process in group '{n[1:]}' (groups: "
                                     f"{', '.join(groups)})")
                out += g
            else:
                g = [c for c in self.children if c.spec.name == n]
                if not g:
                    raise ValueError(f"no process '{n}' (processes: "
                                     f"{', '.join(c.spec.name for c in self.children)})")
                out += g
        return list(dict.fromkeys(out))

    def control_request(self, req):
        cmd = req.get("cmd") if isinstance(req, dict) else None
        if cmd == "status":
            return {"ok": True, "status": self.status()}
        if cmd == "shutdown":
            self.begin_shutdown("'tools/handeye down'")
            return {"ok": True, "message": "shutting down"}
        if cmd in ("start", "stop", "restart"):
            if self.shutting_down:
                return {"ok": False, "message": "the supervisor is shutting down"}
            try:
                cs = self.targets(req.get("targets") or [])
            except ValueError as e:
                return {"ok": False, "message": str(e)}
            if not cs:
                return {"ok": False, "message": "no process named"}
            done = []
            for c in cs:
                c.failures.clear()
                c.streak = 0
                if cmd == "stop":
                    self.begin_stop(c, "stop", "stopped by request")
                elif cmd == "start":
                    if c.running:
                        continue
                    self.spawn(c)
                else:
                    if c.running:
                        self.begin_stop(c, "restart", "restart by request")
                    else:
                        c.restarts += 1
                        self.spawn(c)
                done.append(c.spec.name)
                self.event(f"{cmd} {c.spec.name} (requested)")
            return {"ok": True, "message": f"{cmd}: {', '.join(done) or 'nothing to do'}"}
        return {"ok": False, "message": f"unknown request {cmd!r} "
                                        "(status, start, stop, restart, shutdown)"}

    def sample_procs(self, now):
        table = proc_table()
        per_group = collections.defaultdict(lambda: [0, 0])
        for pid, (ppid, pgid, ticks, rss, _comm) in table.items():
            per_group[pgid][0] += ticks
            per_group[pgid][1] += rss
        for c in self.children:
            if not c.running or c.pid not in per_group:
                continue
            ticks, rss = per_group[c.pid]
            if c.cpu_ticks_prev is not None and now > c.cpu_t_prev:
                c.cpu_pct = 100.0 * (ticks - c.cpu_ticks_prev) / _CLK_TCK / (now - c.cpu_t_prev)
            c.cpu_ticks_prev, c.cpu_t_prev = ticks, now
            c.cpu_s_cur = ticks / _CLK_TCK
            c.rss_mb = rss * _PAGE / 1e6
        # orphans re-parented to us (subreaper) that are none of our children: reap or kill
        ours = {c.pid for c in self.children if c.running}
        for pid, (ppid, pgid, *_r) in table.items():
            if ppid == os.getpid() and pid not in ours:
                try:
                    wpid, _ = os.waitpid(pid, os.WNOHANG)
                    if wpid == 0:
                        os.kill(pid, signal.SIGKILL)
                        self.event(f"killed orphan pid {pid} ({table[pid][4]}), left by a "
                                   f"child (process group {pgid})", "warn")
                except ChildProcessError:
                    pass
                except ProcessLookupError:
                    pass

    def reap_orphans(self):
        """SIGKILL and reap every process re-parented to us (a child's descendant that left its
        process group and outlived it)."""
        me = os.getpid()
        for pid, (ppid, pgid, _t, _r, comm) in proc_table().items():
            if ppid != me:
                continue
            try:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
                self.event(f"killed orphan pid {pid} ({comm}, process group {pgid})", "warn")
            except (ProcessLookupError, ChildProcessError):
                pass

    def status(self):
        now = time.monotonic()
        procs = []
        for c in self.children:
            up = (now - c.t_start) if c.running else 0.0
            procs.append({
                "name": c.spec.name, "group": c.spec.group, "pid": c.pid, "state": c.state,
                "restarts": c.restarts, "last_exit": c.last_exit, "message": c.message,
                "required": c.spec.required, "enabled": c.spec.enabled,
                "restart_policy": c.spec.policy.restart,
                "hb_age_s": (now - c.t_hb) if (c.running and c.t_hb) else None,
                "health": c.hb_health, "detail": c.hb_detail,
                "cpu_pct": c.cpu_pct, "rss_mb": c.rss_mb,
                "cpu_s": c.cpu_s_total + c.cpu_s_cur,
                "up_s": c.uptime_s_total + up,
                "failures_in_window": len(c.failures), "streak": c.streak,
                "backoff_s": c.backoff_s,
                "restart_in_s": (c.t_restart - now) if c.state == BACKOFF else None,
                "log": c.log_path,
                "argv": c.spec.argv, "lcm_url": c.spec.lcm_url})
        return {"supervisor_pid": os.getpid(), "run_dir": self.run_dir,
                "state": "stopping" if self.shutting_down else "running",
                "headless": self.headless, "config": self.cfg.path,
                "lcm_url": self.cfg.lcm_url, "lcm_url_images": self.cfg.lcm_url_images,
                "images_url": self.cfg.images_url,
                "control_socket": self.sock_path,
                "channel_prefix": self.cfg.channel_prefix,
                "started_utime": int((time.time() - (now - self.t0)) * 1e6),
                "updated_utime": int(time.time() * 1e6),
                "heartbeats_rejected": self.hb_rejected,
                "shutdown_reason": self.shutdown_reason, "processes": procs}

    def write_status(self, final_state=None):
        st = self.status()
        if final_state:
            st["state"] = final_state
            st["exit_code"] = self.exit_code
        rundir.write_json(os.path.join(self.run_dir, rundir.STATUS_FILE), st)
        return st

    def display(self, st):
        table = rundir.render_table(st)
        if self.tty:
            head = (f"handeye supervisor pid {os.getpid()}  |  {st['state']}  |  LCM "
                    f"{self.cfg.lcm_url}  |  {self.run_dir}   (Ctrl-C stops everything)")
            self.say("\x1b[H\x1b[J" + head + "\n\n" + "\n".join(table) + "\n\n" +
                     "\n".join(self.events) + "\n")
        else:
            line = "; ".join(f"{p['name']} {p['state']} pid {p['pid'] or '-'} "
                             f"restarts {p['restarts']}"
                             + (f" last {p['last_exit']}" if p['last_exit'] else "")
                             for p in st["processes"])
            self.say(f"{_stamp()} status: {line}")

    def run(self):
        rc = self.setup()
        if rc is not None:
            return rc
        try:
            if self.cfg.foreign_check_s > 0:
                others = self.check_foreign(self.cfg.foreign_check_s)
                if others and not getattr(self, "force", False):
                    names = ", ".join(f"{n} pid {p}" for n, p in others)
                    self.event(f"another system is on {self.cfg.lcm_url}: heartbeats from "
                               f"{names}; stop it ('tools/handeye down') or use another "
                               "--port (--force starts anyway)", "error")
                    self.exit_code = EXIT_HOST
                    return self.exit_code
            self.loop()
        finally:
            self.finish()
        return self.exit_code

    def loop(self):
        lcm_fd = self.lc.fileno()
        self.t_loop = time.monotonic()
        while True:
            now = time.monotonic()
            if self.pending_signal and not self.shutting_down:
                self.begin_shutdown(f"{self.pending_signal} received")
            self.reap(now)
            if self.shutting_down:
                self.tick(now)
                if self.shutdown_step():
                    break
            else:
                self.tick(now)
            if now - self.t_proc >= 1.0:
                self.t_proc = now
                self.sample_procs(now)
            if self.dirty or now - self.t_status >= 1.0:
                st = self.write_status()
                self.t_status, self.dirty = now, False
                period = 1.0 if self.tty else self.cfg.status_period_s
                if now - self.t_display >= period:
                    self.t_display = now
                    self.display(st)
            fds = [lcm_fd, self.sig_r, self.sock] + list(self.by_fd)
            try:
                ready, _, _ = select.select(fds, [], [], 0.1)
            except InterruptedError:
                continue
            for fd in ready:
                if fd == lcm_fd:
                    self.handle_lcm()
                elif fd == self.sig_r:
                    try:
                        while os.read(self.sig_r, 512):
                            pass
                    except (BlockingIOError, OSError):
                        pass
                elif fd is self.sock:
                    self.handle_control()
                elif fd in self.by_fd:
                    self.drain(self.by_fd[fd])

    def handle_lcm(self):
        """Up to 50 queued LCM messages. A receive error (the bus's socket gone, as when a
        test's network namespace is torn down under a running system) is an event, once, and
        does not end the supervision of the processes."""
        try:
            for _ in range(50):
                if self.lc.handle_timeout(0) <= 0:
                    break
        except OSError as e:
            if self.lcm_error is None:
                self.lcm_error = str(e)
                self.event(f"LCM receive failed: {e}; heartbeats are not read", "error")
            time.sleep(0.05)

    def finish(self):
        # last resort: nothing of ours survives the supervisor
        for c in self.children:
            if c.running:
                self.kill_tree(c)
                try:
                    c.popen.wait(5)
                except subprocess.TimeoutExpired:
                    pass
                self.on_exit(c, c.popen.returncode if c.popen.returncode is not None else -9,
                             time.monotonic())
        self.reap_orphans()
        if self.shutdown_reason or self.exit_code:
            self.event(f"all processes stopped; exit {self.exit_code}")
        st = self.write_status("failed" if self.exit_code else "stopped")
        if self.tty:
            self.display(st)
        try:
            os.remove(os.path.join(self.run_dir, rundir.PID_FILE))
        except FileNotFoundError:
            pass
        if self.sock is not None:
            self.sock.close()
            try:
                os.remove(self.sock_path)
            except FileNotFoundError:
                pass
        for c in self.children:
            c.log.close()
        self.slog.close()


def main(argv):
    ap = argparse.ArgumentParser(prog="tools/handeye up", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default=sysconfig.DEFAULT_CONFIG,
                    help="the system config (default: config/system.ini)")
    ap.add_argument("--port", type=int, help="LCM port for the whole system (overrides [lcm] port)")
    ap.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                    help="override a config key, e.g. process.handeyed.restart=never (repeatable)")
    ap.add_argument("--rates", metavar="F/C",
                    help="[rates] of the config: every process at the feature (frame) rate F "
                         "Hz, the daemon at the control rate C Hz (e.g. 100/50; C <= F, both "
                         "1..100)")
    ap.add_argument("--headless", action="store_true",
                    help="no table redraw; exit 1 when a required process cannot be kept up")
    ap.add_argument("--only", action="append", metavar="NAME|@GROUP",
                    help="start only these processes or groups (repeatable; others can be "
                         "started later with 'tools/handeye proc start')")
    ap.add_argument("--run-dir", help="run directory (default: a new build/run/<timestamp>, "
                                      "linked as build/run/latest)")
    ap.add_argument("--duration", type=float, metavar="S",
                    help="stop everything after S seconds (exit 0 if all stayed up)")
    ap.add_argument("--echo", action="store_true",
                    help="also print the children's output lines (no table redraw)")
    ap.add_argument("--force", action="store_true",
                    help="start even if another system's heartbeats are on the bus, or a "
                         "supervisor already runs in build/run/latest")
    a = ap.parse_args(argv)
    if not a.run_dir and not a.force:
        pid = rundir.supervisor_pid(rundir.resolve())
        if pid:
            print(f"handeye up: a supervisor is already running (pid {pid}, run dir "
                  f"{rundir.resolve()}): 'tools/handeye down' first, or give --run-dir and "
                  "--port for a second system", file=sys.stderr)
            return EXIT_HOST
    try:
        if a.rates:
            a.set = a.set + sysconfig.rate_overrides(*sysconfig.parse_rates(a.rates))
        cfg = sysconfig.load(a.config, a.set, a.port)
    except sysconfig.ConfigError as e:
        print(f"handeye up: {e}", file=sys.stderr)
        return EXIT_CONFIG
    only = None
    if a.only:
        only = set()
        for t in a.only:
            g = ([p.name for p in cfg.processes if p.group == t[1:]] if t.startswith("@")
                 else [p.name for p in cfg.processes if p.name == t])
            if not g:
                print(f"handeye up: --only {t}: no such process or group", file=sys.stderr)
                return EXIT_CONFIG
            only |= set(g)
    try:
        sysconfig.check_executables(cfg, only)
    except sysconfig.ConfigError as e:
        print(f"handeye up: {e}", file=sys.stderr)
        return EXIT_CONFIG
    run_dir = rundir.new_run_dir(a.run_dir)
    try:   # {run_dir} placeholders need the directory: load again with it
        cfg = sysconfig.load(a.config, a.set, a.port, run_dir)
    except sysconfig.ConfigError as e:
        print(f"handeye up: {e}", file=sys.stderr)
        return EXIT_CONFIG
    sup = Supervisor(cfg, run_dir, headless=a.headless, echo=a.echo, only=only,
                     duration=a.duration)
    sup.force = a.force
    return sup.run()
