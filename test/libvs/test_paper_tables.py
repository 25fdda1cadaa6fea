#!/usr/bin/env python3
"""The report's simulation tables (5.1) reproduced by build/bin/paper-tables, as a regression
test: --json with 3 seeds; no control cycle returned an error (failed_cycles 0); every cell
of Table 1 (RMS 3-D position error) and Table 2 (RMS position and line angle errors) within
a factor of the report's value (RATIO_LO..RATIO_HI: the report's own runs are one draw of the
noise); and the trend the report's Table 1 shows in every target column: camera 1 rotated
+5 degrees gives a larger error than no rotation, and -5 degrees a smaller one. And
docs/figures/paper-tables.txt, which docs/libvs.md includes, is what paper-tables prints now
(rewrite it with 'make figures' when the numbers change), as is
docs/figures/paper-sensitivity.txt ('tools/handeye tables --sensitivity': each alternative to a
choice the report leaves open against the defaults)."""
import json
import os
import subprocess
import unittest

BUILD = os.environ.get("HANDEYE_BUILD", os.path.join(os.path.dirname(__file__), "..", "..",
                                                     "build"))
EXE = os.path.join(BUILD, "bin", "paper-tables")
ROOT = os.environ.get("HANDEYE_ROOT", os.path.join(os.path.dirname(__file__), "..", ".."))
FIGURES = os.path.join(ROOT, "docs", "figures", "paper-tables.txt")
SENSITIVITY = os.path.join(ROOT, "docs", "figures", "paper-sensitivity.txt")
RATIO_LO, RATIO_HI = 0.25, 2.0


def tables(*args):
    r = subprocess.run([EXE, "--json", "--seeds", "3"] + list(args), capture_output=True,
                       text=True, timeout=120)
    if r.returncode != 0:
        raise AssertionError(f"paper-tables exit {r.returncode}: {r.stderr}")
    return json.loads(r.stdout)


class PaperTables(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.d = tables()

    def test_tables__docs_figures_are_current(self):
        r = subprocess.run([EXE], capture_output=True, text=True, timeout=120)
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(FIGURES) as f:
            header, blank, body = f.read().split("\n", 2)
        self.assertIn("make figures", header)
        self.assertEqual(body, r.stdout, f"{FIGURES} is out of date: run 'make figures'")

    def test_tables__docs_sensitivity_is_current(self):
        r = subprocess.run([os.path.join(ROOT, "tools", "handeye"), "tables", "--sensitivity"],
                           capture_output=True, text=True, timeout=300)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(len([ln for ln in r.stdout.splitlines() if ln.startswith("| `")]), 6)
        with open(SENSITIVITY) as f:
            header, blank, body = f.read().split("\n", 2)
        self.assertIn("make figures", header)
        self.assertEqual(body, r.stdout, f"{SENSITIVITY} is out of date: run 'make figures'")

    def test_tables__no_control_cycle_failed(self):
        self.assertEqual(self.d["failed_cycles"], 0)
        self.assertEqual((len(self.d["table1"]), len(self.d["table2"])), (15, 15))

    def test_tables__every_cell_within_a_factor_of_the_report(self):
        for c in self.d["table1"]:
            r = c["rms_mm"] / c["paper_mm"]
            self.assertTrue(RATIO_LO <= r <= RATIO_HI, f"table 1 {c}: x{r:.2f}")
        for c in self.d["table2"]:
            r = c["rms_mm"] / c["paper_mm"]
            self.assertTrue(RATIO_LO <= r <= RATIO_HI, f"table 2 {c}: x{r:.2f}")
            for ours, paper in zip(c["rms_deg"], c["paper_deg"]):
                if paper > 0.2:      # one cell of the report's config A reads 0.073 deg
                    self.assertTrue(RATIO_LO <= ours / paper <= RATIO_HI, f"table 2 {c}")

    def test_tables__rotation_sign_orders_table1_as_in_the_report(self):
        cell = {(c["baseline_mm"], c["rotation_deg"], tuple(c["target"])): c
                for c in self.d["table1"]}
        for t in {tuple(c["target"]) for c in self.d["table1"]}:
            plus, zero, minus = (cell[(0, rot, t)] for rot in (5, 0, -5))
            for key in ("rms_mm", "paper_mm"):
                self.assertGreater(plus[key], zero[key], f"{key} {t}")
                self.assertGreater(zero[key], minus[key], f"{key} {t}")


if __name__ == "__main__":
    unittest.main(verbosity=2)
