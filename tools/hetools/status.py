"""tools/handeye status: the process table of the running supervisor.

Reads <run dir>/status.json, which the supervisor rewrites every second (default run dir
build/run/latest). --heartbeats listens to HANDEYE_HEARTBEAT on the bus instead, for processes
started by hand. Exit 0 if a supervisor runs and every enabled required process is READY,
1 otherwise.
"""
import argparse
import json
import sys
import time

from hetools import channels, paths, rundir


def table_ok(st):
    return all(p["state"] == "READY" for p in st.get("processes", [])
               if p.get("required") and p.get("enabled", True))


def heartbeats(url, seconds, prefix=""):
    import lcm
    paths.use_types()
    from handeye import heartbeat_t
    seen = {}

    def on(ch, data):
        try:
            hb = heartbeat_t.decode(data)
        except Exception:
            return
        seen[(hb.process, hb.pid)] = (time.monotonic(), hb)

    lc = lcm.LCM(url)
    lc.subscribe(channels.name(channels.HEARTBEAT, prefix), on)
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        lc.handle_timeout(100)
    now = time.monotonic()
    print(f"heartbeats on {url} in {seconds:g} s:")
    print(f"{'PROCESS':<18}{'PID':<8}{'HEALTH':<8}{'SEQ':<8}{'AGE':<6}DETAIL / COUNTERS")
    for (name, pid), (t, hb) in sorted(seen.items()):
        health = {0: "OK", 1: "WARN", 2: "ERROR"}.get(hb.health, str(hb.health))
        counters = " ".join(f"{n}={v}" for n, v in zip(hb.counter_names, hb.counter_values))
        print(f"{name:<18}{pid:<8}{health:<8}{hb.seq:<8}{now - t:<6.1f}{hb.detail} {counters}")
    return 0 if seen else 1


def main(argv):
    ap = argparse.ArgumentParser(prog="tools/handeye status", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run-dir", help="run directory (default build/run/latest)")
    ap.add_argument("--json", action="store_true", help="print status.json as it is")
    ap.add_argument("--watch", action="store_true", help="redraw every second until Ctrl-C")
    ap.add_argument("--heartbeats", action="store_true",
                    help="list the heartbeats heard on the bus instead")
    ap.add_argument("--seconds", type=float, default=2.5, help="--heartbeats: listen this long")
    ap.add_argument("--lcm-url", help="--heartbeats: LCM URL (default: the system's)")
    a = ap.parse_args(argv)
    if a.heartbeats:
        return heartbeats(rundir.lcm_url(a.lcm_url), a.seconds, rundir.channel_prefix())
    d = rundir.resolve(a.run_dir)
    while True:
        st = rundir.read_status(d)
        pid = rundir.supervisor_pid(d)
        if st is None:
            print(f"handeye status: no supervisor status in {d} (start one with "
                  "'tools/handeye up')", file=sys.stderr)
            return 1
        if a.json:
            print(json.dumps(st, indent=1))
        else:
            if a.watch:
                sys.stdout.write("\x1b[H\x1b[J")
            if not pid:
                print(f"no supervisor running; last run {d} ended {st.get('state')}"
                      + (f" (exit {st['exit_code']})" if "exit_code" in st else "")
                      + (f": {st['shutdown_reason']}" if st.get("shutdown_reason") else ""))
            print(rundir.render(st, d))
        if not a.watch or not pid:
            return 0 if (pid and table_ok(st)) else 1
        try:
            time.sleep(1.0)
        except KeyboardInterrupt:
            return 0
