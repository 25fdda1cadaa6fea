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

// The points P, S, T, the lines L = (Ld; Lv) and M = (Md; Mv) (unit directions), and the scale
// of the problem that sets its tolerances.
struct Problem {
  V3 P, S, T, Ld, Lv, Md, Mv;
  V3 SP, TP;
  double scale, tol;
};

void add(Cands &cs, const Problem &pb, const M3 &Rm, const V3 &t) {
  add(cs, Rm, t, pb.P, pb.S, pb.T, pb.Ld, pb.Lv, pb.Md, pb.Mv, pb.tol);
}

// eq. 33-36 for intersecting L and M (meeting at XL): align the frame of (L, M) with the frame
// of (P, S, T), 4 sign choices.
void intersecting(Cands &cs, const Problem &pb, const V3 &XL) {
  const V3 &Lv = pb.Lv, &Mv = pb.Mv, &Ld = pb.Ld, &Md = pb.Md;
  M3 RLM;
  V3 c2 = Lv.cross(Mv).normalized();
  RLM.col(0) = Lv;
  RLM.col(1) = c2;
  RLM.col(2) = Lv.cross(c2).normalized();  // = unit(Lv x (Lv x Mv))
  for (int s1 = -1; s1 <= 1; s1 += 2)
    for (int s2 = -1; s2 <= 1; s2 += 2) {
      V3 a = (s1 * pb.SP).normalized(), bb = s2 * pb.TP;
      V3 f2 = a.cross(bb).normalized();
      M3 RPST;
      RPST.col(0) = a;
      RPST.col(1) = f2;
      RPST.col(2) = a.cross(f2).normalized();
      M3 Rm = RPST * RLM.transpose();  // maps L_v -> +-(S-P), L_v x M_v -> the PST normal
      // translation bringing the intersection X to P, then the slide along L' (eq. 35-36)
      V3 t = pb.P - (Rm * (XL - Ld) + Ld);
      V3 lv = Rm * Lv, mv = Rm * Mv, md = Rm * (Md - Ld) + Ld + t;
      double s;
      if (!slide(s, pb.T, md, mv, lv)) continue;
      add(cs, pb, Rm, t + s * lv);
    }
}

// eq. 37-44 for one sense s1 of L' along S - P.
void general(Cands &cs, const Problem &pb, int s1) {
  const V3 &P = pb.P, &T = pb.T, &Ld = pb.Ld;
  V3 dir = (s1 * pb.SP).normalized();
  M3 R1 = rot_onto(pb.Lv, dir);  // eq. 37-39
  // after R1 about Ld and the translation P - Ld: L' = (P; dir)
  V3 mv1 = R1 * pb.Mv, md1 = R1 * (pb.Md - Ld) + P;
  // rotation by th about L' with (R mv x dir) . (R (md - P) + P - T) = 0 (eq. 40-44 in the
  // axis frame): C + A cos th + B sin th = 0
  V3 w = mv1.cross(dir), r = md1 - P, D = P - T;
  V3 wperp = w - dir * w.dot(dir);
  double C = w.dot(r) + dir.dot(w) * dir.dot(D);
  double A = wperp.dot(D - dir * dir.dot(D));
  double B = dir.cross(wperp).dot(D);
  double R0 = std::hypot(A, B);
  if (!(R0 > 1e-15 * pb.scale)) {
    double s;
    if (std::fabs(C) < pb.tol && slide(s, T, md1, mv1, dir))  // any angle works: take 0
      add(cs, pb, R1, P - Ld + s * dir);
    return;
  }
  double x = -C / R0;
  if (x > 1 + 1e-12 || x < -1 - 1e-12) return;
  x = std::fmax(-1.0, std::fmin(1.0, x));
  double phi = std::atan2(B, A), ac = std::acos(x);
  for (int s2 = -1; s2 <= 1; s2 += 2) {
    double th = phi + s2 * ac;
    M3 Rt = Eigen::AngleAxisd(th, dir).toRotationMatrix();
    M3 Rm = Rt * R1;
    V3 mv = Rm * pb.Mv, md = Rt * (md1 - P) + P;
    double s;
    if (!slide(s, T, md, mv, dir)) continue;
    add(cs, pb, Rm, P - Ld + s * dir);
  }
}

// Sorted by rotation angle.
void sort_by_angle(Cands &cs) {
  for (int i = 1; i < cs.n; i++)
    for (int j = i; j > 0 && angle_of(cs.c[j].Rm) < angle_of(cs.c[j - 1].Rm); j--) {
      vs_station_t tmp = cs.c[j];
      cs.c[j] = cs.c[j - 1];
      cs.c[j - 1] = tmp;
    }
}

bool all_fin3(const double *const *v, int n) {
  for (int i = 0; i < n; i++)
    if (!fin3(v[i])) return false;
  return true;
}

// The problem from the C inputs; VS_E_ARG for a zero direction, VS_E_DEGENERATE when P, S, T
// are collinear or L and M parallel.
int problem_of(Problem &pb, const double *const in[7]) {
  pb.P = v3(in[0]), pb.S = v3(in[1]), pb.T = v3(in[2]), pb.Ld = v3(in[3]), pb.Md = v3(in[5]);
  pb.Lv = v3(in[4]), pb.Mv = v3(in[6]);
  if (!(pb.Lv.norm() > 0) || !(pb.Mv.norm() > 0)) return VS_E_ARG;
  pb.Lv.normalize();
  pb.Mv.normalize();
  pb.SP = pb.S - pb.P, pb.TP = pb.T - pb.P;
  const V3 &SP = pb.SP, &TP = pb.TP;
  pb.scale = std::fmax(std::fmax(SP.norm(), TP.norm()), std::fmax((pb.Md - pb.Ld).norm(), 1.0));
  if (SP.norm() < 1e-12 * pb.scale || SP.cross(TP).norm() < 1e-9 * SP.norm() * TP.norm())
    return VS_E_DEGENERATE;
  if (pb.Lv.cross(pb.Mv).norm() < 1e-9) return VS_E_DEGENERATE;
  pb.tol = 1e-6 * pb.scale;
  return VS_OK;
}

}  // namespace

extern "C" {

int vs_station_solve(vs_station_t out[VS_STATION_MAX], int *n, const double P_[3],
                     const double S_[3], const double T_[3], const double Ld_[3],
                     const double Lv_[3], const double Md_[3], const double Mv_[3]) {
  const double *const in[7] = {P_, S_, T_, Ld_, Lv_, Md_, Mv_};
  for (int i = 0; i < 7; i++)
    if (!in[i]) return VS_E_ARG;
  if (!out || !n) return VS_E_ARG;
  *n = 0;
  for (int k = 0; k < VS_STATION_MAX; k++) out[k] = vs_station_t{};
  if (!all_fin3(in, 7)) return VS_E_NONFINITE;
  Problem pb;
  int rc = problem_of(pb, in);
  if (rc) return rc;
  Cands cs;
  // Do L and M intersect? Closest points of the two lines.
  const V3 &Ld = pb.Ld, &Lv = pb.Lv, &Md = pb.Md, &Mv = pb.Mv;
  V3 w0 = Ld - Md;
  double b = Lv.dot(Mv), d = Lv.dot(w0), e = Mv.dot(w0), den = 1 - b * b;
  double sl = (b * e - d) / den, sm = (e - b * d) / den;
  V3 XL = Ld + sl * Lv, XM = Md + sm * Mv;
  if ((XL - XM).norm() < 1e-9 * pb.scale) intersecting(cs, pb, XL);
  // eq. 37-44 (general case; also run for intersecting lines, where it finds the same motions)
  for (int s1 = -1; s1 <= 1; s1 += 2) general(cs, pb, s1);
  if (cs.n == 0) return VS_E_NO_SOLUTION;
  sort_by_angle(cs);  // keep at most VS_STATION_MAX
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
