// Small dense kernels of the control cycle, fixed-size and allocation-free: the eigenvalues of a
// symmetric matrix of up to 6x6 (the singular values of the regulator's J) and a 6x6 LU solve
// with partial pivoting (its square J). Eigen's general solvers give the same results; these
// skip their dispatch for the one size the cycle has.
#include "vs_internal.hpp"

namespace vs {

namespace {

// Householder reduction of the symmetric a (n x n, both triangles) to tridiagonal form: its
// diagonal d, its off-diagonal e (e[i] couples rows i and i + 1). a is overwritten.
void tridiagonalise(double d[6], double e[6], double a[6][6], int n) {
  for (int k = 0; k + 2 < n; k++) {
    double alpha = 0;
    for (int i = k + 1; i < n; i++) alpha += a[i][k] * a[i][k];
    const double x0 = a[k + 1][k], sig = std::sqrt(alpha);
    const double beta = x0 >= 0 ? -sig : sig;  // the new off-diagonal
    double v[6] = {0}, p[6] = {0};
    v[k + 1] = x0 - beta;
    for (int i = k + 2; i < n; i++) v[i] = a[i][k];
    const double vtv = alpha - x0 * x0 + v[k + 1] * v[k + 1];
    if (!(sig > 0) || !(vtv > 0)) {  // the column is already reduced
      e[k] = x0;
      continue;
    }
    const double tau = 2 / vtv;
    double K = 0;
    for (int i = k + 1; i < n; i++) {
      double s = 0;
      for (int j = k + 1; j < n; j++) s += a[i][j] * v[j];
      p[i] = tau * s;
      K += v[i] * p[i];
    }
    K *= tau / 2;
    for (int i = k + 1; i < n; i++) p[i] -= K * v[i];
    for (int i = k + 1; i < n; i++)
      for (int j = k + 1; j < n; j++) a[i][j] -= v[i] * p[j] + p[i] * v[j];
    e[k] = beta;
  }
  if (n >= 2) e[n - 2] = a[n - 1][n - 2];
  e[n - 1] = 0;
  for (int i = 0; i < n; i++) d[i] = a[i][i];
}

// One implicit QL step with a Wilkinson shift on the unreduced block l..m of the tridiagonal.
void ql_step(double d[6], double e[6], int l, int m) {
  double g = (d[l + 1] - d[l]) / (2 * e[l]);
  double r = std::sqrt(g * g + 1);
  g = d[m] - d[l] + e[l] / (g + (g >= 0 ? r : -r));
  double s = 1, c = 1, p = 0;
  for (int i = m - 1; i >= l; i--) {
    const double f = s * e[i], b = c * e[i];
    r = std::sqrt(f * f + g * g);
    e[i + 1] = r;
    if (r == 0) {  // an exact split: deflate and let the caller start again
      d[i + 1] -= p;
      e[m] = 0;
      return;
    }
    s = f / r;
    c = g / r;
    g = d[i + 1] - p;
    r = (d[i] - g) * s + 2 * c * b;
    p = s * r;
    d[i + 1] = g + p;
    g = c * r - b;
  }
  d[l] -= p;
  e[l] = g;
  e[m] = 0;
}

}  // namespace

bool sym_eigenvalues(double d[6], double a[6][6], int n) {
  double e[6];
  tridiagonalise(d, e, a, n);
  for (int l = 0; l < n; l++) {
    for (int iter = 0;; iter++) {
      int m = l;
      while (m + 1 < n && !(std::fabs(e[m]) <= 0x1p-53 * (std::fabs(d[m]) + std::fabs(d[m + 1]))))
        m++;
      if (m == l) break;
      if (iter == 60) return false;
      ql_step(d, e, l, m);
    }
  }
  for (int i = 0; i < n; i++)
    if (!fin(d[i])) return false;
  return true;
}

bool Lu6::compute(const Eigen::Matrix<double, 6, 6> &A) {
  for (int r = 0; r < 6; r++)
    for (int c = 0; c < 6; c++) lu[r][c] = A(r, c);
  for (int k = 0; k < 6; k++) {
    int pr = k;
    for (int r = k + 1; r < 6; r++)
      if (std::fabs(lu[r][k]) > std::fabs(lu[pr][k])) pr = r;
    perm[k] = pr;
    if (!(lu[pr][k] != 0) || !fin(lu[pr][k])) return false;
    if (pr != k)
      for (int c = 0; c < 6; c++) std::swap(lu[k][c], lu[pr][c]);
    const double inv = 1 / lu[k][k];
    for (int r = k + 1; r < 6; r++) {
      const double f = lu[r][k] *= inv;
      for (int c = k + 1; c < 6; c++) lu[r][c] -= f * lu[k][c];
    }
  }
  return true;
}

void Lu6::solve(double x[6], const double b[6]) const {
  for (int i = 0; i < 6; i++) x[i] = b[i];
  for (int k = 0; k < 6; k++) std::swap(x[k], x[perm[k]]);
  for (int r = 1; r < 6; r++)
    for (int c = 0; c < r; c++) x[r] -= lu[r][c] * x[c];
  for (int r = 5; r >= 0; r--) {
    for (int c = r + 1; c < 6; c++) x[r] -= lu[r][c] * x[c];
    x[r] /= lu[r][r];
  }
}

}  // namespace vs
