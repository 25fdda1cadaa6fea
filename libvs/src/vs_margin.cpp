// The online stability margin: the loop matrix of eq. 26 (vs_stability_eigs's M) fitted to the
// observed feature motion against the measured arm motion, and its eigenvalues' margin.
#include "vs_internal.hpp"

#include <cstring>

using namespace vs;

namespace {

using M6 = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>;
using V6 = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1>;

bool translation_only(int kind) { return kind == VS_SKILL_POSITION || kind == VS_SKILL_HOLD; }
bool under_determined(int kind) { return kind == VS_SKILL_ALIGN || kind == VS_SKILL_ALIGN_POINT; }

// The camera of an error row, as the skill builds its rows.
int row_camera(int kind, int xcam, int row) {
  if (translation_only(kind)) return row < 2 ? 0 : 1;
  if (kind == VS_SKILL_ALIGN_POINT && row == 4) return xcam;
  return row & 1;
}

bool params_ok(const vs_margin_params_t &p) {
  return p.window >= 1 && p.window <= VS_MARGIN_WINDOW_MAX && fin(p.len_mm) && p.len_mm > 0 &&
         fin(p.min_motion) && p.min_motion >= 0 && fin(p.max_gain) && p.max_gain > 1 &&
         fin(p.ridge) && p.ridge > 0;
}

// x and y of a sample (scaled), or VS_E_SINGULAR where J^+ does not exist.
int sample_xy(V6 &x, V6 &y, const vs_margin_t &m, const double *J, const double *de,
              const double dq[6]) {
  const int rows = skill_rows(m.kind);
  MJ Jm = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor, VS_MAX_ROWS, 6>>(
      J, rows, 6);
  Eigen::Map<const Eigen::Matrix<double, 6, 1>> q(dq);
  VE d = Eigen::Map<const VE>(de, rows);
  if (under_determined(m.kind)) {  // image rows in 1e-3 unit focal (about a pixel)
    x = 1e3 * (Jm * q);
    y = 1e3 * d;
    return VS_OK;
  }
  const int nc = m.dim;
  MJ Jc = Jm.leftCols(nc);
  Eigen::CompleteOrthogonalDecomposition<MJ> cod(Jc);
  cod.setThreshold(1e-12);
  if (cod.rank() < nc) return VS_E_SINGULAR;
  x = q.head(nc);
  y = cod.solve(d);
  for (int i = 3; i < nc; i++) {  // rotation columns in mm at len_mm
    x(i) *= m.p.len_mm;
    y(i) *= m.p.len_mm;
  }
  return VS_OK;
}

// Per camera: |de_c - J_c dq|^2 and |J_c dq|^2.
void camera_residuals(double res2[2], double pred2[2], const vs_margin_t &m, const double *J,
                      const double *de, const double dq[6]) {
  res2[0] = res2[1] = pred2[0] = pred2[1] = 0;
  for (int j = 0; j < skill_rows(m.kind); j++) {
    double p = 0;
    for (int k = 0; k < 6; k++) p += J[6 * j + k] * dq[k];
    int c = row_camera(m.kind, m.xcam, j);
    res2[c] += (de[j] - p) * (de[j] - p);
    pred2[c] += p * p;
  }
}

}  // namespace

extern "C" {

void vs_margin_params_default(vs_margin_params_t *p) {
  if (!p) return;
  p->window = 16;
  p->len_mm = 100;
  p->min_motion = 0.3;
  p->max_gain = 50;
  p->ridge = 0.03;
}

int vs_margin_init(vs_margin_t *m, vs_skill_kind_t kind, int xcam, const vs_margin_params_t *p) {
  if (!m) return VS_E_ARG;
  std::memset(m, 0, sizeof *m);
  vs_margin_params_default(&m->p);
  if (p) m->p = *p;
  if ((int)kind < VS_SKILL_POSITION || (int)kind > VS_SKILL_HOLD || (xcam != 0 && xcam != 1) ||
      !params_ok(m->p))
    return VS_E_ARG;
  m->kind = (int)kind;
  m->xcam = xcam;
  m->dim = under_determined(kind) ? skill_rows(kind) : translation_only(kind) ? 3 : 6;
  return VS_OK;
}

void vs_margin_reset(vs_margin_t *m) {
  if (!m) return;
  m->n = m->next = 0;
}

int vs_margin_add(vs_margin_t *m, const double *J, const double *de, int rows,
                  unsigned rows_valid, const double dq[6]) {
  if (!m || !J || !de || !dq || rows != skill_rows(m->kind) || m->dim < 1) return VS_E_ARG;
  if (!finv(J, rows * 6) || !finv(de, rows) || !finv(dq, 6)) return VS_E_NONFINITE;
  const unsigned all = (1u << rows) - 1;
  if ((rows_valid & all) != all) {
    m->skipped_rows++;
    return 0;
  }
  V6 x, y;
  int rc = sample_xy(x, y, *m, J, de, dq);
  if (rc) return rc;
  const double nx = x.norm();
  if (!(nx >= m->p.min_motion) || nx == 0) {
    m->skipped_small++;
    return 0;
  }
  if (!(y.norm() <= m->p.max_gain * nx)) {
    m->skipped_outlier++;
    return 0;
  }
  const int s = m->next;
  for (int i = 0; i < 6; i++) m->x[s][i] = m->y[s][i] = 0;
  for (int i = 0; i < m->dim; i++) {
    m->x[s][i] = x(i);
    m->y[s][i] = y(i);
  }
  camera_residuals(m->res2[s], m->pred2[s], *m, J, de, dq);
  m->next = (m->next + 1) % m->p.window;
  if (m->n < m->p.window) m->n++;
  return 1;
}

int vs_margin_estimate(vs_margin_out_t *out, const vs_margin_t *m) {
  if (!out || !m) return VS_E_ARG;
  std::memset(out, 0, sizeof *out);
  out->margin = 1;
  out->camera = -1;
  if (m->n < 1 || m->dim < 1) return VS_E_UNOBSERVED;
  const int n = m->dim;
  M6 Sxx = M6::Zero(n, n), Syx = M6::Zero(n, n);
  double r2[2] = {0, 0}, p2[2] = {0, 0};
  for (int s = 0; s < m->n; s++) {
    Eigen::Map<const Eigen::Matrix<double, 6, 1>> x(m->x[s]), y(m->y[s]);
    Sxx += x.head(n) * x.head(n).transpose();
    Syx += y.head(n) * x.head(n).transpose();
    for (int c = 0; c < 2; c++) {
      r2[c] += m->res2[s][c];
      p2[c] += m->pred2[s][c];
    }
  }
  // y = M x with M -> I where the window is silent (ridge relative to the mean excitation)
  const double mu = m->p.ridge * Sxx.trace() / n;
  M6 A = Sxx + mu * M6::Identity(n, n), B = Syx + mu * M6::Identity(n, n);
  // M A = B, A symmetric positive definite: M = B A^-1 = (A^-1 B^T)^T
  Eigen::LDLT<M6> ldlt(A);
  M6 M = ldlt.solve(B.transpose()).transpose();
  if (!M.allFinite()) return VS_E_NONFINITE;
  Eigen::EigenSolver<M6> es(M, false);
  if (es.info() != Eigen::Success) return VS_E_NONFINITE;
  out->n = n;
  for (int i = 0; i < n; i++) {
    out->eig_re[i] = es.eigenvalues()(i).real();
    out->eig_im[i] = es.eigenvalues()(i).imag();
  }
  out->margin = vs_margin_of_eigs(out->eig_re, out->eig_im, n);
  double ev[6], a[6][6];
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) a[i][j] = Sxx(i, j);
  if (sym_eigenvalues(ev, a, n)) {
    double lo = ev[0], hi = ev[0];
    for (int i = 1; i < n; i++) {
      lo = std::fmin(lo, ev[i]);
      hi = std::fmax(hi, ev[i]);
    }
    out->excitation = hi > 0 ? std::sqrt(std::fmax(lo, 0.0) / hi) : 0;
  }
  for (int c = 0; c < 2; c++) out->disagree[c] = p2[c] > 0 ? std::sqrt(r2[c] / p2[c]) : 0;
  out->camera = out->disagree[1] > out->disagree[0] ? 1 : 0;
  out->samples = m->n;
  return VS_OK;
}

double vs_margin_of_eigs(const double *eig_re, const double *eig_im, int n) {
  if (!eig_re || !eig_im || n < 1) return 0;
  double lo = 0;
  bool any = false;
  for (int i = 0; i < n && i < 6; i++) {
    if (std::hypot(eig_re[i], eig_im[i]) < 1e-9) continue;
    lo = any ? std::fmin(lo, eig_re[i]) : eig_re[i];
    any = true;
  }
  return any ? lo : 0;
}

}  // extern "C"
