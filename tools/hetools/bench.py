"""tools/handeye bench: runs every build/bench/bench_* and tabulates its figures.

Each bench prints lines 'BENCH <name> <value> <unit>' (other lines are passed through). The
figures are printed as a table and written to build/bench.json as a list of
{"name", "value", "unit"} records. Exits non-zero if a bench fails (non-zero exit, timeout,
no BENCH line, or a malformed one). With no bench at all it says so, writes [] and exits 0.
"""
import argparse
import json
import os
import subprocess
import sys
import time

from hetools import paths

TIMEOUT_S = 120


def parse(text, bench):
    """-> (records, errors) from a bench's stdout."""
    recs, errs = [], []
    for line in text.splitlines():
        if not line.startswith("BENCH"):
            continue
        parts = line.split()
        if len(parts) != 4:
            errs.append(f"{bench}: malformed line (want 'BENCH name value unit'): {line!r}")
            continue
        try:
            value = float(parts[2])
        except ValueError:
            errs.append(f"{bench}: value is not a number: {line!r}")
            continue
        recs.append({"name": parts[1], "value": value, "unit": parts[3]})
    return recs, errs


def main(argv):
    ap = argparse.ArgumentParser(prog="tools/handeye bench", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dir", default=os.path.join(paths.BUILD, "bench"), help="where the benches are")
    ap.add_argument("--json", default=os.path.join(paths.BUILD, "bench.json"), help="output file")
    ap.add_argument("--timeout", type=float, default=TIMEOUT_S, help="per bench, s (default %(default)s)")
    a = ap.parse_args(argv)
    benches = []
    if os.path.isdir(a.dir):
        benches = sorted(os.path.join(a.dir, f) for f in os.listdir(a.dir)
                         if f.startswith("bench_") and os.access(os.path.join(a.dir, f), os.X_OK)
                         and os.path.isfile(os.path.join(a.dir, f)))
    if not benches:
        print(f"handeye bench: no benchmarks found in {a.dir} (executables bench_*): nothing measured; "
              f"wrote an empty {a.json}", file=sys.stderr)
        os.makedirs(os.path.dirname(os.path.abspath(a.json)), exist_ok=True)
        with open(a.json, "w") as f:
            json.dump([], f)
        return 0
    records, failures = [], []
    for b in benches:
        name = os.path.basename(b)
        t0 = time.monotonic()
        try:
            p = subprocess.run([b], cwd=paths.ROOT, capture_output=True, text=True, timeout=a.timeout)
        except subprocess.TimeoutExpired:
            failures.append(f"{name}: timed out after {a.timeout:.0f} s")
            continue
        dt = time.monotonic() - t0
        recs, errs = parse(p.stdout, name)
        for line in p.stdout.splitlines():
            if not line.startswith("BENCH"):
                print(f"  {name}: {line}")
        if p.returncode != 0:
            tail = p.stderr.strip().splitlines()[-3:]
            failures.append(f"{name}: exit status {p.returncode}" + (": " + " | ".join(tail) if tail else ""))
        elif not recs:
            failures.append(f"{name}: printed no BENCH line")
        failures += errs
        records += recs
        print(f"handeye bench: {name}: {len(recs)} figures in {dt:.1f} s")
    if records:
        w = max(len(r["name"]) for r in records)
        print(f"\n{'name':{w}s}  {'value':>12s}  unit")
        print(f"{'-' * w}  {'-' * 12}  ----")
        for r in records:
            print(f"{r['name']:{w}s}  {r['value']:12.6g}  {r['unit']}")
    with open(a.json, "w") as f:
        json.dump(records, f, indent=1)
    print(f"\nhandeye bench: {len(records)} figures from {len(benches)} benches -> {a.json}")
    for msg in failures:
        print("handeye bench: FAILED: " + msg, file=sys.stderr)
    return 1 if failures else 0
