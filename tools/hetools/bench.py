"""tools/handeye bench: runs every build/bench/bench_* and tabulates its figures.

A bench prints, on stdout (other lines are passed through):

  BENCH <name> <value> <unit>                            a figure
  BENCH <name> <value> <unit> baseline=<baseline name>   a timing figure and its baseline
  BASELINE <baseline name> <value> <unit>                a baseline, timed in the same run

A baseline is bare work of a known kind timed by the same process (libvs/bench/bench_baseline.h:
a fixed 16x6 least-squares solve for compute figures, a memcpy of a 640x480 image or a stereo
pair of them for image figures). A figure's baseline is looked up among the BASELINE lines of
the same bench's output (in any order); its ratio is value / baseline, the two in the same unit
(time units ns, us, ms and s are converted). The ratio is the figure in units of the baseline:
it varies less between machines and under load than the figure itself.

The figures are printed as a table (name, value, unit, baseline name and value, ratio) and
written to build/bench.json as a list of records {"name", "value", "unit"}; a figure with a
baseline also has "baseline": {"name", "value", "unit"} and "ratio". Exits non-zero if a bench
fails: non-zero exit, timeout, no BENCH line, a malformed BENCH or BASELINE line, a baseline
named twice, a figure naming a baseline its bench did not print, a baseline that is not
positive, or units that cannot be compared. With no bench at all it says so, writes [] and
exits 0.
"""
import argparse
import json
import os
import subprocess
import sys
import time

from hetools import paths

TIMEOUT_S = 120
TIME_UNITS_S = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}


def _number(text, line, bench, errs):
    try:
        return float(text)
    except ValueError:
        errs.append(f"{bench}: value is not a number: {line!r}")
        return None


def _baseline_line(parts, line, bench, baselines, errs):
    if len(parts) != 4:
        errs.append(f"{bench}: malformed line (want 'BASELINE name value unit'): {line!r}")
        return
    value = _number(parts[2], line, bench, errs)
    if value is None:
        return
    if parts[1] in baselines:
        errs.append(f"{bench}: baseline {parts[1]} printed twice: {line!r}")
    elif not value > 0:
        errs.append(f"{bench}: baseline {parts[1]} is not positive: {line!r}")
    else:
        baselines[parts[1]] = {"name": parts[1], "value": value, "unit": parts[3]}


def _bench_line(parts, line, bench, recs, errs):
    """-> the baseline name the figure refers to, or None."""
    ref = None
    if len(parts) == 5 and parts[4].startswith("baseline=") and len(parts[4]) > len("baseline="):
        ref = parts[4][len("baseline="):]
    elif len(parts) != 4:
        errs.append(f"{bench}: malformed line (want 'BENCH name value unit [baseline=NAME]'): {line!r}")
        return None
    value = _number(parts[2], line, bench, errs)
    if value is None:
        return None
    recs.append({"name": parts[1], "value": value, "unit": parts[3]})
    return ref


def ratio(rec, base):
    """value / baseline in the same unit, or None if the units cannot be compared."""
    if rec["unit"] == base["unit"]:
        return rec["value"] / base["value"]
    if rec["unit"] in TIME_UNITS_S and base["unit"] in TIME_UNITS_S:
        return rec["value"] * TIME_UNITS_S[rec["unit"]] / (base["value"] * TIME_UNITS_S[base["unit"]])
    return None


def parse(text, bench):
    """-> (records, errors) from a bench's stdout."""
    recs, errs, refs, baselines = [], [], [], {}
    for line in text.splitlines():
        parts = line.split()
        if line.startswith("BASELINE"):
            _baseline_line(parts, line, bench, baselines, errs)
        elif line.startswith("BENCH"):
            n = len(recs)
            ref = _bench_line(parts, line, bench, recs, errs)
            if ref is not None and len(recs) > n:
                refs.append((recs[-1], ref))
    for rec, ref in refs:
        base = baselines.get(ref)
        if base is None:
            errs.append(f"{bench}: {rec['name']} names baseline {ref}, which {bench} did not print "
                        f"(want a line 'BASELINE {ref} value unit')")
            continue
        r = ratio(rec, base)
        if r is None:
            errs.append(f"{bench}: {rec['name']} is in {rec['unit']}, its baseline {ref} in "
                        f"{base['unit']}: not comparable")
            continue
        rec["baseline"] = dict(base)
        rec["ratio"] = float(f"{r:.6g}")
    return recs, errs


def table(records):
    """The figures as text lines: name, value, unit, baseline name and value, ratio."""
    w = max(len(r["name"]) for r in records)
    wb = max([len("baseline")] + [len(r["baseline"]["name"]) for r in records if "baseline" in r])
    out = [f"{'name':{w}s}  {'value':>12s}  {'unit':6s}  {'baseline':{wb}s}  {'base value':>14s}  {'ratio':>9s}",
           f"{'-' * w}  {'-' * 12}  {'-' * 6}  {'-' * wb}  {'-' * 14}  {'-' * 9}"]
    for r in records:
        line = f"{r['name']:{w}s}  {r['value']:12.6g}  {r['unit']:6s}"
        if "baseline" in r:
            b = r["baseline"]
            line += f"  {b['name']:{wb}s}  {b['value']:11.4g} {b['unit']:2s}  {r['ratio']:9.4g}"
        out.append(line.rstrip())
    return out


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
            if not line.startswith(("BENCH", "BASELINE")):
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
        print("\n" + "\n".join(table(records)))
    with open(a.json, "w") as f:
        json.dump(records, f, indent=1)
    print(f"\nhandeye bench: {len(records)} figures from {len(benches)} benches -> {a.json}")
    for msg in failures:
        print("handeye bench: FAILED: " + msg, file=sys.stderr)
    return 1 if failures else 0
