"""tools/handeye view: the operator's window (build/bin/handeye-view, docs/tracker.md "The
operator's window") on the running system: its bus, its images' bus and its channel prefix
come from the supervisor's run directory unless given. Every other argument goes to
handeye-view as it is (--snapshot FILE, --scale S, --cameras FILE, ...)."""
import os
import sys

from hetools import paths, rundir


def main(argv):
    if any(x in ("-h", "--help") for x in argv):
        print(__doc__)
        os.execv(os.path.join(paths.BUILD, "bin", "handeye-view"), ["handeye-view", "--help"])
    exe = os.path.join(paths.BUILD, "bin", "handeye-view")
    if not os.path.exists(exe):
        sys.exit(f"handeye view: {exe} is not built (run 'make')")
    args = list(argv)
    if "--lcm-url" not in args:
        args = ["--lcm-url", rundir.lcm_url()] + args
    if "--images-url" not in args:
        args = ["--images-url", rundir.images_url()] + args
    if "--prefix" not in args and rundir.channel_prefix():
        args = ["--prefix", rundir.channel_prefix()] + args
    os.execv(exe, [exe] + args)
