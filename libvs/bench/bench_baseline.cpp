// bench_baseline: the baselines of bench_baseline.h. Each is timed in batches (one clock read
// per batch, not per operation) and reported as the median over the batches, per operation.
#include "bench_baseline.h"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace {

double now_us()
{
  return std::chrono::duration<double, std::micro>(
             std::chrono::steady_clock::now().time_since_epoch()).count();
}

double median(std::vector<double> *v)
{
  std::sort(v->begin(), v->end());
  return (*v)[v->size() / 2];
}

// Keeps the compiler from dropping a computation whose result is otherwise unused.
volatile double g_sink;

}  // namespace

extern "C" double bench_baseline_qr16x6(void)
{
  constexpr int kBatch = 20, kBatches = 501;
  Eigen::Matrix<double, 16, 6> A;
  Eigen::Matrix<double, 16, 1> b;
  for (int r = 0; r < 16; r++) {
    for (int c = 0; c < 6; c++) A(r, c) = (r == c ? 4.0 : 0.0) + 1.0 / (1 + r + 2 * c) + 0.1 * ((r * 7 + c * 3) % 5);
    b(r) = 1.0 + 0.5 * r;
  }
  std::vector<double> t(kBatches);
  double acc = 0;
  for (int i = 0; i < kBatches; i++) {
    double t0 = now_us();
    for (int k = 0; k < kBatch; k++) {
      // each solve depends on the one before: nothing can be hoisted out of the loop
      A(k % 16, k % 6) += 1e-12 * acc;
      Eigen::Matrix<double, 6, 1> x = A.colPivHouseholderQr().solve(b);
      acc = x(0) + x(5);
    }
    t[i] = (now_us() - t0) / kBatch;
  }
  g_sink = acc;
  double us = median(&t);
  std::printf("BASELINE %s %.4f us\n", BENCH_BASE_QR16X6, us);
  return us;
}

extern "C" double bench_baseline_memcpy_640x480(int n)
{
  if (n != 1 && n != 2) return -1;
  const size_t bytes = (size_t)n * 640 * 480;
  constexpr int kBatch = 4, kBatches = 201;
  unsigned char *src = static_cast<unsigned char *>(std::malloc(bytes));
  unsigned char *dst = static_cast<unsigned char *>(std::malloc(bytes));
  if (!src || !dst) {
    std::free(src);
    std::free(dst);
    return -1;
  }
  for (size_t k = 0; k < bytes; k++) src[k] = (unsigned char)(k * 7);
  std::memset(dst, 0, bytes);  // the pages are mapped before the clock starts
  std::vector<double> t(kBatches);
  for (int i = 0; i < kBatches; i++) {
    double t0 = now_us();
    for (int k = 0; k < kBatch; k++) {
      std::memcpy(dst, src, bytes);
      __asm__ __volatile__("" : : "r"(dst) : "memory");  // the copy happens, every time
    }
    t[i] = (now_us() - t0) / kBatch;
  }
  g_sink = dst[bytes / 2];
  std::free(src);
  std::free(dst);
  double us = median(&t);
  std::printf("BASELINE %s %.4f us\n", n == 1 ? BENCH_BASE_MEMCPY_IMAGE : BENCH_BASE_MEMCPY_STEREO, us);
  return us;
}
