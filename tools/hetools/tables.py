"""tools/handeye tables: the report's simulation tables (5.1) from build/bin/paper-tables.

All options are passed through to paper-tables ('tools/handeye tables --help' shows its help,
with every choice the report leaves open); --json prints its one JSON object unchanged.
'tools/handeye tables --sensitivity [--seeds N]' runs paper-tables with each alternative to a
choice the report leaves open and prints, per alternative, its cells over the defaults' (the
range of the ratio, and of the values): what docs/figures/paper-sensitivity.txt holds.
"""
import json
import os
import subprocess
import sys

from hetools import paths

# (options, what they change) of the alternatives docs/libvs.md discusses
ALTERNATIVES = [
    (["--start-offset", "20"], "S / the tool frame start 20 mm from the goal"),
    (["--k2", "1"], "integral gain k2 = 1"),
    (["--line-sep", "50"], "line points 50 mm apart, not 100"),
    (["--center", "estimate"], "the robot rotates about the commanded a = L_d^"),
    (["--delay"], "a unit delay in the discrete loop"),
    (["--row-b", "cl"], "row B: L as C, M as A"),
]


def run(exe, args):
    r = subprocess.run([exe, "--json"] + args, capture_output=True, text=True, timeout=300)
    if r.returncode != 0:
        raise RuntimeError(f"paper-tables {' '.join(args)}: exit {r.returncode}: "
                           f"{r.stderr.strip()}")
    return json.loads(r.stdout)


def span(values, fmt):
    return f"{fmt % min(values)}-{fmt % max(values)}"


def compare(base, alt):
    """Per column: (ratio range, value range) of alt's cells against base's."""
    cols = {}
    t1 = [(a["rms_mm"], b["rms_mm"]) for a, b in zip(alt["table1"], base["table1"])]
    cols["Table 1 mm"] = t1
    for cfg in ("A", "B", "C"):
        cols[f"Table 2 {cfg} mm"] = [(a["rms_mm"], b["rms_mm"])
                                     for a, b in zip(alt["table2"], base["table2"])
                                     if a["config"] == cfg]
    cols["Table 2 deg"] = [(x, y) for a, b in zip(alt["table2"], base["table2"])
                           for x, y in zip(a["rms_deg"], b["rms_deg"])]
    return {k: (span([a / b for a, b in v], "x%.2f"), span([a for a, _ in v], "%.2f"))
            for k, v in cols.items()}


def sensitivity(exe, seeds):
    base = run(exe, ["--seeds", str(seeds)])
    rows = [("defaults", "", compare(base, base))]
    for opts, what in ALTERNATIVES:
        alt = run(exe, ["--seeds", str(seeds)] + opts)
        if alt["failed_cycles"]:
            raise RuntimeError(f"paper-tables {' '.join(opts)}: {alt['failed_cycles']} control "
                               "cycles failed")
        rows.append((" ".join(opts), what, compare(base, alt)))
    cols = list(rows[0][2])
    out = [f"Sensitivity of Tables 1 and 2 to the choices the report leaves open: paper-tables "
           f"with {seeds} seeds, each alternative's cells over the defaults' (ratio range) and "
           "its values (range, mm or deg).", "",
           "| alternative | " + " | ".join(cols) + " |",
           "|---" * (len(cols) + 1) + "|"]
    for opts, what, cmp_ in rows:
        name = f"`{opts}` ({what})" if what else opts
        cells = [cmp_[c][1] if opts == "defaults" else f"{cmp_[c][0]} ({cmp_[c][1]})"
                 for c in cols]
        out.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"


def main(argv):
    exe = os.path.join(paths.BIN, "paper-tables")
    if not os.path.exists(exe):
        print(f"handeye tables: {exe} is missing: run 'make' first", file=sys.stderr)
        return 2
    if argv and argv[0] == "--sensitivity":
        seeds = 3
        rest = argv[1:]
        if rest[:1] == ["--seeds"] and len(rest) == 2 and rest[1].isdigit() and int(rest[1]) > 0:
            seeds = int(rest[1])
        elif rest:
            print(f"handeye tables --sensitivity: unknown arguments {' '.join(rest)} "
                  "(only --seeds N, N >= 1)", file=sys.stderr)
            return 2
        try:
            sys.stdout.write(sensitivity(exe, seeds))
        except RuntimeError as e:
            print(f"handeye tables --sensitivity: {e}", file=sys.stderr)
            return 1
        return 0
    return subprocess.call([exe] + list(argv))
