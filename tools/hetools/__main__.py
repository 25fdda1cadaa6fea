"""tools/handeye SUBCOMMAND [...]: each subcommand is a module of hetools with a main(argv)."""
import argparse
import importlib
import sys

# name -> (module, one-line help). Modules are imported only when their command runs.
COMMANDS = {
    "spy": ("hetools.spy", "start lcm-spy with the project's types"),
    "up": ("hetools.supervisor", "start the system under the supervisor (foreground)"),
    "down": ("hetools.down", "stop the running supervisor and its processes"),
    "status": ("hetools.status", "process table of the running supervisor (or heartbeats)"),
    "proc": ("hetools.proc", "start/stop/restart single processes or groups of the supervisor"),
    "position": ("hetools.req.position", "skill request: tool point S onto target point P"),
    "pose": ("hetools.req.pose", "skill request: 6-DOF pose, P, S on line L and T on line M"),
    "align": ("hetools.req.align", "skill request: points P, S onto line L"),
    "align-point": ("hetools.req.align_point", "skill request: align + in-image point X"),
    "gamma": ("hetools.req.gamma", "skill request: the gamma split of eq. 23"),
    "hold": ("hetools.req.hold", "skill request: hold the current image configuration"),
    "stop": ("hetools.req.stop", "stop whatever the daemon runs (zero twist)"),
    "clear": ("hetools.req.clear", "clear the daemon's latched fault"),
    "run": ("hetools.run", "run a task file and follow it to DONE"),
    "perturb": ("hetools.perturb", "move/rotate a simulated camera, occlude, noise, freeze"),
    "gripper": ("hetools.gripper", "open or close the tool's gripper (the plant's, when it has one)"),
    "record": ("hetools.record", "record the bus to an LCM log (lcm-logger)"),
    "record-video": ("hetools.record_video", "record the cameras: PNG folders + frames.txt (source = video)"),
    "play": ("hetools.play", "replay an LCM log onto the bus (lcm-logplayer)"),
    "plot": ("hetools.plot", "PNG plots of a log: tool path, velocities, positions, error"),
    "demo": ("hetools.demo", "the main job: the simulated system under the supervisor"),
    "bench": ("hetools.bench", "run build/bench/bench_* and tabulate (also build/bench.json)"),
    "init-tracker": ("hetools.init_tracker", "find the corners in the images and place the tracker's"),
    "calibrate": ("hetools.calibrate", "calibrate both cameras by tracking the arm (report 5)"),
    "cameras": ("hetools.cameras", "cameras files: a wrong calibration to start from; send one to the daemon"),
    "calibration": ("hetools.calibration", "the daemon's calibration in use: show it, or save it as a cameras file"),
    "view": ("hetools.view", "the operator's window: both cameras live, features, click to place"),
    "record-testdata": ("hetools.testdata", "re-record the playback logs of test/data/ from this system"),
    "tables": ("hetools.tables", "the report's simulation Tables 1 and 2 (5.1) on libvs"),
    "stability-map": ("hetools.stability", "stability maps of 4.1 / Figure 5 (CSV + PNG)"),
    "stability": ("hetools.stability_margin", "the stability margin of true vs assumed cameras (JSON)"),
}


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] in ("-h", "--help"):
        print("usage: tools/handeye COMMAND [ARGS]   ('tools/handeye COMMAND --help' for each)\n")
        for name, (_, text) in COMMANDS.items():
            print(f"  {name:12s} {text}")
        return 0
    name = argv[0]
    if name not in COMMANDS:
        print(f"handeye: unknown command '{name}' (see 'tools/handeye --help')", file=sys.stderr)
        return 2
    mod = importlib.import_module(COMMANDS[name][0])
    return mod.main(argv[1:]) or 0


if __name__ == "__main__":
    sys.exit(main())
