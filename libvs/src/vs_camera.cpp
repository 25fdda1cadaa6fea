// Camera model, Appendix A conversions, projections g_i (eq. 1) and h_i (eq. 2-3).
#include <cstring>

#include "vs_internal.hpp"

using namespace vs;

namespace vs {

int camera_check(const vs_camera_t &c) {
  if (!fin(c.fx) || !fin(c.fy) || !fin(c.cx) || !fin(c.cy) || !fin(c.k1) || !fin(c.k2) ||
      !fin(c.p1) || !fin(c.p2) || !fin3(c.c) || !finv(c.R, 9))
    return VS_E_NONFINITE;
  if (!(c.fx > 0) || !(c.fy > 0)) return VS_E_CAMERA;
  // R R^T = I within 1e-6 (its six distinct entries, rows r_i . r_j) and det R = r_0 . (r_1 x r_2)
  const double *R = c.R;
  for (int i = 0; i < 3; i++)
    for (int j = i; j < 3; j++) {
      double d = R[3 * i] * R[3 * j] + R[3 * i + 1] * R[3 * j + 1] + R[3 * i + 2] * R[3 * j + 2];
      if (!(std::fabs(d - (i == j ? 1.0 : 0.0)) <= 1e-6)) return VS_E_CAMERA;
    }
  double det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) +
               R[2] * (R[3] * R[7] - R[4] * R[6]);
  if (det < 0) return VS_E_CAMERA;
  return VS_OK;
}

// camera_check for the pixel conversions, which check the rig's two cameras on every call: the
// two cameras last found valid are remembered by their bytes (vs_camera_t is doubles only, no
// padding), per thread, and pass at once.
static_assert(sizeof(vs_camera_t) == 20 * sizeof(double), "vs_camera_t has padding");
static int camera_check_seen(const vs_camera_t &c) {
  thread_local vs_camera_t seen[2];
  thread_local int nseen = 0, next = 0;
  for (int k = 0; k < nseen; k++)
    if (std::memcmp(&seen[k], &c, sizeof c) == 0) return VS_OK;
  int rc = camera_check(c);
  if (rc) return rc;
  seen[next] = c;
  next ^= 1;
  if (nseen < 2) nseen++;
  return VS_OK;
}

// |(x, y)| of a vector known to be finite and of moderate size (no overflow to guard against).
inline double norm2(double x, double y) { return std::sqrt(x * x + y * y); }

int rig_check(const vs_rig_t &r) {
  for (int i = 0; i < 2; i++) {
    int rc = camera_check(r.cam[i]);
    if (rc) return rc;
  }
  if ((camC(r.cam[0]) - camC(r.cam[1])).norm() < 1e-9) return VS_E_CAMERA;  // c1 != c2 (2.1)
  return VS_OK;
}

int project_point(V2 &p, M23 *J, const vs_camera_t &cam, const V3 &P) {
  if (!P.allFinite()) return VS_E_NONFINITE;
  const auto R = camR(cam);
  V3 Pc = R * (P - camC(cam));
  if (!(Pc.z() > 1e-9)) return VS_E_BEHIND;
  p = Pc.head<2>() / Pc.z();
  if (J) {
    // eq. 9's rows: (x_i D - z_i ((P - c) . x_i)) / D^2
    J->row(0) = (R.row(0) - p.x() * R.row(2)) / Pc.z();
    J->row(1) = (R.row(1) - p.y() * R.row(2)) / Pc.z();
  }
  return VS_OK;
}

int project_line(V3 &l, V3 *m_out, const vs_camera_t &cam, const V3 &Ld, const V3 &Lv) {
  if (!Ld.allFinite() || !Lv.allFinite()) return VS_E_NONFINITE;
  V3 dc = Ld - camC(cam);
  V3 m = camR(cam) * Lv.cross(dc);  // eq. 2
  double r = m.head<2>().norm();
  if (!(r > 1e-12 * Lv.norm() * dc.norm()) || !(r > 0)) return VS_E_LINE_OF_SIGHT;
  l = m / r;  // eq. 3
  if (m_out) *m_out = m;
  return VS_OK;
}

M3 norm_jac(const V3 &m) {
  // d (m / r) / d m with r = sqrt(mx^2 + my^2). The report prints mx^2 and my^2 swapped on the
  // diagonal and -mz mx where -mz my belongs (row 3, column 2).
  double mx = m.x(), my = m.y(), mz = m.z();
  double r2 = mx * mx + my * my, r3 = r2 * std::sqrt(r2);
  M3 N;
  N << my * my, -mx * my, 0, -mx * my, mx * mx, 0, -mz * mx, -mz * my, r2;
  return N / r3;
}

M36 line_m_jac(const vs_camera_t &cam, const V3 &Ld, const V3 &Lv, const V3 &a) {
  // eq. 13: m' = R [ sk(Lv) | sk(Lv) sk(a - Ld) + sk(Ld - c) sk(Lv) ] q
  const auto R = camR(cam);
  M36 D;
  D.leftCols<3>() = R * sk(Lv);
  D.rightCols<3>() = R * (sk(Lv) * sk(a - Ld) + sk(Ld - camC(cam)) * sk(Lv));
  return D;
}

R6 line_row_jac(const vs_camera_t &cam, const V3 &Ld, const V3 &Lv, const V3 &a, const V3 &r) {
  // w^T sk(v) = (w x v)^T with w = R^T r: the rows of line_m_jac's blocks, left-multiplied
  V3 w = camR(cam).transpose() * r;
  V3 wl = w.cross(Lv);
  R6 J;
  J.head<3>() = wl.transpose();
  J.tail<3>() = (wl.cross(a - Ld) + w.cross(Ld - camC(cam)).cross(Lv)).transpose();
  return J;
}

Eigen::Matrix<double, 2, 6> point_q_jac(const M23 &G, const V3 &X, const V3 &a) {
  // X' = u + w x (X - a) = [I | sk(a - X)] q  (eq. 4)
  Eigen::Matrix<double, 2, 6> J;
  J.leftCols<3>() = G;
  J.rightCols<3>() = G * sk(a - X);
  return J;
}

}  // namespace vs

namespace {

void distort(double &xd, double &yd, const vs_camera_t &c, double x, double y) {
  double r2 = x * x + y * y;
  double rad = 1 + c.k1 * r2 + c.k2 * r2 * r2;
  xd = x * rad + 2 * c.p1 * x * y + c.p2 * (r2 + 2 * x * x);
  yd = y * rad + c.p1 * (r2 + 2 * y * y) + 2 * c.p2 * x * y;
}

int undistort(V2 &p, const vs_camera_t &c, double u, double v) {
  double xd = (u - c.cx) / c.fx, yd = (v - c.cy) / c.fy;
  double x = xd, y = yd;
  if (c.k1 == 0 && c.k2 == 0 && c.p1 == 0 && c.p2 == 0) {
    p = V2(x, y);
    return VS_OK;
  }
  for (int it = 0; it < 50; it++) {  // fixed-point iteration, then Newton-free check below
    double r2 = x * x + y * y;
    double rad = 1 + c.k1 * r2 + c.k2 * r2 * r2;
    double dx = 2 * c.p1 * x * y + c.p2 * (r2 + 2 * x * x);
    double dy = c.p1 * (r2 + 2 * y * y) + 2 * c.p2 * x * y;
    if (!(std::fabs(rad) > 1e-6)) return VS_E_UNDISTORT;
    x = (xd - dx) / rad;
    y = (yd - dy) / rad;
    if (!fin(x) || !fin(y)) return VS_E_UNDISTORT;
  }
  double xc, yc;
  distort(xc, yc, c, x, y);
  if (std::hypot(xc - xd, yc - yd) > 1e-10 * (1 + std::hypot(xd, yd))) return VS_E_UNDISTORT;
  p = V2(x, y);
  return VS_OK;
}

}  // namespace

extern "C" {

const char *vs_strerror(int code) {
  switch (code) {
    case VS_OK: return "ok";
    case VS_E_ARG: return "bad argument";
    case VS_E_NONFINITE: return "non-finite value";
    case VS_E_BEHIND: return "point behind or at a camera centre";
    case VS_E_LINE_OF_SIGHT: return "line parallel to a line of sight";
    case VS_E_BASELINE: return "point on the camera baseline";
    case VS_E_EPIPOLAR: return "line in an epipolar plane";
    case VS_E_SIGN: return "line sign assignment inconsistent between cameras";
    case VS_E_SINGULAR: return "Jacobian singular or badly conditioned";
    case VS_E_CAMERA: return "invalid camera model";
    case VS_E_DEGENERATE: return "degenerate geometry";
    case VS_E_NO_SOLUTION: return "no real solution";
    case VS_E_UNDISTORT: return "undistortion did not converge";
    case VS_E_UNOBSERVED: return "feature not observed in enough cameras";
    case VS_E_UNOBSERVABLE: return "parameter not observable from the data";
    case VS_E_NOT_CONVERGED: return "did not converge";
    default: return "unknown error";
  }
}

int vs_camera_init(vs_camera_t *out, double fx, double fy, double cx, double cy, double k1,
                   double k2, double p1, double p2, const double c[3], const double R[9]) {
  if (!out || !c || !R) return VS_E_ARG;
  vs_camera_t t;
  t.fx = fx; t.fy = fy; t.cx = cx; t.cy = cy; t.k1 = k1; t.k2 = k2; t.p1 = p1; t.p2 = p2;
  for (int i = 0; i < 3; i++) t.c[i] = c[i];
  for (int i = 0; i < 9; i++) t.R[i] = R[i];
  int rc = camera_check(t);
  if (rc) return rc;
  // re-orthonormalise (the checks allow 1e-6)
  Eigen::JacobiSVD<M3> svd(camR(t), Eigen::ComputeFullU | Eigen::ComputeFullV);
  putm3(t.R, svd.matrixU() * svd.matrixV().transpose());
  *out = t;
  return VS_OK;
}

int vs_camera_init_unit(vs_camera_t *out, const double c[3], const double R[9]) {
  return vs_camera_init(out, 1, 1, 0, 0, 0, 0, 0, 0, c, R);
}

int vs_camera_look_at(double R[9], const double c[3], const double look_at[3], const double up[3]) {
  if (!R || !c || !look_at || !up) return VS_E_ARG;
  if (!fin3(c) || !fin3(look_at) || !fin3(up)) return VS_E_NONFINITE;
  return he_look_at(R, c, look_at, up) == 0 ? VS_OK : VS_E_DEGENERATE;
}

int vs_camera_pixel_to_point(double p[2], const vs_camera_t *cam, double u_px, double v_px) {
  if (!p || !cam) return VS_E_ARG;
  if (!fin(u_px) || !fin(v_px)) return VS_E_NONFINITE;
  int rc = camera_check_seen(*cam);
  if (rc) return rc;
  V2 q;
  rc = undistort(q, *cam, u_px, v_px);
  if (rc) return rc;
  p[0] = q.x();
  p[1] = q.y();
  return VS_OK;
}

int vs_camera_point_to_pixel(double *u_px, double *v_px, const vs_camera_t *cam, const double p[2]) {
  if (!u_px || !v_px || !cam || !p) return VS_E_ARG;
  if (!fin(p[0]) || !fin(p[1])) return VS_E_NONFINITE;
  int rc = camera_check_seen(*cam);
  if (rc) return rc;
  double xd, yd;
  distort(xd, yd, *cam, p[0], p[1]);
  double u = cam->fx * xd + cam->cx, v = cam->fy * yd + cam->cy;
  if (!fin(u) || !fin(v)) return VS_E_NONFINITE;
  *u_px = u;
  *v_px = v;
  return VS_OK;
}

int vs_line_from_points(double l[3], const double x0[2], const double x1[2]) {
  if (!l || !x0 || !x1) return VS_E_ARG;
  if (!fin(x0[0]) || !fin(x0[1]) || !fin(x1[0]) || !fin(x1[1])) return VS_E_NONFINITE;
  V2 b(x1[0] - x0[0], x1[1] - x0[1]);
  double nb = b.norm();
  if (!(nb > 1e-12)) return VS_E_DEGENERATE;
  b /= nb;
  V2 n(-b.y(), b.x());  // theta + pi/2
  l[0] = n.x();
  l[1] = n.y();
  l[2] = -(n.x() * x0[0] + n.y() * x0[1]);  // p . l = 0 on the line (App. A, sign fixed)
  return VS_OK;
}

int vs_line_foot(double x[2], const double l[3], const double p[2]) {
  if (!x) return VS_E_ARG;
  x[0] = x[1] = 0;
  if (!l || !p) return VS_E_ARG;
  if (!finv(l, 3) || !fin(p[0]) || !fin(p[1])) return VS_E_NONFINITE;
  double nn = norm2(l[0], l[1]);
  if (std::fabs(nn - 1) > 1e-3) return VS_E_ARG;
  double nx = l[0] / nn, ny = l[1] / nn, off = nx * p[0] + ny * p[1] + l[2] / nn;
  x[0] = p[0] - off * nx;
  x[1] = p[1] - off * ny;
  return VS_OK;
}

int vs_line_intersect(double x[2], const double l[3], const double m[3]) {
  if (!x) return VS_E_ARG;
  x[0] = x[1] = 0;
  if (!l || !m) return VS_E_ARG;
  if (!finv(l, 3) || !finv(m, 3)) return VS_E_NONFINITE;
  V3 h = v3(l).cross(v3(m));
  if (!(std::fabs(h.z()) > 1e-9)) return VS_E_DEGENERATE;
  x[0] = h.x() / h.z();
  x[1] = h.y() / h.z();
  return VS_OK;
}

int vs_camera_pixel_line_to_line(double l[3], const vs_camera_t *cam, double u_ref_px,
                                 double v_ref_px, double nx, double ny, double d_px) {
  if (!l || !cam) return VS_E_ARG;
  if (!fin(u_ref_px) || !fin(v_ref_px) || !fin(nx) || !fin(ny) || !fin(d_px)) return VS_E_NONFINITE;
  double nn = norm2(nx, ny);
  if (std::fabs(nn - 1) > 1e-3) return VS_E_ARG;
  int rc = camera_check_seen(*cam);
  if (rc) return rc;
  nx /= nn;
  ny /= nn;
  // reference point projected onto the line, and a second point 4 px along theta = n - pi/2
  const double lpx[3] = {nx, ny, -d_px}, ref[2] = {u_ref_px, v_ref_px};
  double foot[2];
  if ((rc = vs_line_foot(foot, lpx, ref))) return rc;
  double u0 = foot[0], v0 = foot[1], bx = ny, by = -nx;
  V2 q0, q1;
  if ((rc = undistort(q0, *cam, u0 - 2 * bx, v0 - 2 * by))) return rc;
  if ((rc = undistort(q1, *cam, u0 + 2 * bx, v0 + 2 * by))) return rc;
  double a[2] = {q0.x(), q0.y()}, b[2] = {q1.x(), q1.y()};
  return vs_line_from_points(l, a, b);
}

int vs_project_point(double p[2], double *J_opt, const vs_camera_t *cam, const double P[3]) {
  if (!p || !cam || !P) return VS_E_ARG;
  V2 q;
  M23 J;
  int rc = project_point(q, J_opt ? &J : nullptr, *cam, v3(P));
  if (rc) {
    p[0] = p[1] = 0;
    if (J_opt)
      for (int i = 0; i < 6; i++) J_opt[i] = 0;
    return rc;
  }
  p[0] = q.x();
  p[1] = q.y();
  if (J_opt) {
    Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> Jo(J_opt);
    Jo = J;
  }
  return VS_OK;
}

int vs_project_line(double l[3], const vs_camera_t *cam, const double Ld[3], const double Lv[3]) {
  if (!l || !cam || !Ld || !Lv) return VS_E_ARG;
  V3 q;
  int rc = project_line(q, nullptr, *cam, v3(Ld), v3(Lv));
  if (rc) {
    l[0] = l[1] = l[2] = 0;
    return rc;
  }
  put3(l, q);
  return VS_OK;
}

}  // extern "C"
