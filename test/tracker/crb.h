// The Cramér–Rao bound of a corner tracked from two edge segments (docs/tracker.md, "The
// Cramér–Rao bound"): the lowest RMS error any unbiased estimator can reach from the pixels of
// the tracker's two segments, for the renderer's edge (an exact-coverage, area-sampled step
// between grey A and grey B, no blur) under Gaussian noise of sigma grey levels.
//
// Each arm is a half-plane edge through the corner P: I_k = A + (B - A) c_k(d, theta), c_k the
// area of pixel k on the +n side of the line n.(x - P) = d, n = (-sin theta, cos theta). Its
// parameters (d, theta, A, B); moving the line by dd along n changes c_k by -L_k dd, turning it
// about P by dtheta by -M_k dtheta, with L_k the length of the line's chord in pixel k and M_k
// the integral of the arc parameter t (from P) over that chord. The Fisher information is
// F = sum_k g_k g_k^T / sigma^2 with g_k = ((B - A)(-L_k), (B - A)(-M_k), 1 - c_k, c_k) over the
// segment's pixels: the rows (or columns) its scan crosses, within its search window. The
// bound of d at P is (F^-1)_dd; lines through P turned by dtheta still meet at P, so the corner
// moves by N^-1 (dd1, dd2) with N's rows the two normals, and its covariance is
// N^-1 diag(var d1, var d2) N^-T. The two segments' pixels are disjoint: independent errors.
#ifndef TEST_TRACKER_CRB_H
#define TEST_TRACKER_CRB_H
#include <algorithm>
#include <cmath>
#include <vector>

// The tracker's segment geometry: a segment of length_px starting gap_px from the corner along
// its arm, scanned along image rows when the arm is more vertical than horizontal (columns
// otherwise), searched +-search_px across it (trk_edge.cpp, trk_track.cpp).
struct CrbSegment {
  double length_px = 20, gap_px = 2, search_px = 10;
};

// One pixel of a segment: its centre (x, y).
struct CrbPixel {
  int x, y;
};

// The pixels of the segment of the arm leaving corner (px, py) at angle a (rad): every pixel of
// the rows (columns) the segment's scan crosses within its search window.
inline std::vector<CrbPixel> crb_segment_pixels(double px, double py, double a, const CrbSegment &g)
{
  double ux = std::cos(a), uy = std::sin(a);
  bool rows = std::fabs(uy) >= std::fabs(ux);
  double off = g.gap_px + 0.5 * g.length_px;
  double cs = rows ? px + off * ux : py + off * uy, cl = rows ? py + off * uy : px + off * ux;
  double us = rows ? ux : uy, ul = rows ? uy : ux;
  double half = 0.5 * g.length_px * std::fabs(ul), slope = us / ul;
  int l0 = (int)std::ceil(cl - half), l1 = (int)std::floor(cl + half);
  int R = (int)std::ceil(g.search_px / std::fabs(ul)) + 1;
  std::vector<CrbPixel> out;
  for (int l = l0; l <= l1; l++) {
    int kc = (int)std::lround(cs + (l - cl) * slope);
    for (int k = kc - R; k <= kc + R; k++) out.push_back(rows ? CrbPixel{k, l} : CrbPixel{l, k});
  }
  return out;
}

// Area of pixel (i, j) on the side n.(x - p) > d of a line (unit normal n).
inline double crb_halfplane_coverage(int i, int j, double px, double py, double nx, double ny,
                                     double d)
{
  double vx[4] = {i - 0.5, i + 0.5, i + 0.5, i - 0.5}, vy[4] = {j - 0.5, j - 0.5, j + 0.5, j + 0.5};
  double cx[8], cy[8];
  int m = 0;
  for (int k = 0; k < 4; k++) {  // Sutherland–Hodgman against one plane
    int k1 = (k + 1) % 4;
    double f0 = nx * (vx[k] - px) + ny * (vy[k] - py) - d;
    double f1 = nx * (vx[k1] - px) + ny * (vy[k1] - py) - d;
    if (f0 > 0) cx[m] = vx[k], cy[m] = vy[k], m++;
    if ((f0 > 0) != (f1 > 0)) {
      double s = f0 / (f0 - f1);
      cx[m] = vx[k] + s * (vx[k1] - vx[k]), cy[m] = vy[k] + s * (vy[k1] - vy[k]), m++;
    }
  }
  double area = 0;
  for (int k = 0; k < m; k++) area += cx[k] * cy[(k + 1) % m] - cx[(k + 1) % m] * cy[k];
  return 0.5 * std::fabs(area);
}

// The chord of the line p + t u (|u| = 1) in pixel (i, j): its length L and the integral M of t
// over it (0, 0 when the line misses the pixel).
inline void crb_chord(int i, int j, double px, double py, double ux, double uy, double *L,
                      double *M)
{
  double t0 = -1e300, t1 = 1e300;
  const double lo[2] = {i - 0.5 - px, j - 0.5 - py}, u[2] = {ux, uy};
  for (int c = 0; c < 2; c++) {
    if (std::fabs(u[c]) < 1e-15) {
      if (lo[c] > 0 || lo[c] + 1 < 0) t1 = t0;
      continue;
    }
    double a = lo[c] / u[c], b = (lo[c] + 1) / u[c];
    t0 = std::max(t0, std::min(a, b)), t1 = std::min(t1, std::max(a, b));
  }
  if (t1 <= t0) {
    *L = *M = 0;
    return;
  }
  *L = t1 - t0;
  *M = 0.5 * (t1 * t1 - t0 * t0);
}

// Inverts the symmetric positive definite n x n matrix a (row-major, n <= 8) into inv
// (Gauss–Jordan). False if it is singular.
inline bool crb_invert(const double *a, int n, double *inv)
{
  double m[8][16];
  for (int r = 0; r < n; r++)
    for (int c = 0; c < 2 * n; c++) m[r][c] = c < n ? a[r * n + c] : (c - n == r);
  for (int c = 0; c < n; c++) {
    int piv = c;
    for (int r = c + 1; r < n; r++)
      if (std::fabs(m[r][c]) > std::fabs(m[piv][c])) piv = r;
    if (std::fabs(m[piv][c]) < 1e-300) return false;
    for (int k = 0; k < 2 * n; k++) std::swap(m[c][k], m[piv][k]);
    double p = m[c][c];
    for (int k = 0; k < 2 * n; k++) m[c][k] /= p;
    for (int r = 0; r < n; r++)
      if (r != c) {
        double f = m[r][c];
        for (int k = 0; k < 2 * n; k++) m[r][k] -= f * m[c][k];
      }
  }
  for (int r = 0; r < n; r++)
    for (int c = 0; c < n; c++) inv[r * n + c] = m[r][c + n];
  return true;
}

// Fisher information F (4 x 4, row-major; parameters d, theta, A, B) of the edge through
// (px, py) at angle a from the pixels pix, contrast B - A grey levels, noise sigma grey levels.
inline void crb_edge_fisher(double px, double py, double a, double A, double B, double sigma,
                            const std::vector<CrbPixel> &pix, double F[16])
{
  double ux = std::cos(a), uy = std::sin(a), nx = -uy, ny = ux;
  std::fill(F, F + 16, 0.0);
  for (const CrbPixel &q : pix) {
    double L, M;
    crb_chord(q.x, q.y, px, py, ux, uy, &L, &M);
    double c = crb_halfplane_coverage(q.x, q.y, px, py, nx, ny, 0.0);
    double g[4] = {-(B - A) * L, -(B - A) * M, 1 - c, c};
    for (int r = 0; r < 4; r++)
      for (int k = 0; k < 4; k++) F[r * 4 + k] += g[r] * g[k] / (sigma * sigma);
  }
}

// The bound on the variance of the offset d at (px, py) of the arm at angle a: (F^-1)_dd.
inline double crb_offset_var(double px, double py, double a, double A, double B, double sigma,
                             const CrbSegment &g)
{
  double F[16], C[16];
  crb_edge_fisher(px, py, a, A, B, sigma, crb_segment_pixels(px, py, a, g), F);
  return crb_invert(F, 4, C) ? C[0] : INFINITY;
}

// The corner's covariance trace (px^2) from the offset variances v1, v2 of its arms at angles
// a1, a2: N^-1 diag(v1, v2) N^-T, N = [n1; n2].
inline double crb_corner_trace(double a1, double a2, double v1, double v2)
{
  double n1x = -std::sin(a1), n1y = std::cos(a1), n2x = -std::sin(a2), n2y = std::cos(a2);
  double det = n1x * n2y - n1y * n2x;
  // N^-1 = [n2y -n1y; -n2x n1x] / det: columns k = 1, 2 scale v1, v2
  return (v1 * (n2y * n2y + n2x * n2x) + v2 * (n1y * n1y + n1x * n1x)) / (det * det);
}

// The bound on the corner's mean squared error (px^2) at (px, py) with arms at a1, a2, for the
// rendered edge of contrast B - A, noise sigma and 8-bit quantisation (its variance 1/12 added).
inline double crb_corner_mse(double px, double py, double a1, double a2, double A, double B,
                             double sigma, const CrbSegment &g)
{
  double s = std::sqrt(sigma * sigma + 1.0 / 12.0);
  return crb_corner_trace(a1, a2, crb_offset_var(px, py, a1, A, B, s, g),
                          crb_offset_var(px, py, a2, A, B, s, g));
}
#endif
