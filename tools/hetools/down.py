"""tools/handeye down: stop a running supervisor and everything it runs.

Sends SIGTERM to the supervisor of the run directory (default build/run/latest), which stops its
children in reverse start order, then waits until it has exited. Exit 0 when it is down (or
was not running), 1 when it did not exit within --timeout.
"""
import argparse
import os
import signal
import sys
import time

from hetools import rundir


def main(argv):
    ap = argparse.ArgumentParser(prog="tools/handeye down", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run-dir", help="run directory of the supervisor (default build/run/latest)")
    ap.add_argument("--timeout", type=float, default=30.0,
                    help="seconds to wait for it to exit (default %(default)s)")
    a = ap.parse_args(argv)
    d = rundir.resolve(a.run_dir)
    pid = rundir.supervisor_pid(d)
    if not pid:
        st = rundir.read_status(d)
        last = f" (last run {d}: {st.get('state')})" if st else ""
        print(f"handeye down: no supervisor running{last}")
        return 0
    print(f"handeye down: stopping supervisor pid {pid} ({d})")
    try:
        os.kill(pid, signal.SIGTERM)
    except ProcessLookupError:
        return 0
    end = time.monotonic() + a.timeout
    while time.monotonic() < end:
        if not rundir.supervisor_pid(d):
            st = rundir.read_status(d) or {}
            print(f"handeye down: stopped ({st.get('state', '?')}, exit "
                  f"{st.get('exit_code', '?')})")
            return 0
        time.sleep(0.1)
    print(f"handeye down: supervisor pid {pid} still running after {a.timeout:g} s; see "
          f"{os.path.join(d, 'supervisor.log')}", file=sys.stderr)
    return 1
