// vs_skill_predict: delay compensation, the error predicted after a known motion of the tool and
// the change it makes to the regulator's proportional command.
#include "vs_internal.hpp"

#include <algorithm>
#include <cstring>

using namespace vs;

namespace {

// The argument checks of vs_skill_predict: 0 or the code to return.
int predict_check(vs_skill_kind_t kind, const vs_skill_params_t *p, const double *J,
                  const double *e, int rows, unsigned rows_valid, const double *dq) {
  if (!p || !J || !e || !dq) return VS_E_ARG;
  const int k = (int)kind;
  if (k < VS_SKILL_POSITION || k > VS_SKILL_HOLD || rows != skill_rows(kind)) return VS_E_ARG;
  if (!(rows_valid & ((1u << rows) - 1))) return VS_E_ARG;
  if (!finv(J, rows * 6) || !finv(e, rows) || !finv(dq, 6)) return VS_E_NONFINITE;
  return VS_OK;
}

double row_gain(vs_skill_kind_t kind, const vs_skill_params_t &p, int row) {
  bool align = kind == VS_SKILL_GAMMA && p.k1_align > 0 && (row == 2 || row == 3);
  return align ? p.k1_align : p.k1;
}

// J^+ (c J dq) = c dq without a solve where J^+ J = I on dq: square J with one gain, or
// translation only (full column rank) with no rotation in dq. Returns false where it does not.
bool shortcut(double du[3], double dw[3], vs_skill_kind_t kind, const vs_skill_params_t &p,
              double g, int nc, int nv, const double dq[6]) {
  const bool uniform = !(kind == VS_SKILL_GAMMA && p.k1_align > 0 && p.k1_align != p.k1);
  const bool still = dq[3] == 0 && dq[4] == 0 && dq[5] == 0;
  if (!(nc == 6 && nv == 6 && uniform) && !(nc == 3 && nv >= 3 && still)) return false;
  for (int i = 0; i < 3; i++) {
    du[i] = -g * p.k1 * dq[i];
    if (nc == 6) dw[i] = -g * p.k1 * dq[3 + i];
  }
  return true;
}

}  // namespace

int vs_skill_predict(double e_pred[VS_MAX_ROWS], double du[3], double dw[3], vs_skill_kind_t kind,
                     const vs_skill_params_t *p, const double *J, const double *e, int rows,
                     unsigned rows_valid, const double dq[6]) {
  if (!e_pred || !du || !dw) return VS_E_ARG;
  std::memset(e_pred, 0, sizeof(double) * VS_MAX_ROWS);
  std::memset(du, 0, 3 * sizeof *du);
  std::memset(dw, 0, 3 * sizeof *dw);
  int rc = predict_check(kind, p, J, e, rows, rows_valid, dq);
  if (rc) return rc;
  const unsigned all = (1u << rows) - 1;
  rows_valid &= all;
  // the regulator's gain on the measured error (adaptive: its norm over the observed rows)
  double e2 = 0;
  for (int j = 0; j < rows; j++)
    if (rows_valid & (1u << j)) e2 += e[j] * e[j];
  vs_skill_params_t pk = *p;
  pk.k1 = k1_scheduled(*p, std::sqrt(e2));
  p = &pk;
  const bool translation = kind == VS_SKILL_POSITION || kind == VS_SKILL_HOLD;
  const int nc = translation ? 3 : 6;
  const double g = rows_valid == all ? 1.0 : p->lost_gain;
  Eigen::Map<const Eigen::Matrix<double, 6, 1>> q(dq);
  int nv = 0;
  for (int j = 0; j < rows; j++) nv += (rows_valid >> j) & 1u;
  MJ Jv(nv, nc);
  VE rhs(nv);
  nv = 0;
  for (int j = 0; j < rows; j++) {
    if (!(rows_valid & (1u << j))) continue;
    Eigen::Map<const R6> row(J + 6 * j);
    double de = row.dot(q);  // the first-order change of row j over the motion
    e_pred[j] = e[j] + de;
    Jv.row(nv) = row.head(nc);
    rhs(nv) = g * row_gain(kind, *p, j) * de;
    nv++;
  }
  if (shortcut(du, dw, kind, *p, g, nc, nv, dq)) return VS_OK;
  // the regulator's inverse (vs_skill_step's SVD solve): least squares over-determined, minimum
  // norm under-determined; for a J of full rank the complete orthogonal decomposition gives the
  // same pseudo-inverse at a fraction of the cost
  Eigen::CompleteOrthogonalDecomposition<MJ> cod(Jv);
  cod.setThreshold(1e-12);
  if (cod.rank() < std::min(nv, nc)) {
    std::memset(e_pred, 0, sizeof(double) * VS_MAX_ROWS);
    return VS_E_SINGULAR;
  }
  Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1> d = -cod.solve(rhs);
  if (!d.allFinite()) {
    std::memset(e_pred, 0, sizeof(double) * VS_MAX_ROWS);
    return VS_E_NONFINITE;
  }
  for (int i = 0; i < 3; i++) du[i] = d(i);
  if (nc == 6)
    for (int i = 0; i < 3; i++) dw[i] = d(3 + i);
  return VS_OK;
}
