/* bench_baseline — the bare baselines the benches (make bench) print beside their timing
 * figures, timed in the same process run, so that a figure reads as a ratio to work of a known
 * kind on the same machine under the same load:
 *   - compute figures: a ColPivHouseholderQR solve of a fixed-size 16x6 least squares (Eigen,
 *     the optimisation level of libvs: the size of the daemon's pose law);
 *   - image figures: a memcpy of one 640x480 8-bit image, or of a stereo pair of them.
 * Each function times its baseline (median per operation over a few thousand operations, wall
 * clock) and prints 'BASELINE <name> <value> us' on stdout. A figure names its baseline at the
 * end of its line: 'BENCH <name> <value> <unit> baseline=<baseline name>' (tools/handeye bench
 * reads both and writes the ratio). C++ inside, callable from C; no exception crosses, and each
 * function frees what it allocates. */
#ifndef BENCH_BASELINE_H
#define BENCH_BASELINE_H

#ifdef __cplusplus
extern "C" {
#endif

/* The baselines' names, for the BASELINE lines and the baseline= of the BENCH lines. */
#define BENCH_BASE_QR16X6 "base.qr16x6_solve_us_median"
#define BENCH_BASE_MEMCPY_IMAGE "base.memcpy_640x480_us_median"
#define BENCH_BASE_MEMCPY_STEREO "base.memcpy_stereo640x480_us_median"

/* Times the least-squares solve x = argmin |A x - b| of a fixed, well-conditioned 16x6 A by
 * Eigen's ColPivHouseholderQR (decomposition + solve) and prints the BASELINE line of
 * BENCH_BASE_QR16X6. Returns the median time of one solve, us. */
double bench_baseline_qr16x6(void);

/* Times a memcpy of n 640x480 8-bit images (n = 1: BENCH_BASE_MEMCPY_IMAGE, n = 2: one buffer
 * of the stereo pair, BENCH_BASE_MEMCPY_STEREO) between two buffers of its own and prints that
 * BASELINE line. Returns the median time of one copy, us, or -1 (nothing printed) for another n
 * or when the buffers cannot be allocated. */
double bench_baseline_memcpy_640x480(int n);

#ifdef __cplusplus
}
#endif

#endif
