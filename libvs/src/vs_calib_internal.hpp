// Internals of the calibration solver (vs_calib.cpp, vs_calib_verdict.cpp, vs_calib_plan.cpp).
// Not part of the API. Dynamic sizes: nothing here runs in a control cycle.
#pragma once
#include <vector>

#include "vs_calib.h"
#include "vs_internal.hpp"

namespace vs {
namespace calib {

using MX = Eigen::MatrixXd;
using VX = Eigen::VectorXd;
using M25 = Eigen::Matrix<double, 2, 5>;

// Where the unknowns are in the parameter vector: per camera [dc (3, camera axes), drot (3,
// camera frame), fx, fy, cx, cy, k1 (with intrinsics)], then the tool offsets (3 per point).
struct Layout {
  bool intr = false;
  int ncp = 6;            // parameters per camera
  int cam_off[2] = {0, 6};
  int tool_off = -1;      // -1: tool fixed
  int n = 12;
};

struct Obs {
  int pose, point, cam;
  double u, v;
  bool used;
};

struct State {
  vs_camera_t cam[2];
  std::vector<V3> X;      // tool offsets, tool frame, mm
};

struct Ctx {
  const vs_calib_problem_t *prob = nullptr;
  Layout L;
  double huber = 1;
  double sigma_rel_min = 1e-5;
  std::vector<V3> p;      // TCP per pose, W
  std::vector<M3> Q;      // tool -> W per pose
  std::vector<Obs> obs;
};

// Residuals r (px, 2 rows per used point), Huber weights w (per row), robust cost, Jacobian J.
struct Eval {
  VX r, w;
  MX J;
  double cost = 0;
};

// Pixel projection of a W point with d(u, v)/dP' (A) and d(u, v)/d(fx, fy, cx, cy, k1) (Jin).
struct Proj {
  V2 uv;
  V3 Pc;
  M23 A;
  M25 Jin;
};

// The Jacobian blocks of one observation (vs_calib_residual).
struct Blocks {
  M23 c, rot, X;
  M25 in;
};

void textf(char *buf, size_t len, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
M3 quat_R(const double q[4]);
int project_px(Proj &o, const vs_camera_t &cam, const V3 &P, bool jac);
int obs_blocks(V2 &r, Blocks *B, const vs_camera_t &cam, const V3 &p, const M3 &Q, const V3 &X,
               double u, double v);
// The weighted Jacobian with unit-norm columns (a zero column stays zero): Js = sqrt(W) J S,
// scale = the diagonal of S.
void scaled(MX &Js, VX &scale, const Eval &E);
// Condition, covariance and verdict at the solution (E evaluated with its Jacobian). Returns 0
// or VS_E_UNOBSERVABLE.
int analyse(vs_calib_result_t *out, const Ctx &C, const State &s, const Eval &E);

}  // namespace calib
}  // namespace vs
