"""What the LCM tools share: joining the bus, channel names, request ids, STATUS names, and
following the daemon's STATUS for one request (tools/handeye run, skills with --wait)."""
import os
import sys
import time

from hetools import channels, paths, rundir


EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_NO_ANSWER = 0, 1, 2, 3


def types():
    """The generated 'handeye' Python package (exits with a clear message if not built)."""
    paths.use_types()
    import handeye
    return handeye


def const_names(type_name, prefix):
    """{value: NAME} of the constants PREFIX_NAME of a generated type ('status_t', 'STATE_')."""
    t = getattr(types(), type_name)
    return {getattr(t, k): k[len(prefix):] for k in dir(t) if k.startswith(prefix)}


def state_name(state):
    """status_t.STATE_* by number ('RUNNING'), from the generated type."""
    return const_names("status_t", "STATE_").get(state, f"state {state}")


def fault_name(fault):
    """status_t.FAULT_* by number, in words ('stale features'; '' for none)."""
    return "" if fault == 0 else const_names("status_t", "FAULT_").get(
        fault, f"fault {fault}").lower().replace("_", " ")


def connect(url):
    """An lcm.LCM on url; exits with a clear message if LCM cannot start there."""
    import lcm
    try:
        return lcm.LCM(url)
    except Exception as e:          # the binding raises a bare RuntimeError
        sys.exit(f"handeye: cannot join LCM at {url}: {e} (no multicast route? see "
                 "docs/system.md)")


def channel(base, prefix=None):
    return (rundir.channel_prefix() if prefix is None else prefix) + base


def new_request_id():
    """A request id > 0 that differs between clients and between calls."""
    n = (int(time.time() * 1000) ^ (os.getpid() << 16)) & 0x7FFFFFFF
    return n or 1


def utime_now():
    return int(time.time() * 1e6)


def status_line(st, t_elapsed, eta_s=None):
    state = state_name(st.state)
    parts = []
    if st.nsteps > 0:
        parts.append(f"step {st.step + 1}/{st.nsteps}" + (f" {st.step_name}" if st.step_name
                                                            else ""))
    parts.append(f"|e| {st.error_norm:.3g} ({st.error_px:.2f} px)")
    fault = fault_name(st.fault) if st.state == 4 else ""
    parts.append(state + (f" ({fault})" if fault else ""))
    parts.append(f"{t_elapsed:.1f} s")
    if eta_s is not None:
        parts.append(f"ETA {eta_s:.0f} s")
    if st.message:
        parts.append(st.message)
    return "  ".join(parts)


class Follower:
    """Follows HANDEYE_STATUS for one request id until it succeeds, fails or times out.

    success: the set of STATE_* that end it successfully (DONE for tasks; CONVERGED or DONE
    for single skills). on_status(st) is called for each STATUS of this request."""

    def __init__(self, lc, prefix, request_id, success, timeout_s, ack_timeout_s=3.0,
                 on_status=None, out=sys.stdout):
        self.h = types()
        self.lc = lc
        self.id = request_id
        self.success = set(success)
        self.timeout_s = timeout_s
        self.ack_timeout_s = ack_timeout_s
        self.on_status = on_status
        self.out = out
        self.tty = out.isatty()
        self.last = None            # last STATUS of our request
        self.last_any = None        # last STATUS at all
        self.result = None          # (exit code, message) once ended
        self.t0 = time.monotonic()
        self.t_step = {}            # step -> monotonic time it was first seen
        self.printed = (None, None)
        self.t_print = 0.0
        self.sub = lc.subscribe(channels.name(channels.STATUS, prefix), self._on)

    def _on(self, channel, data):
        try:
            st = self.h.status_t.decode(data)
        except Exception:
            return
        self.last_any = st
        if self.result is not None:
            return
        if st.request_id != self.id:
            if self.last is not None and st.request_id != 0:
                self.result = (EXIT_FAILED, f"request {self.id} was superseded by request "
                                            f"{st.request_id}")
            return
        self.last = st
        now = time.monotonic()
        self.t_step.setdefault(st.step, now)
        if self.on_status:
            self.on_status(st)
        self._show(st, now)
        name = state_name(st.state)
        if st.state in self.success:
            self.result = (EXIT_OK, f"{name}" + (f": {st.message}" if st.message else ""))
        elif st.state in (4, 5, 6):
            why = fault_name(st.fault) if st.state == 4 else ""
            self.result = (EXIT_FAILED, f"{name}" + (f" ({why})" if why else "")
                           + (f": {st.message}" if st.message else ""))

    def eta(self, st, now):
        if st.nsteps <= 0 or st.step <= 0 or st.step not in self.t_step:
            return None
        per_step = (self.t_step[st.step] - self.t0) / st.step
        return max(per_step * (st.nsteps - st.step) - (now - self.t_step[st.step]), 0.0)

    def _show(self, st, now):
        line = status_line(st, now - self.t0, self.eta(st, now))
        if self.tty:
            self.out.write("\r\x1b[K" + line[:200])
            self.out.flush()
        elif (st.step, st.state) != self.printed or now - self.t_print > 2.0:
            print(line, file=self.out, flush=True)
            self.printed, self.t_print = (st.step, st.state), now

    def wait(self, idle=None):
        """Handles LCM until the request ends; idle() (optional) runs between messages, outside
        any LCM handler (where a command may be sent and waited for). Returns (exit code,
        message)."""
        try:
            while self.result is None:
                if idle:
                    idle()
                now = time.monotonic()
                if self.last is None and now - self.t0 > self.ack_timeout_s:
                    seen = ""
                    if self.last_any is not None:
                        seen = (f" (STATUS seen for request {self.last_any.request_id}, "
                                f"{state_name(self.last_any.state)}: "
                                f"{self.last_any.message})")
                    else:
                        seen = " (no STATUS at all: is handeyed running? 'tools/handeye status')"
                    self.result = (EXIT_NO_ANSWER, f"no STATUS for request {self.id} within "
                                                   f"{self.ack_timeout_s:g} s{seen}")
                    break
                if now - self.t0 > self.timeout_s:
                    self.result = (EXIT_NO_ANSWER, f"timed out after {self.timeout_s:g} s")
                    break
                self.lc.handle_timeout(100)
        finally:
            if self.tty:
                self.out.write("\n")
            self.lc.unsubscribe(self.sub)
        return self.result
