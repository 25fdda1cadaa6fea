// Appendix B: open-loop stationing motions (eq. 33-44), every candidate verified.
#include "vs_internal.hpp"

using namespace vs;

namespace {

double line_dist(const V3 &X, const V3 &d, const V3 &v) {  // distance of X from line (d; v)
  V3 w = X - d;
  return (w - v * w.dot(v)).norm();
}

// Rotation taking unit u onto unit v (eq. 37-39): axis u x v, angle atan2(|u x v|, u . v).
M3 rot_onto(const V3 &u, const V3 &v) {
  V3 k = u.cross(v);
  double s = k.norm(), c = u.dot(v);
  if (s < 1e-15) {
    if (c > 0) return M3::Identity();
    V3 p = u.unitOrthogonal();  // antiparallel: half turn about any perpendicular
    return Eigen::AngleAxisd(M_PI, p).toRotationMatrix();
  }
  return Eigen::AngleAxisd(std::atan2(s, c), k / s).toRotationMatrix();
}

// Translation along L' (direction lv through any of its points) that puts T on M' = (md; mv)
// (eq. 35-36, in a least-squares form that is exact when T, M' and L' admit a solution).
bool slide(double &s, const V3 &T, const V3 &md, const V3 &mv, const V3 &lv) {
  V3 w = T - md;
  V3 wp = w - mv * w.dot(mv), lp = lv - mv * lv.dot(mv);
  double den = lp.squaredNorm();
  if (den < 1e-18) return false;  // L' parallel to M'
  s = wp.dot(lp) / den;
  return std::isfinite(s);
}

struct Cands {
  vs_station_t c[VS_STATION_MAX * 2];
  int n = 0;
};

void add(Cands &cs, const M3 &Rm, const V3 &t, const V3 &P, const V3 &S, const V3 &T,
         const V3 &Ld, const V3 &Lv, const V3 &Md, const V3 &Mv, double tol) {
  V3 ld = Ld + t, lv = Rm * Lv;  // X' = Rm (X - Ld) + Ld + t
  V3 md = Rm * (Md - Ld) + Ld + t, mv = Rm * Mv;
  double res = std::fmax(std::fmax(line_dist(P, ld, lv), line_dist(S, ld, lv)), line_dist(T, md, mv));
  if (!(res < tol) || !Rm.allFinite() || !t.allFinite()) return;
  for (int k = 0; k < cs.n; k++) {  // duplicates
    if ((m3(cs.c[k].Rm) - Rm).cwiseAbs().maxCoeff() < 1e-9 && (v3(cs.c[k].t) - t).norm() < 1e-6 * (1 + t.norm()))
      return;
  }
  if (cs.n >= VS_STATION_MAX * 2) return;
  vs_station_t &o = cs.c[cs.n++];
  putm3(o.Rm, Rm);
  put3(o.t, t);
  o.residual = res;
}

double angle_of(const double *R) {
  double c = (R[0] + R[4] + R[8] - 1) / 2;
  return std::acos(std::fmax(-1.0, std::fmin(1.0, c)));
}

}  // namespace

extern "C" {

int vs_station_solve(vs_station_t out[VS_STATION_MAX], int *n, const double P_[3],
                     const double S_[3], const double T_[3], const double Ld_[3],
                     const double Lv_[3], const double Md_[3], const double Mv_[3]) {
  if (!out || !n || !P_ || !S_ || !T_ || !Ld_ || !Lv_ || !Md_ || !Mv_) return VS_E_ARG;
  *n = 0;
  for (int k = 0; k < VS_STATION_MAX; k++) out[k] = vs_station_t{};
  if (!fin3(P_) || !fin3(S_) || !fin3(T_) || !fin3(Ld_) || !fin3(Lv_) || !fin3(Md_) || !fin3(Mv_))
    return VS_E_NONFINITE;
  V3 P = v3(P_), S = v3(S_), T = v3(T_), Ld = v3(Ld_), Md = v3(Md_);
  V3 Lv = v3(Lv_), Mv = v3(Mv_);
  if (!(Lv.norm() > 0) || !(Mv.norm() > 0)) return VS_E_ARG;
  Lv.normalize();
  Mv.normalize();
  V3 SP = S - P, TP = T - P;
  double scale = std::fmax(std::fmax(SP.norm(), TP.norm()), std::fmax((Md - Ld).norm(), 1.0));
  if (SP.norm() < 1e-12 * scale || SP.cross(TP).norm() < 1e-9 * SP.norm() * TP.norm())
    return VS_E_DEGENERATE;
  if (Lv.cross(Mv).norm() < 1e-9) return VS_E_DEGENERATE;
  double tol = 1e-6 * scale;
  Cands cs;

  // Do L and M intersect? Closest points of the two lines.
  V3 w0 = Ld - Md;
  double b = Lv.dot(Mv), d = Lv.dot(w0), e = Mv.dot(w0), den = 1 - b * b;
  double sl = (b * e - d) / den, sm = (e - b * d) / den;
  V3 XL = Ld + sl * Lv, XM = Md + sm * Mv;
  bool intersect = (XL - XM).norm() < 1e-9 * scale;

  if (intersect) {
    // eq. 33-36: align the frame of (L, M) with the frame of (P, S, T), 4 sign choices.
    M3 RLM;
    V3 c2 = Lv.cross(Mv).normalized();
    RLM.col(0) = Lv;
    RLM.col(1) = c2;
    RLM.col(2) = Lv.cross(c2).normalized();  // = unit(Lv x (Lv x Mv))
    for (int s1 = -1; s1 <= 1; s1 += 2)
      for (int s2 = -1; s2 <= 1; s2 += 2) {
        V3 a = (s1 * SP).normalized(), bb = s2 * TP;
        V3 f2 = a.cross(bb).normalized();
        M3 RPST;
        RPST.col(0) = a;
        RPST.col(1) = f2;
        RPST.col(2) = a.cross(f2).normalized();
        M3 Rm = RPST * RLM.transpose();  // maps L_v -> +-(S-P), L_v x M_v -> the PST normal
        // translation bringing the intersection X to P, then the slide along L' (eq. 35-36)
        V3 t = P - (Rm * (XL - Ld) + Ld);
        V3 lv = Rm * Lv, mv = Rm * Mv, md = Rm * (Md - Ld) + Ld + t;
        double s;
        if (!slide(s, T, md, mv, lv)) continue;
        add(cs, Rm, t + s * lv, P, S, T, Ld, Lv, Md, Mv, tol);
      }
  }
  // eq. 37-44 (general case; also run for intersecting lines, where it finds the same motions)
  for (int s1 = -1; s1 <= 1; s1 += 2) {
    V3 dir = (s1 * SP).normalized();
    M3 R1 = rot_onto(Lv, dir);  // eq. 37-39
    // after R1 about Ld and the translation P - Ld: L' = (P; dir)
    V3 mv1 = R1 * Mv, md1 = R1 * (Md - Ld) + P;
    // rotation by th about L' with (R mv x dir) . (R (md - P) + P - T) = 0 (eq. 40-44 in the
    // axis frame): C + A cos th + B sin th = 0
    V3 w = mv1.cross(dir), r = md1 - P, D = P - T;
    V3 wperp = w - dir * w.dot(dir);
    double C = w.dot(r) + dir.dot(w) * dir.dot(D);
    double A = wperp.dot(D - dir * dir.dot(D));
    double B = dir.cross(wperp).dot(D);
    double R0 = std::hypot(A, B);
    if (!(R0 > 1e-15 * scale)) {
      if (std::fabs(C) < tol) {  // any angle works: take 0
        double s;
        if (slide(s, T, md1, mv1, dir)) add(cs, R1, P - Ld + s * dir, P, S, T, Ld, Lv, Md, Mv, tol);
      }
      continue;
    }
    double x = -C / R0;
    if (x > 1 + 1e-12 || x < -1 - 1e-12) continue;
    x = std::fmax(-1.0, std::fmin(1.0, x));
    double phi = std::atan2(B, A), ac = std::acos(x);
    for (int s2 = -1; s2 <= 1; s2 += 2) {
      double th = phi + s2 * ac;
      M3 Rt = Eigen::AngleAxisd(th, dir).toRotationMatrix();
      M3 Rm = Rt * R1;
      V3 mv = Rm * Mv, md = Rt * (md1 - P) + P;
      double s;
      if (!slide(s, T, md, mv, dir)) continue;
      add(cs, Rm, P - Ld + s * dir, P, S, T, Ld, Lv, Md, Mv, tol);
    }
  }
  if (cs.n == 0) return VS_E_NO_SOLUTION;
  // sort by rotation angle, keep at most VS_STATION_MAX
  for (int i = 1; i < cs.n; i++)
    for (int j = i; j > 0 && angle_of(cs.c[j].Rm) < angle_of(cs.c[j - 1].Rm); j--) {
      vs_station_t tmp = cs.c[j];
      cs.c[j] = cs.c[j - 1];
      cs.c[j - 1] = tmp;
    }
  int m = cs.n < VS_STATION_MAX ? cs.n : VS_STATION_MAX;
  for (int k = 0; k < m; k++) out[k] = cs.c[k];
  *n = m;
  return VS_OK;
}

int vs_station_apply(double Xo[3], double Vo_opt[3], const vs_station_t *st, const double Ld[3],
                     const double X[3], const double V_opt[3]) {
  if (!Xo || !st || !Ld || !X) return VS_E_ARG;
  if (!fin3(Ld) || !fin3(X) || (V_opt && !fin3(V_opt)) || !finv(st->Rm, 9) || !fin3(st->t))
    return VS_E_NONFINITE;
  M3 Rm = m3(st->Rm);
  put3(Xo, Rm * (v3(X) - v3(Ld)) + v3(Ld) + v3(st->t));
  if (Vo_opt && V_opt) put3(Vo_opt, Rm * v3(V_opt));
  return VS_OK;
}

}  // extern "C"
