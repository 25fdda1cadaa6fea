// vs_error_split: the part J J^+ e of a skill's error the regulator can remove, and its residual.
#include "vs_internal.hpp"

#include <cstring>

using namespace vs;

int vs_error_split(vs_error_split_t *out, vs_skill_kind_t kind, const double *J, const double *e,
                   int rows) {
  if (!out) return VS_E_ARG;
  std::memset(out, 0, sizeof *out);
  const int k = (int)kind;
  if (!J || !e || rows < 1 || rows > VS_MAX_ROWS || k < VS_SKILL_POSITION || k > VS_SKILL_HOLD)
    return VS_E_ARG;
  if (!finv(J, rows * 6) || !finv(e, rows)) return VS_E_NONFINITE;
  const bool translation = kind == VS_SKILL_POSITION || kind == VS_SKILL_HOLD;
  out->rows = rows;
  if (!translation) {  // square or minimum norm: J J^+ = I
    std::memcpy(out->e_c, e, sizeof(double) * (size_t)rows);
    return VS_OK;
  }
  if (rows < 3) {
    out->rows = 0;
    return VS_E_SINGULAR;
  }
  MJ Jt(rows, 3);
  VE ev(rows);
  for (int r = 0; r < rows; r++) {
    for (int c = 0; c < 3; c++) Jt(r, c) = J[r * 6 + c];
    ev(r) = e[r];
  }
  Eigen::JacobiSVD<MJ> svd(Jt, Eigen::ComputeThinU);
  const auto &sv = svd.singularValues();
  if (!(sv(2) > 1e-12 * sv(0))) {
    std::memset(out, 0, sizeof *out);
    return VS_E_SINGULAR;
  }
  const auto &U = svd.matrixU();  // rows x 3, orthonormal columns spanning the range of J
  VE ec = U * (U.transpose() * ev);
  for (int r = 0; r < rows; r++) {
    out->e_c[r] = ec(r);
    out->r[r] = e[r] - ec(r);
  }
  out->r_norm = (ev - ec).norm();
  return VS_OK;
}
