"""tools/handeye record: record the system's LCM traffic to a log file (Debian's lcm-logger).

Runs /usr/bin/lcm-logger --lcm-url=URL (FIELD-NOTES: its '-l URL' is broken in LCM 1.3.1, and
the venv's own lcm-logger is never used). The URL is the system's, with recv_buf_size so that
images are not lost. Default file: <run dir of the running supervisor>/<timestamp>.lcmlog, else
build/logs/<timestamp>.lcmlog. Stops on Ctrl-C, or after --duration seconds.
"""
import argparse
import os
import signal
import subprocess
import sys
import time

from hetools import paths, rundir

LOGGER = "/usr/bin/lcm-logger"


def default_path():
    d = rundir.resolve()
    if not rundir.supervisor_pid(d):
        d = os.path.join(paths.BUILD, "logs")
    os.makedirs(d, exist_ok=True)
    return os.path.join(d, time.strftime("%Y%m%d-%H%M%S") + ".lcmlog")


def start(path, url, channels=None, exclude=False, force=False, quiet=True, stderr=None):
    """Starts lcm-logger writing path; returns the Popen. The caller stops it with stop().
    stderr: where its messages go (default: ours)."""
    if not os.path.exists(LOGGER):
        sys.exit(f"handeye record: {LOGGER} is missing: run 'tools/deps' (package liblcm-bin)")
    argv = [LOGGER, f"--lcm-url={url}"]
    if channels:
        argv.append(f"--channel={channels}")
    if exclude:
        argv.append("--invert-channels")
    if force:
        argv.append("--force")
    if quiet:
        argv.append("--quiet")
    argv.append(path)
    return subprocess.Popen(argv, stdin=subprocess.DEVNULL, stderr=stderr)


def stop(p, timeout=5.0):
    """Stops lcm-logger with SIGINT (it closes the log); returns its exit code."""
    if p.poll() is None:
        p.send_signal(signal.SIGINT)
        try:
            p.wait(timeout)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
    return p.returncode


def main(argv):
    ap = argparse.ArgumentParser(prog="tools/handeye record", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("-o", "--output", help="log file to write (default: see above)")
    ap.add_argument("--duration", type=float, metavar="S", help="stop after S seconds")
    ap.add_argument("--channels", metavar="REGEX",
                    help="record only channels matching REGEX (anchored, e.g. "
                         "'HANDEYE_(ARM|SIM).*')")
    ap.add_argument("--exclude", action="store_true", help="record the channels NOT matching")
    ap.add_argument("--force", action="store_true", help="overwrite an existing file")
    ap.add_argument("--lcm-url", help="LCM URL (default: the system's, with recv_buf_size)")
    a = ap.parse_args(argv)
    if a.duration is not None and not a.duration > 0:
        sys.exit("handeye record: --duration must be > 0")
    path = os.path.abspath(a.output or default_path())
    if os.path.exists(path) and not a.force:
        sys.exit(f"handeye record: {path} exists (--force overwrites)")
    os.makedirs(os.path.dirname(path), exist_ok=True)
    url = rundir.lcm_url(a.lcm_url)
    print(f"handeye record: {path} from {url}" + (f" for {a.duration:g} s" if a.duration else
                                                  " (Ctrl-C stops)"), flush=True)
    p = start(path, url, a.channels, a.exclude, a.force)
    try:
        if a.duration:
            try:
                p.wait(a.duration)
            except subprocess.TimeoutExpired:
                pass
        else:
            p.wait()
    except KeyboardInterrupt:
        pass
    if p.poll() is not None and p.returncode not in (0, -signal.SIGINT):
        print(f"handeye record: lcm-logger failed (exit {p.returncode})", file=sys.stderr)
        return 1
    rc = stop(p)
    size = os.path.getsize(path) if os.path.exists(path) else 0
    print(f"handeye record: wrote {path} ({size} bytes)")
    return 0 if rc in (0, -signal.SIGINT) and os.path.exists(path) else 1
