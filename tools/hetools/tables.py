"""tools/handeye tables: the report's simulation tables (5.1) from build/bin/paper-tables.

All options are passed through to paper-tables ('tools/handeye tables --help' shows its help,
with every choice the report leaves open); --json prints its one JSON object unchanged.
"""
import os
import subprocess
import sys

from hetools import paths


def main(argv):
    exe = os.path.join(paths.BIN, "paper-tables")
    if not os.path.exists(exe):
        print(f"handeye tables: {exe} is missing: run 'make' first", file=sys.stderr)
        return 2
    return subprocess.call([exe] + list(argv))
