#!/usr/bin/env python3
"""The fault tests' freeze credit (F.frozen_credit, F.FreezeWatch) without a system: each freeze
credited at most FREEZE_CAP_S, the span's credit at most FREEZE_TOTAL_CAP_S, only the overlap
with the span counted; and the sleeper does not report CPU contention (busy processes on every
core for 1 s) as a freeze."""
import multiprocessing
import os
import time
import unittest

import fhelpers as F


def _spin(t_end):
    while time.time() < t_end:
        pass


class FreezeCredit(unittest.TestCase):
    def test_faults__freeze_credit_one_freeze_is_capped(self):
        self.assertAlmostEqual(F.frozen_credit([(10.0, 0.1)], 9.0, 11.0), 0.1)
        self.assertAlmostEqual(F.frozen_credit([(10.0, 3.0)], 9.0, 20.0), F.FREEZE_CAP_S)

    def test_faults__freeze_credit_counts_the_overlap_only(self):
        self.assertAlmostEqual(F.frozen_credit([(10.0, 0.2)], 10.1, 11.0), 0.1)
        self.assertAlmostEqual(F.frozen_credit([(10.0, 0.2)], 9.0, 10.05), 0.05)
        self.assertEqual(F.frozen_credit([(10.0, 0.2)], 11.0, 12.0), 0.0)

    def test_faults__freeze_credit_total_is_capped(self):
        many = [(10.0 + i, 0.2) for i in range(10)]
        self.assertAlmostEqual(F.frozen_credit(many, 9.0, 11.5), 2 * 0.2)
        self.assertAlmostEqual(F.frozen_credit(many, 9.0, 30.0), F.FREEZE_TOTAL_CAP_S)

    def test_faults__freeze_watch_does_not_count_contention(self):
        watch = F.FreezeWatch()
        time.sleep(0.3)
        t0 = time.time()
        spinners = [multiprocessing.Process(target=_spin, args=(t0 + 1.0,))
                    for _ in range(4 * (os.cpu_count() or 1))]
        for p in spinners:
            p.start()
        for p in spinners:
            p.join()
        t1 = time.time()
        frozen = watch.frozen_within(t0, t1)
        print(f"MEASURED contention.host_frozen_s {frozen:.3f}")
        self.assertLess(frozen, F.FREEZE_CAP_S, "CPU contention is not credited as a freeze")


if __name__ == "__main__":
    unittest.main()
