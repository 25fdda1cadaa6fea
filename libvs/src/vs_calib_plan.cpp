// The calibration pose planner (vs_calib.h): a closed ring of poses around a centre near the
// start, grown in small steps while every pose and every path between them keeps the tool in
// both nominal images, in the box, on the leash and within the time budget.
#include <cstring>

#include "vs_calib_internal.hpp"

using namespace vs;
using namespace vs::calib;

namespace {

const double GROW_MM = 5;         // growth step of the ring's half-extents and of its centre
const double GROW_RAD = 0.025;    // growth step of its rotation amplitude
const double SAMPLE_MM = 5;       // path samples at least every 5 mm of TCP travel
const double SAMPLE_RAD = 0.02;   //   and every 0.02 rad of rotation
const double SQRT3_2 = 0.8660254037844386;

struct Pose {
  V3 p;    // TCP, W
  M3 Q;    // tool -> W
};

struct Plan {
  const vs_rig_t *rig;
  const vs_calib_plan_params_t *par;
  std::vector<V3> X;
  Pose start;
  V3 g0;   // centroid of the tool points at the start, W
};

double rot_angle(const M3 &Ra, const M3 &Rb) {
  return Eigen::AngleAxisd(M3(Rb * Ra.transpose())).angle();
}

double seg_time(const Pose &a, const Pose &b, double v, double w) {
  return std::max((b.p - a.p).norm() / v, rot_angle(a.Q, b.Q) / w);
}

// Least distance of a tool point inside an image border (px; pixels cover [-0.5, size - 0.5]),
// or -1e300 when a point is behind a camera.
double pose_margin(const Plan &P, const Pose &x) {
  double m = 1e300;
  for (int i = 0; i < 2; i++)
    for (const V3 &X : P.X) {
      Proj pr;
      if (project_px(pr, P.rig->cam[i], x.p + x.Q * X, false)) return -1e300;
      double w = P.par->width[i], h = P.par->height[i];
      m = std::min({m, pr.uv.x() + 0.5, w - 0.5 - pr.uv.x(), pr.uv.y() + 0.5, h - 0.5 - pr.uv.y()});
    }
  return m;
}

bool in_box(const Plan &P, const Pose &x) {
  const vs_calib_plan_params_t &p = *P.par;
  auto inside = [&](const V3 &q) {
    for (int a = 0; a < 3; a++)
      if (q(a) < p.box_min_mm[a] || q(a) > p.box_max_mm[a]) return false;
    return true;
  };
  if (!inside(x.p)) return false;
  for (int a = 0; a < 3; a++)
    if (std::fabs(x.p(a) - P.start.p(a)) > p.max_trans_mm[a] + 1e-9) return false;
  for (const V3 &X : P.X)
    if (!inside(x.p + x.Q * X)) return false;
  return true;
}

// Ring pose k of npose about centre d (offset of the points' centroid), half-extents h, rotation
// amplitude th: the tool turned about its centroid, then moved.
Pose ring_pose(const Plan &P, const V3 &d, const V3 &h, double th, int k, int npose) {
  double ph = 2 * M_PI * k / npose;
  V3 e(std::sin(ph), std::cos(ph), std::cos(2 * ph));
  V3 r = th * V3(0.5 * std::sin(2 * ph), SQRT3_2 * std::cos(ph), SQRT3_2 * std::sin(ph));
  M3 Rr = rotvec(r);
  Pose x;
  x.Q = Rr * P.start.Q;
  x.p = P.g0 + d + h.cwiseProduct(e) + Rr * (P.start.p - P.g0);
  return x;
}

// The straight path a -> b sampled (b included): least margin, or -1e300 when it leaves the box.
double path_margin(const Plan &P, const Pose &a, const Pose &b) {
  Eigen::AngleAxisd aa(M3(b.Q * a.Q.transpose()));
  double len = (b.p - a.p).norm();
  int n = std::max(1, (int)std::ceil(std::max(len / SAMPLE_MM, aa.angle() / SAMPLE_RAD)));
  double m = 1e300;
  for (int s = 1; s <= n; s++) {
    double t = (double)s / n;
    Pose x{a.p + t * (b.p - a.p), Eigen::AngleAxisd(t * aa.angle(), aa.axis()).toRotationMatrix() * a.Q};
    if (!in_box(P, x)) return -1e300;
    m = std::min(m, pose_margin(P, x));
  }
  return m;
}

struct Try {
  std::vector<Pose> order;  // visiting order
  double time_s = 0, margin = 0;
};

// Orders the ring (entry pose and direction with the shortest start -> ring -> start) and
// returns its time.
double order_ring(std::vector<Pose> &out, const Plan &P, const std::vector<Pose> &ring) {
  int n = (int)ring.size();
  double v = P.par->v_mmps, w = P.par->w_radps;
  std::vector<double> hop(n);
  double total = 0;
  for (int k = 0; k < n; k++) total += hop[k] = seg_time(ring[k], ring[(k + 1) % n], v, w);
  double best = 1e300;
  int bk = 0, bdir = 1;
  for (int k = 0; k < n; k++) {
    double leg = seg_time(P.start, ring[k], v, w);
    double fwd = leg + total - hop[(k + n - 1) % n] + seg_time(ring[(k + n - 1) % n], P.start, v, w);
    double bwd = leg + total - hop[k] + seg_time(ring[(k + 1) % n], P.start, v, w);
    if (fwd < best) { best = fwd; bk = k; bdir = 1; }
    if (bwd < best) { best = bwd; bk = k; bdir = -1; }
  }
  out.clear();
  for (int s = 0; s < n; s++) out.push_back(ring[((bk + bdir * s) % n + n) % n]);
  return best;
}

bool feasible(Try &T, const Plan &P, const V3 &d, const V3 &h, double th) {
  const vs_calib_plan_params_t &p = *P.par;
  std::vector<Pose> ring;
  double m = 1e300;
  for (int k = 0; k < p.npose; k++) {
    Pose x = ring_pose(P, d, h, th, k, p.npose);
    double mk = pose_margin(P, x);
    if (!in_box(P, x) || mk < p.margin_px) return false;
    m = std::min(m, mk);
    ring.push_back(x);
  }
  T.time_s = order_ring(T.order, P, ring);
  if (T.time_s > p.max_time_s) return false;
  const Pose *prev = &P.start;
  for (size_t k = 0; k <= T.order.size(); k++) {
    const Pose &next = k < T.order.size() ? T.order[k] : P.start;
    double pm = path_margin(P, *prev, next);
    if (pm < p.margin_px) return false;
    m = std::min(m, pm);
    prev = &next;
  }
  T.margin = m;
  return true;
}

// Grows the amplitudes in turn (half-extents along x, y, z by GROW_MM, the rotation by
// GROW_RAD up to max_rot) while some centre within GROW_MM of the current one keeps the design
// feasible; an amplitude that cannot grow is left where it is.
void grow(Try &T, V3 &d, V3 &h, double &th, const Plan &P) {
  std::vector<V3> moves{V3::Zero()};
  for (int a = -1; a <= 1; a++)
    for (int b = -1; b <= 1; b++)
      for (int c = -1; c <= 1; c++)
        if (a || b || c) moves.push_back(GROW_MM * V3(a, b, c));
  std::stable_sort(moves.begin(), moves.end(),
                   [](const V3 &x, const V3 &y) { return x.norm() < y.norm(); });
  bool done[4] = {false, false, false, false};
  for (int ax = 0; !(done[0] && done[1] && done[2] && done[3]); ax = (ax + 1) % 4) {
    if (done[ax]) continue;
    V3 h2 = h;
    double th2 = th;
    if (ax < 3) h2(ax) += GROW_MM;
    else th2 = std::min(th + GROW_RAD, P.par->max_rot_rad);
    if (ax == 3 && !(th2 > th)) {  // at max_rot
      done[ax] = true;
      continue;
    }
    bool ok = false;
    for (size_t k = 0; k < moves.size() && !ok; k++) {
      Try t;
      if (feasible(t, P, d + moves[k], h2, th2)) {
        d += moves[k];
        h = h2;
        th = th2;
        T = t;
        ok = true;
      }
    }
    done[ax] = !ok;
  }
}

int check_params(char *msg, size_t len, const vs_calib_plan_params_t *p) {
  bool ok = p->margin_px >= 0 && p->max_rot_rad >= 0 && p->max_rot_rad <= M_PI / 2 &&
            p->v_mmps > 0 && p->w_radps > 0 && p->max_time_s > 0 &&
            p->npose >= VS_CALIB_PLAN_MIN && p->npose <= VS_CALIB_PLAN_MAX;
  for (int i = 0; i < 2; i++) ok = ok && p->width[i] >= 16 && p->height[i] >= 16;
  for (int a = 0; a < 3; a++)
    ok = ok && p->max_trans_mm[a] >= 0 && p->box_min_mm[a] <= p->box_max_mm[a];
  if (!ok && msg)
    textf(msg, len, "bad plan parameters (image sizes >= 16, margin >= 0, box min <= max, "
                    "max_trans >= 0, 0 <= max_rot <= pi/2, speeds and budget > 0, npose %d..%d)",
          VS_CALIB_PLAN_MIN, VS_CALIB_PLAN_MAX);
  return ok ? VS_OK : VS_E_ARG;
}

void put_pose(vs_calib_pose_t &o, const Pose &x) {
  put3(o.p_mm, x.p);
  double R[9];
  putm3(R, x.Q);
  he_R_to_quat(o.q, R);
}

void fill_plan(vs_calib_plan_t *out, const Plan &P, const Try &T, const V3 &d, const V3 &h, double th) {
  out->npose = (int)T.order.size();
  out->time_s = T.time_s;
  out->min_margin_px = T.margin;
  out->rot_rad = th;
  put3(out->centre_mm, d);
  put3(out->half_mm, h);
  const Pose *prev = &P.start;
  for (size_t k = 0; k <= T.order.size(); k++) {
    const Pose &next = k < T.order.size() ? T.order[k] : P.start;
    if (k < T.order.size()) put_pose(out->pose[k], next);
    out->path_mm += (next.p - prev->p).norm();
    out->path_rad += rot_angle(prev->Q, next.Q);
    prev = &next;
  }
}

int start_plan(Plan &P, char *msg, size_t len, const vs_calib_pose_t *start, const vs_rig_t *rig,
               const double *X, int npoint, const vs_calib_plan_params_t *p) {
  int rc = check_params(msg, len, p);
  if (rc) return rc;
  if ((rc = rig_check(*rig))) {
    if (msg) textf(msg, len, "nominal cameras: %s", vs_strerror(rc));
    return rc;
  }
  if (!fin3(start->p_mm) || !finv(start->q, 4) || !finv(X, 3 * npoint)) return VS_E_NONFINITE;
  P.rig = rig;
  P.par = p;
  P.start = Pose{v3(start->p_mm), quat_R(start->q)};
  P.g0 = V3::Zero();
  for (int j = 0; j < npoint; j++) {
    P.X.push_back(v3(X + 3 * j));
    P.g0 += P.start.p + P.start.Q * P.X.back();
  }
  P.g0 /= npoint;
  double m0 = pose_margin(P, P.start);
  if (m0 < p->margin_px) {
    if (msg)
      textf(msg, len, "the tool is not inside both nominal images with the margin at the start "
                      "(least margin %.1f px < %.1f px)", std::max(m0, -1e9), p->margin_px);
    return VS_E_NO_SOLUTION;
  }
  if (!in_box(P, P.start)) {
    if (msg) textf(msg, len, "the TCP or a tool point is outside the box at the start");
    return VS_E_NO_SOLUTION;
  }
  return VS_OK;
}

}  // namespace

extern "C" {

int vs_calib_plan_params_default(vs_calib_plan_params_t *p, const vs_calib_pose_t *start,
                                 const double *X_T_mm, int npoint) {
  if (!p || !start || !X_T_mm || npoint < 1 || npoint > VS_CALIB_MAX_POINTS) return VS_E_ARG;
  if (!fin3(start->p_mm) || !finv(start->q, 4) || !finv(X_T_mm, 3 * npoint)) return VS_E_NONFINITE;
  std::memset(p, 0, sizeof *p);
  for (int i = 0; i < 2; i++) {
    p->width[i] = 640;
    p->height[i] = 480;
  }
  p->margin_px = 30;
  p->max_rot_rad = 0.35;
  p->v_mmps = 50;
  p->w_radps = 0.35;
  p->max_time_s = 15;
  p->npose = 24;
  V3 lo = v3(start->p_mm), hi = lo;
  M3 Q = quat_R(start->q);
  for (int j = 0; j < npoint; j++) {
    V3 P = v3(start->p_mm) + Q * v3(X_T_mm + 3 * j);
    lo = lo.cwiseMin(P);
    hi = hi.cwiseMax(P);
  }
  const double grow_lo[3] = {100, 100, 30}, grow_hi[3] = {100, 100, 200};
  for (int a = 0; a < 3; a++) {
    p->max_trans_mm[a] = 100;
    p->box_min_mm[a] = lo(a) - grow_lo[a];
    p->box_max_mm[a] = hi(a) + grow_hi[a];
  }
  return VS_OK;
}

int vs_calib_plan(vs_calib_plan_t *out, const vs_calib_pose_t *start, const vs_rig_t *nominal,
                  const double *X_T_mm, int npoint, const vs_calib_plan_params_t *p, char *msg,
                  size_t msglen) {
  if (msg && msglen) msg[0] = 0;
  if (!out) return VS_E_ARG;
  std::memset(out, 0, sizeof *out);
  if (!start || !nominal || !X_T_mm || !p || npoint < 1 || npoint > VS_CALIB_MAX_POINTS) {
    if (msg) textf(msg, msglen, "NULL argument or npoint not in 1..%d", VS_CALIB_MAX_POINTS);
    return VS_E_ARG;
  }
  try {
    Plan P;
    int rc = start_plan(P, msg, msglen, start, nominal, X_T_mm, npoint, p);
    if (rc) return rc;
    double th = 0;
    Try T;
    V3 d = V3::Zero(), h = V3::Zero();
    if (!feasible(T, P, d, h, th)) {  // the start alone: only the time budget can fail here
      if (msg) textf(msg, msglen, "the budget of %g s does not allow the start alone", p->max_time_s);
      return VS_E_NO_SOLUTION;
    }
    grow(T, d, h, th, P);
    if (h.maxCoeff() <= 0 || th <= 0) {
      if (msg)
        textf(msg, msglen, "no ring fits: the tool cannot move %g mm or turn %g rad from the start "
                           "and stay in both images with the margin, in the box and on the leash",
              GROW_MM, GROW_RAD);
      return VS_E_NO_SOLUTION;
    }
    fill_plan(out, P, T, d, h, th);
    return VS_OK;
  } catch (...) {
    std::memset(out, 0, sizeof *out);
    if (msg) textf(msg, msglen, "internal error (allocation)");
    return VS_E_ARG;
  }
}

double vs_calib_motion_time(const vs_calib_pose_t *start, const vs_calib_pose_t *poses, int n,
                            double v_mmps, double w_radps) {
  if (!start || (!poses && n > 0) || n < 0 || !(v_mmps > 0) || !(w_radps > 0)) return -1;
  Pose prev{v3(start->p_mm), quat_R(start->q)}, first = prev;
  double t = 0;
  for (int k = 0; k <= n; k++) {
    Pose next = k < n ? Pose{v3(poses[k].p_mm), quat_R(poses[k].q)} : first;
    t += seg_time(prev, next, v_mmps, w_radps);
    prev = next;
  }
  return t;
}

}  // extern "C"
