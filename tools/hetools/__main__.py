"""tools/handeye SUBCOMMAND [...]: each subcommand is a module of hetools with a main(argv)."""
import argparse
import importlib
import sys

# name -> (module, one-line help). Modules are imported only when their command runs.
COMMANDS = {
    "spy": ("hetools.spy", "start lcm-spy with the project's types"),
    "bench": ("hetools.bench", "run build/bench/bench_* and tabulate (also build/bench.json)"),
    "tables": ("hetools.tables", "the report's simulation Tables 1 and 2 (5.1) on libvs"),
    "stability-map": ("hetools.stability", "stability maps of 4.1 / Figure 5 (CSV + PNG)"),
    "init-tracker": ("hetools.init_tracker", "place the tracker's corners from the simulator's truth"),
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
