#!/usr/bin/env python3
"""bench_runner: tools/handeye bench against fake benches in a temp dir: good figures are
tabulated and written as {"name","value","unit"} records, a figure with a baseline also with
its "baseline" and "ratio" (value / baseline, units converted); a bench that exits non-zero,
prints no BENCH line or a malformed one, a malformed, repeated or non-positive BASELINE line, a
figure naming a baseline its own bench did not print (named in the failure) or one in a unit
that cannot be compared makes the runner exit non-zero; an empty dir is reported and exits 0
with []."""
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
    write(d, "bench_a", "echo 'BENCH a.x_us_median 1.5 us'; echo note; echo 'BENCH a.y 42 count'; "
                        "echo 'BENCH a.t_ms 0.005 ms baseline=base.q'; echo 'BASELINE base.q 2.5 us'; "
                        "echo 'BENCH a.u_us 7.5 us baseline=base.q'")
    rc, text = run(d, out)
    check(rc == 0, f"good bench: exit {rc}", text)
    recs = json.load(open(out))
    base = {"name": "base.q", "value": 2.5, "unit": "us"}
    want = [{"name": "a.x_us_median", "value": 1.5, "unit": "us"},
            {"name": "a.y", "value": 42.0, "unit": "count"},
            {"name": "a.t_ms", "value": 0.005, "unit": "ms", "baseline": base, "ratio": 2.0},
            {"name": "a.u_us", "value": 7.5, "unit": "us", "baseline": base, "ratio": 3.0}]
    check(len(recs) == len(want), f"records {recs}")
    for r, w in zip(recs, want):
        check(r.keys() == w.keys(), f"record {r}: want the keys of {w}")
        check(all(r[k] == w[k] for k in w if k != "ratio"), f"record {r}: want {w}")
        check("ratio" not in w or abs(r["ratio"] - w["ratio"]) < 1e-12, f"ratio of {r}: want {w.get('ratio')}")
    check("a.x_us_median" in text and "1.5" in text, "table lacks the figure", text)
    row = [ln for ln in text.splitlines() if ln.startswith("a.t_ms ")]
    check(len(row) == 1 and row[0].split()[3:] == ["base.q", "2.5", "us", "2"],
          "table row of a.t_ms lacks its baseline (name, value, unit) and ratio", text)
    check("BASELINE" not in text, "BASELINE lines passed through as bench output", text)

    def failure_lines(text):
        return "\n".join(ln for ln in text.splitlines() if "FAILED" in ln)

    # base.q is printed by bench_a: a figure of bench_b cannot refer to it (its own run only)
    for body, what in [("echo 'BENCH b.z 1 us'; exit 3", ["exit status"]), ("echo nothing", ["no BENCH line"]),
                       ("echo 'BENCH b.z fast us'", ["not a number"]), ("echo 'BENCH b.z 1'", ["malformed"]),
                       ("echo 'BENCH b.z 1 us baseline=base.nope'; echo 'BASELINE base.r 1 us'",
                        ["b.z", "base.nope", "did not print"]),
                       ("echo 'BENCH b.z 1 us baseline=base.q'", ["b.z", "base.q", "did not print"]),
                       ("echo 'BENCH b.z 1 us baseline='; echo 'BASELINE base.r 1 us'", ["malformed"]),
                       ("echo 'BENCH b.z 1 us base.r'; echo 'BASELINE base.r 1 us'", ["malformed"]),
                       ("echo 'BENCH b.z 1 us'; echo 'BASELINE base.r 1'", ["malformed", "BASELINE base.r 1"]),
                       ("echo 'BENCH b.z 1 us'; echo 'BASELINE base.r quick us'", ["not a number"]),
                       ("echo 'BENCH b.z 1 us baseline=base.r'; echo 'BASELINE base.r 0 us'",
                        ["base.r", "not positive"]),
                       ("echo 'BASELINE base.r 1 us'; echo 'BENCH b.z 1 us baseline=base.r'; "
                        "echo 'BASELINE base.r 2 us'", ["base.r", "twice"]),
                       ("echo 'BENCH b.z 1 px baseline=base.r'; echo 'BASELINE base.r 1 us'",
                        ["b.z", "base.r", "not comparable"])]:
        write(d, "bench_b", body)
        rc, text = run(d, out)
        fails = failure_lines(text)
        check(rc != 0 and all(w in fails for w in what), f"failing bench ({what}) not reported: exit {rc}", text)
        check(any(r["name"] == "a.x_us_median" for r in json.load(open(out))), "good figures lost")
print("bench_runner: OK")
