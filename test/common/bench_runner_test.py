#!/usr/bin/env python3
"""bench_runner: tools/handeye bench against fake benches in a temp dir: good figures are
tabulated and written as {"name","value","unit"} records; a bench that exits non-zero, prints
no BENCH line or a malformed one makes the runner exit non-zero; an empty dir is reported and
exits 0 with []."""
import json
import os
import stat
import subprocess
import sys
import tempfile

ROOT = os.environ.get("HANDEYE_ROOT") or os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def write(d, name, body):
    p = os.path.join(d, name)
    with open(p, "w") as f:
        f.write("#!/bin/sh\n" + body + "\n")
    os.chmod(p, os.stat(p).st_mode | stat.S_IEXEC)


def run(d, out):
    p = subprocess.run([os.path.join(ROOT, "tools", "handeye"), "bench", "--dir", d, "--json", out],
                       capture_output=True, text=True, timeout=60)
    return p.returncode, p.stdout + p.stderr


def check(cond, msg, text=""):
    if not cond:
        print("bench_runner: FAIL: " + msg + "\n" + text)
        sys.exit(1)


with tempfile.TemporaryDirectory() as d:
    out = os.path.join(d, "bench.json")
    rc, text = run(d, out)
    check(rc == 0 and "no benchmarks found" in text, "empty dir not reported", text)
    check(json.load(open(out)) == [], "empty dir did not write []")
    write(d, "bench_a", "echo 'BENCH a.x_us_median 1.5 us'; echo note; echo 'BENCH a.y 42 count'")
    rc, text = run(d, out)
    check(rc == 0, f"good bench: exit {rc}", text)
    recs = json.load(open(out))
    check(recs == [{"name": "a.x_us_median", "value": 1.5, "unit": "us"},
                   {"name": "a.y", "value": 42.0, "unit": "count"}], f"records {recs}")
    check("a.x_us_median" in text and "1.5" in text, "table lacks the figure", text)
    for body, what in [("echo 'BENCH b.z 1 us'; exit 3", "exit status"), ("echo nothing", "no BENCH line"),
                       ("echo 'BENCH b.z fast us'", "not a number"), ("echo 'BENCH b.z 1'", "malformed")]:
        write(d, "bench_b", body)
        rc, text = run(d, out)
        check(rc != 0 and what in text, f"failing bench ({what}) not reported: exit {rc}", text)
        check(any(r["name"] == "a.x_us_median" for r in json.load(open(out))), "good figures lost")
print("bench_runner: OK")
