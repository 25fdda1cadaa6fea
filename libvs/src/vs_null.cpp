// The secondary task's projection onto the null space of a skill's Jacobian, (I - J^+ J) q2.
#include "vs_internal.hpp"

#include <cstring>

using namespace vs;

extern "C" int vs_null_project(double q_out[6], const double *J, int rows, unsigned rows_valid,
                               const double q2[6]) {
  if (!q_out) return VS_E_ARG;
  double q[6];
  if (!J || !q2 || rows < 1 || rows > VS_MAX_ROWS || !(rows_valid & ((1u << rows) - 1))) {
    std::memset(q_out, 0, 6 * sizeof *q_out);
    return VS_E_ARG;
  }
  if (!finv(J, rows * 6) || !finv(q2, 6)) {
    std::memset(q_out, 0, 6 * sizeof *q_out);
    return VS_E_NONFINITE;
  }
  std::memcpy(q, q2, sizeof q);
  int nv = 0;
  for (int j = 0; j < rows; j++) nv += (rows_valid >> j) & 1u;
  MJ Jv(nv, 6);
  nv = 0;
  for (int j = 0; j < rows; j++)
    if (rows_valid & (1u << j)) Jv.row(nv++) = Eigen::Map<const R6>(J + 6 * j);
  // the row space of J from its SVD: q - V_r V_r^T q removes every component J sees
  Eigen::JacobiSVD<MJ> svd(Jv, Eigen::ComputeFullV);
  const auto &sv = svd.singularValues();
  Eigen::Map<Eigen::Matrix<double, 6, 1>> qm(q);
  Eigen::Matrix<double, 6, 1> out = qm;
  const double smax = sv.size() ? sv(0) : 0.0;
  for (int k = 0; k < sv.size(); k++) {
    if (!(sv(k) > 1e-9 * smax)) break;
    const Eigen::Matrix<double, 6, 1> v = svd.matrixV().col(k);
    out -= v * v.dot(qm);
  }
  if (!out.allFinite()) {
    std::memset(q_out, 0, 6 * sizeof *q_out);
    return VS_E_NONFINITE;
  }
  for (int i = 0; i < 6; i++) q_out[i] = out(i);
  return VS_OK;
}
