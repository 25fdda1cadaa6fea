"""tools/handeye run TASKFILE: run a task file on the daemon and follow it to the end.

Sends skill_request_t CMD_TASK with the file's whole text on HANDEYE_SKILL (the daemon parses
it: its format is the daemon's, docs/daemon.md), then follows HANDEYE_STATUS for that request
id with a live line (step i/n, step name, error norm, state, elapsed, ETA). Exit 0 only when
STATUS says DONE for this request; 1 on FAULT, FAILED or REJECTED (or when another request
took over); 3 when no STATUS answers within --ack-timeout or the task outlasts --wait-timeout
(then STOP is sent, unless --no-stop). Ctrl-C sends STOP.
"""
import argparse
import sys

from hetools import lcmutil, req

MAX_TASK_CHARS = 65535


def read_task(path):
    """The text of a task file; exits 2 with a clear message when it is unusable."""
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        sys.exit(f"handeye run: cannot read {path}: {e.strerror}")
    except UnicodeDecodeError as e:
        sys.exit(f"handeye run: {path} is not UTF-8 text: {e}")
    if not text.strip():
        sys.exit(f"handeye run: {path} is empty")
    if len(text) > MAX_TASK_CHARS:
        sys.exit(f"handeye run: {path} has {len(text)} characters; a task may have at most "
                 f"{MAX_TASK_CHARS} (skill_request_t.task_text)")
    if "\0" in text:
        sys.exit(f"handeye run: {path} contains a NUL character")
    return text


def task_request(h, text, req_id=None):
    r = req.request(h, h.skill_request_t.CMD_TASK, 0, req_id)
    r.task_text = text
    return r


def main(argv):
    ap = argparse.ArgumentParser(prog="tools/handeye run", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("taskfile", help="the task file, e.g. config/tasks/square.task")
    ap.add_argument("--id", type=req._id, help="request id (default: a fresh one)")
    req.add_bus_args(ap)
    req.add_wait_args(ap, default_wait=True, default_timeout=600.0)
    a = ap.parse_args(argv)
    text = read_task(a.taskfile)
    h = lcmutil.types()
    r = task_request(h, text, a.id)
    return req.send(r, h, a, (h.status_t.STATE_DONE,),
                    f"task {a.taskfile} ({len(text.splitlines())} lines)")
