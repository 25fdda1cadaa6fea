"""tools/handeye proc: start, stop or restart processes of the running supervisor.

  tools/handeye proc stop handeye-tracker      stop one (it stays stopped)
  tools/handeye proc restart @vision           restart a group (config/system.ini 'group')
  tools/handeye proc start all                 start every stopped, failed or exited one

A start or restart also forgets the process's failure history (a process the supervisor gave
up on can be started again). Exit 0 when the supervisor accepted the request.
"""
import argparse
import sys

from hetools import rundir


def main(argv):
    ap = argparse.ArgumentParser(prog="tools/handeye proc", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("action", choices=("start", "stop", "restart"))
    ap.add_argument("targets", nargs="+", metavar="NAME|@GROUP|all")
    ap.add_argument("--run-dir", help="run directory of the supervisor (default build/run/latest)")
    a = ap.parse_args(argv)
    d = rundir.resolve(a.run_dir)
    if not rundir.supervisor_pid(d):
        print(f"handeye proc: no supervisor running in {d}", file=sys.stderr)
        return 1
    try:
        reply = rundir.control(d, {"cmd": a.action, "targets": a.targets})
    except OSError as e:
        print(f"handeye proc: cannot reach the supervisor in {d}: {e}", file=sys.stderr)
        return 1
    print(f"handeye proc: {reply.get('message')}")
    return 0 if reply.get("ok") else 1
