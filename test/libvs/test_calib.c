/* test_calib: calibration by tracking the arm (vs_calib.h) and handeye-calib-solve. Suites:
 * jacobian, solve (known answer, the shipped lab from three starting errors, outliers,
 * refusals), plan, cli. Observations are made through libvs's camera model (vs_project_point,
 * vs_camera_point_to_pixel), not through the solver's projection. Seeded, deterministic. */
#include "check_main.h"
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "he/camera_cfg.h"
#include "tc_scene.h"
#include "vs_calib.h"

#define DEG (M_PI / 180)
#define MAX_POSES 2048
#define MAX_OBS 20000
#define NOISE_PX 0.1            /* tracked-corner noise, px (sigma on u and on v) */

static vs_rig_t g_nom, g_tru;   /* config/cameras.ini: [nominal.*] and [true.*] */
static int g_size[2][2];
static vs_calib_pose_t g_poses[MAX_POSES];
static vs_calib_obs_t g_obs[MAX_OBS];

static void lab_setup(void) {
  ck_assert_int_eq(tc_rig_load(&g_nom, g_size, "nominal"), 0);
  ck_assert_int_eq(tc_rig_load(&g_tru, g_size, "true"), 0);
}

static void plan_home(vs_calib_plan_t *pl, vs_calib_plan_params_t *pp) {
  ck_assert_int_eq(vs_calib_plan_params_default(pp, &TC_HOME, &TC_X_T[0][0], TC_NPOINT), 0);
  for (int i = 0; i < 2; i++) {
    pp->width[i] = g_size[i][0];
    pp->height[i] = g_size[i][1];
  }
  char msg[VS_CALIB_TEXT_LEN];
  int rc = vs_calib_plan(pl, &TC_HOME, &g_nom, &TC_X_T[0][0], TC_NPOINT, pp, msg, sizeof msg);
  ck_assert_msg(rc == 0, "plan: %s: %s", vs_strerror(rc), msg);
}

/* g_poses[0..np) at TC_HOME. Returns np. */
static int home_poses(int np) {
  for (int k = 0; k < np; k++) g_poses[k] = TC_HOME;
  return np;
}

/* lab_setup, then the home plan (plan_home) in *pl. */
static void lab_plan(vs_calib_plan_t *pl) {
  lab_setup();
  vs_calib_plan_params_t pp;
  plan_home(pl, &pp);
}

static vs_calib_problem_t problem(const vs_rig_t *start, const vs_calib_pose_t *poses, int np,
                                  const vs_calib_obs_t *obs, int no) {
  return tc_problem(start, poses, np, obs, no);
}

/* The true rig's observations of TC_X_T from poses[0..np) (noise_px, rng) into g_obs: the
 * problem from the nominal rig. */
static vs_calib_problem_t observed(const vs_calib_pose_t *poses, int np, double noise_px, tl_rng_t *rng) {
  int no = tc_observe(g_obs, MAX_OBS, &g_tru, g_size, poses, np, TC_X_T, TC_NPOINT, noise_px, rng);
  return problem(&g_nom, poses, np, g_obs, no);
}

/* vs_calib_solve refuses p as unobservable; its verdict printed after what. */
static void expect_refused(vs_calib_result_t *res, const vs_calib_problem_t *p, const vs_calib_options_t *o,
                           const char *what) {
  ck_assert_int_eq(vs_calib_solve(res, p, o), VS_E_UNOBSERVABLE);
  fprintf(stderr, "%s: %s\n", what, res->verdict);
}

static double max_abs_diff(const double *a, const double *b, int n) {
  double m = 0;
  for (int k = 0; k < n; k++) m = fmax(m, fabs(a[k] - b[k]));
  return m;
}

/* ---------------------------------------------------------------------------------------- */
/* jacobian: every block of vs_calib_residual against central differences of libvs's camera  */
/* model, relative error <= JAC_TOL of the block's largest entry                             */

#define JAC_TOL 1e-6

typedef struct {
  const char *name;
  vs_camera_t cam;
  vs_calib_pose_t pose;
  double X[3];
} jcase_t;

/* pixel through libvs (not vs_calib) of tool point X at pose, seen by cam */
static void pix(double uv[2], const vs_camera_t *cam, const vs_calib_pose_t *pose, const double X[3]) {
  double P[3];
  tc_world(P, pose, X);
  ck_assert_int_eq(tc_pixel(&uv[0], &uv[1], cam, P), 0);
}

/* central difference of the pixel along one parameter: f(+h) - f(-h) / 2h */
typedef void (*perturb_fn)(jcase_t *c, int col, double h);

static void pert_c(jcase_t *c, int col, double h) {
  for (int b = 0; b < 3; b++) c->cam.c[b] += h * c->cam.R[3 * col + b];  /* c + R^T dc */
}
static void pert_rot(jcase_t *c, int col, double h) {
  double d[3] = {0, 0, 0}, E[9], R[9];
  d[col] = h;
  he_so3_exp(E, d);
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      double s = 0;
      for (int k = 0; k < 3; k++) s += E[3 * i + k] * c->cam.R[3 * k + j];
      R[3 * i + j] = s;  /* Exp(d) R */
    }
  memcpy(c->cam.R, R, sizeof R);
}
static void pert_in(jcase_t *c, int col, double h) {
  double *f[5] = {&c->cam.fx, &c->cam.fy, &c->cam.cx, &c->cam.cy, &c->cam.k1};
  *f[col] += h;
}
static void pert_X(jcase_t *c, int col, double h) { c->X[col] += h; }

/* Columns col0 .. col0 + ncol - 1 of the 2 x stride block J against central differences with
 * step h: |analytic - difference| <= JAC_TOL * max(1, the largest entry of those columns). */
static void check_cols(const jcase_t *c, const double *J, int stride, int col0, int ncol,
                       perturb_fn f, double h, const char *block) {
  double scale = 1;
  for (int row = 0; row < 2; row++)
    for (int col = col0; col < col0 + ncol; col++) scale = fmax(scale, fabs(J[row * stride + col]));
  for (int col = col0; col < col0 + ncol; col++) {
    jcase_t p = *c, m = *c;
    f(&p, col, h);
    f(&m, col, -h);
    double up[2], um[2];
    pix(up, &p.cam, &p.pose, p.X);
    pix(um, &m.cam, &m.pose, m.X);
    for (int row = 0; row < 2; row++) {
      double fd = (up[row] - um[row]) / (2 * h), an = J[row * stride + col];
      ck_assert_msg(fabs(fd - an) <= JAC_TOL * scale, "%s: %s (%d, %d): analytic %.9g, central "
                    "difference %.9g", c->name, block, row, col, an, fd);
    }
  }
}

static void check_case(const jcase_t *c) {
  double uv[2], r[2], Jc[6], Jr[6], Ji[10], JX[6];
  pix(uv, &c->cam, &c->pose, c->X);
  double u = uv[0] - 3.25, v = uv[1] + 1.5;  /* an observation off the projection */
  ck_assert_int_eq(vs_calib_residual(r, Jc, Jr, Ji, JX, &c->cam, &c->pose, c->X, u, v), 0);
  ck_assert_msg(fabs(r[0] - 3.25) < 1e-9 && fabs(r[1] + 1.5) < 1e-9, "%s: residual (%g, %g)",
                c->name, r[0], r[1]);
  check_cols(c, Jc, 3, 0, 3, pert_c, 1e-4, "J_c");
  check_cols(c, Jr, 3, 0, 3, pert_rot, 1e-6, "J_rot");
  check_cols(c, JX, 3, 0, 3, pert_X, 1e-4, "J_X");
  /* the intrinsics have different units: each kind on its own step and scale */
  check_cols(c, Ji, 5, 0, 2, pert_in, 1e-3, "J_in (fx, fy)");
  check_cols(c, Ji, 5, 2, 2, pert_in, 1e-3, "J_in (cx, cy)");
  check_cols(c, Ji, 5, 4, 1, pert_in, 1e-7, "J_in (k1)");
}

static void init_cam(vs_camera_t *cam, double f, double k1, double k2, double p1, double p2,
                     const double c[3], const double R[9]) {
  ck_assert_int_eq(vs_camera_init(cam, f, f * 0.995, 321.3, 238.7, k1, k2, p1, p2, c, R), 0);
}

/* A tool point at pixel (u, v) of cam, depth d, for the pose's orientation: the pose's TCP. */
static void place_at_pixel(jcase_t *c, double u, double v, double d) {
  double x = (u - c->cam.cx) / c->cam.fx, y = (v - c->cam.cy) / c->cam.fy, P[3], QX[3], Q[9];
  for (int a = 0; a < 3; a++)
    P[a] = c->cam.c[a] + d * (x * c->cam.R[a] + y * c->cam.R[3 + a] + c->cam.R[6 + a]);
  he_quat_to_R(Q, c->pose.q);
  tl_matvec(QX, Q, c->X);
  for (int a = 0; a < 3; a++) c->pose.p_mm[a] = P[a] - QX[a];
}

START_TEST(test_calib__jacobian_blocks_vs_central_differences) {
  const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, c0[3] = {0, 0, 0};
  jcase_t c;
  /* identity: camera at the origin with R = I, tool frame = W's axes */
  memset(&c, 0, sizeof c);
  c.name = "identity";
  init_cam(&c.cam, 800, 0, 0, 0, 0, c0, I);
  c.pose = (vs_calib_pose_t){{10, -20, 600}, {1, 0, 0, 0}};
  memcpy(c.X, TC_X_T[0], sizeof c.X);
  check_case(&c);
  /* tiny angles: camera and tool turned by 1e-9 rad */
  double r9[3] = {1e-9, -2e-9, 0.5e-9}, R9[9];
  he_so3_exp(R9, r9);
  c.name = "tiny angles";
  init_cam(&c.cam, 800, 0, 0, 0, 0, c0, R9);
  c.pose = (vs_calib_pose_t){{10, -20, 600}, {1, 0.5e-9, 1e-9, -0.25e-9}};
  check_case(&c);
  /* near the image edge and with distortion, in the lab's camera 0 */
  vs_rig_t lab;
  int size[2][2];
  ck_assert_int_eq(tc_rig_load(&lab, size, "true"), 0);
  c.name = "image corner, k1 = -0.25";
  init_cam(&c.cam, 1136.4, -0.25, 0, 0, 0, lab.cam[0].c, lab.cam[0].R);
  c.pose = (vs_calib_pose_t){{0, 0, 0}, {0.9238795325112867, 0, 0, 0.3826834323650898}};
  memcpy(c.X, TC_X_T[2], sizeof c.X);
  place_at_pixel(&c, 2, 477, 650);  /* undistorted (2, 477): distorted still inside */
  check_case(&c);
  c.name = "k1, k2, p1, p2";
  init_cam(&c.cam, 727.3, 0.12, -0.05, 0.002, -0.0015, lab.cam[1].c, lab.cam[1].R);
  place_at_pixel(&c, 90, 60, 700);
  check_case(&c);
  /* seeded random cameras, poses and points */
  tl_rng_t rng = tl_seeded(11);
  for (int k = 0; k < 50; k++) {
    double rv[3], R[9], ax[3], q[4];
    for (int a = 0; a < 3; a++) rv[a] = tl_uniform(&rng, -0.3, 0.3);
    he_so3_exp(R, rv);
    double cc[3] = {tl_uniform(&rng, -50, 50), tl_uniform(&rng, -50, 50), tl_uniform(&rng, -50, 50)};
    c.name = "random";
    init_cam(&c.cam, tl_uniform(&rng, 400, 1500), tl_uniform(&rng, -0.3, 0.3),
             tl_uniform(&rng, -0.1, 0.1), tl_uniform(&rng, -0.003, 0.003),
             tl_uniform(&rng, -0.003, 0.003), cc, R);
    tl_unit(&rng, ax);
    double th = tl_uniform(&rng, 0, M_PI);
    q[0] = cos(th / 2);
    for (int a = 0; a < 3; a++) q[1 + a] = sin(th / 2) * ax[a];
    memcpy(c.pose.q, q, sizeof q);
    for (int a = 0; a < 3; a++) c.X[a] = tl_uniform(&rng, -100, 100);
    place_at_pixel(&c, tl_uniform(&rng, 20, 620), tl_uniform(&rng, 20, 460), tl_uniform(&rng, 300, 1500));
    check_case(&c);
  }
}
END_TEST

START_TEST(test_calib__residual_arguments) {
  double r[2], X[3] = {0, 0, 0};
  vs_calib_pose_t pose = {{0, 0, 500}, {1, 0, 0, 0}};
  const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, c0[3] = {0, 0, 0};
  vs_camera_t cam;
  ck_assert_int_eq(vs_camera_init(&cam, 800, 800, 320, 240, 0, 0, 0, 0, c0, I), 0);
  ck_assert_int_eq(vs_calib_residual(NULL, NULL, NULL, NULL, NULL, &cam, &pose, X, 0, 0), VS_E_ARG);
  ck_assert_int_eq(vs_calib_residual(r, NULL, NULL, NULL, NULL, &cam, &pose, X, NAN, 0), VS_E_NONFINITE);
  pose.p_mm[2] = -500;
  ck_assert_int_eq(vs_calib_residual(r, NULL, NULL, NULL, NULL, &cam, &pose, X, 0, 0), VS_E_BEHIND);
  cam.fx = -1;
  pose.p_mm[2] = 500;
  ck_assert_int_eq(vs_calib_residual(r, NULL, NULL, NULL, NULL, &cam, &pose, X, 0, 0), VS_E_CAMERA);
}
END_TEST

/* ---------------------------------------------------------------------------------------- */
/* solve                                                                                     */

/* the tool as truly gripped: the nominal corners shifted by a grip error, each a little off */
static void true_tool(double X[TC_NPOINT][3]) {
  const double grip[3] = {0.8, -1.2, 0.6};
  for (int j = 0; j < TC_NPOINT; j++)
    for (int a = 0; a < 3; a++) X[j][a] = TC_X_T[j][a] + grip[a] + 0.3 * ((j + a) % 3 - 1);
}

/* A starting error per camera (W): the centre moved by dc_mm along dc_dir, the axes turned by
 * rot_deg about rot_axis, fx and fy times focal; with intrinsics also the principal point
 * moved by (dcx, dcy) px and k1 += dk1. */
typedef struct {
  const char *name, *name_intr;   /* the pose error; the intrinsics' error */
  double dc_dir[2][3], dc_mm, rot_axis[2][3], rot_deg, focal[2];
  double dcx, dcy, dk1;
} start_t;

static const start_t START_B = {"5 cm, 5 deg", "focal +-10 %",
                                {{1, -1, 0.8}, {-1, 0.5, -0.6}}, 50,
                                {{1, -1, 0.8}, {-1, 0.4, -1}}, 5, {1.10, 0.90}, 0, 0, 0};
static const start_t START_C = {"3 cm, 3 deg", "focal -+7 %, principal point 10 px, k1 0.02",
                                {{-1, 1, 0.5}, {0.5, -1, -1}}, 30,
                                {{0, 1, 1}, {1, 0, -1}}, 3, {0.93, 1.07}, 10, -8, 0.02};

static vs_rig_t start_rig(const start_t *s, bool intrinsics) {
  vs_rig_t r = g_tru;
  for (int i = 0; i < 2; i++) {
    double dc[3], rot[3], nd = tl_norm(s->dc_dir[i]), na = tl_norm(s->rot_axis[i]);
    for (int a = 0; a < 3; a++) {
      dc[a] = s->dc_mm * s->dc_dir[i][a] / nd;
      rot[a] = s->rot_deg * DEG * s->rot_axis[i][a] / na;
    }
    tc_cam_perturb(&r.cam[i], dc, rot, intrinsics ? s->focal[i] : 1);
    if (intrinsics) {
      r.cam[i].cx += s->dcx;
      r.cam[i].cy += s->dcy;
      r.cam[i].k1 += s->dk1;
    }
  }
  return r;
}

static double now_ms(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

START_TEST(test_calib__start_errors_are_as_stated) {
  lab_setup();
  const start_t *s[2] = {&START_B, &START_C};
  const double want_mm[2] = {50, 30}, want_deg[2] = {5, 3};
  for (int k = 0; k < 2; k++) {
    vs_rig_t r = start_rig(s[k], true);
    for (int i = 0; i < 2; i++) {
      double dc, dr, df;
      tc_cam_error(&dc, &dr, &df, &r.cam[i], &g_tru.cam[i]);
      ck_assert_double_eq_tol(dc, want_mm[k], 1e-9);
      ck_assert_double_eq_tol(dr, want_deg[k], 1e-6);
      ck_assert_double_eq_tol(fabs(df), k ? 7 : 10, 1e-9);
    }
  }
}
END_TEST

/* noise-free, known answer: every parameter to 1e-9 and a zero residual */
static void known_answer(bool intrinsics) {
  lab_setup();
  vs_rig_t tru = g_tru;
  if (intrinsics) {  /* a truth that is not the nominal: focal, principal point, k1 */
    const double f[2][2] = {{1.02, 1.01}, {0.985, 0.99}}, pp[2][2] = {{322, 236}, {317, 243}};
    const double k1[2] = {-0.05, 0.04};
    for (int i = 0; i < 2; i++) {
      tru.cam[i].fx *= f[i][0];
      tru.cam[i].fy *= f[i][1];
      tru.cam[i].cx = pp[i][0];
      tru.cam[i].cy = pp[i][1];
      tru.cam[i].k1 = k1[i];
    }
  }
  double X[TC_NPOINT][3];
  true_tool(X);
  vs_calib_plan_t pl;
  vs_calib_plan_params_t pp;
  plan_home(&pl, &pp);
  tl_rng_t rng = tl_seeded(1);
  int no = tc_observe(g_obs, MAX_OBS, &tru, g_size, pl.pose, pl.npose, X, TC_NPOINT, 0, &rng);
  vs_calib_problem_t p = problem(&g_tru, pl.pose, pl.npose, g_obs, no);
  p.rig = start_rig(&START_B, intrinsics);
  if (intrinsics)
    for (int i = 0; i < 2; i++) {  /* start from the nominal intrinsics */
      p.rig.cam[i].cx = g_nom.cam[i].cx;
      p.rig.cam[i].cy = g_nom.cam[i].cy;
      p.rig.cam[i].k1 = 0;
    }
  vs_calib_options_t o;
  vs_calib_options_default(&o);
  o.intrinsics = intrinsics;
  vs_calib_result_t res;
  int rc = vs_calib_solve(&res, &p, &o);
  ck_assert_msg(rc == 0, "%s: %s", vs_strerror(rc), res.verdict);
  for (int i = 0; i < 2; i++) {
    const vs_camera_t *s = &res.rig.cam[i], *t = &tru.cam[i];
    ck_assert_msg(max_abs_diff(s->c, t->c, 3) <= 1e-9, "camera %d: c off by %g mm", i, max_abs_diff(s->c, t->c, 3));
    ck_assert_msg(max_abs_diff(s->R, t->R, 9) <= 1e-9, "camera %d: R off by %g", i, max_abs_diff(s->R, t->R, 9));
    ck_assert_double_eq_tol(s->fx / t->fx, 1, 1e-9);
    ck_assert_double_eq_tol(s->fy / t->fy, 1, 1e-9);
    ck_assert_double_eq_tol(s->cx, t->cx, 1e-9 * t->fx);  /* 1e-9 of the focal length, px */
    ck_assert_double_eq_tol(s->cy, t->cy, 1e-9 * t->fy);
    ck_assert_double_eq_tol(s->k1, t->k1, 1e-9);
    ck_assert_msg(res.rms_px[i] <= 1e-9, "camera %d: RMS %g px", i, res.rms_px[i]);
    ck_assert_int_eq(res.n_rejected[i], 0);
  }
  ck_assert_msg(max_abs_diff(&res.X_T_mm[0][0], &X[0][0], 3 * TC_NPOINT) <= 1e-9, "tool off by %g mm",
                max_abs_diff(&res.X_T_mm[0][0], &X[0][0], 3 * TC_NPOINT));
  ck_assert_msg(strncmp(res.verdict, "ok: ", 4) == 0, "%s", res.verdict);
  fprintf(stderr, "known answer%s: %d iterations, RMS %.1e / %.1e px\n", intrinsics ? " (intrinsics)" : "",
          res.iterations, res.rms_px[0], res.rms_px[1]);
}

START_TEST(test_calib__known_answer_noise_free_extrinsics) { known_answer(false); }
END_TEST
START_TEST(test_calib__known_answer_noise_free_intrinsics) { known_answer(true); }
END_TEST

/* The shipped lab: the planner's poses from home (nominal cameras), observed by the TRUE
 * cameras of config/cameras.ini with NOISE_PX on every corner (points outside the true images
 * are missing), solved from three starting errors: the shipped nominal (camera 1 21 mm and
 * 2.5 deg off), START_B and START_C. path: also the frames a 20 Hz tracker sees along the
 * straight paths between the poses (at 50 mm/s and 0.35 rad/s). */
static void lab_three_starts(bool intrinsics, bool path) {
  lab_setup();
  vs_calib_plan_t pl;
  vs_calib_plan_params_t pp;
  plan_home(&pl, &pp);
  int np = pl.npose;
  memcpy(g_poses, pl.pose, sizeof pl.pose[0] * np);
  if (path) np = tc_path_frames(g_poses, MAX_POSES, &TC_HOME, pl.pose, pl.npose, 50, 0.35, 20);
  double X[TC_NPOINT][3];
  true_tool(X);
  tl_rng_t rng = tl_seeded(1000003);
  int no = tc_observe(g_obs, MAX_OBS, &g_tru, g_size, g_poses, np, X, TC_NPOINT, NOISE_PX, &rng);
  vs_rig_t starts[3] = {g_nom, start_rig(&START_B, intrinsics), start_rig(&START_C, intrinsics)};
  char names[3][128] = {"shipped nominal"};
  snprintf(names[1], sizeof names[1], "%s, %s", START_B.name, intrinsics ? START_B.name_intr : "intrinsics true");
  snprintf(names[2], sizeof names[2], "%s, %s", START_C.name, intrinsics ? START_C.name_intr : "intrinsics true");
  vs_calib_options_t o;
  vs_calib_options_default(&o);
  o.intrinsics = intrinsics;
  static vs_calib_result_t res[3];
  for (int s = 0; s < 3; s++) {
    vs_calib_problem_t p = problem(&starts[s], g_poses, np, g_obs, no);
    double t0 = now_ms();
    int rc = vs_calib_solve(&res[s], &p, &o);
    double ms = now_ms() - t0;
    ck_assert_msg(rc == 0, "start %s: %s: %s", names[s], vs_strerror(rc), res[s].verdict);
    for (int i = 0; i < 2; i++) {
      double dc, dr, df;
      tc_cam_error(&dc, &dr, &df, &res[s].rig.cam[i], &g_tru.cam[i]);
      const vs_calib_sigma_t *g = &res[s].sigma[i];
      double sc = sqrt(g->c_W_mm[0] * g->c_W_mm[0] + g->c_W_mm[1] * g->c_W_mm[1] + g->c_W_mm[2] * g->c_W_mm[2]);
      double sr = sqrt(g->rot_rad[0] * g->rot_rad[0] + g->rot_rad[1] * g->rot_rad[1] + g->rot_rad[2] * g->rot_rad[2]);
      fprintf(stderr, "lab%s%s, start %s: camera %d: %.3f mm, %.4f deg, focal %+.3f %%, RMS %.3f px "
              "(%d points), 1-sigma %.3f mm %.4f deg; %d iterations, %.1f ms\n",
              intrinsics ? " --intrinsics" : "", path ? " with path frames" : "", names[s], i, dc,
              dr, df, res[s].rms_px[i], res[s].n_used[i], sc, sr / DEG, res[s].iterations, ms);
      ck_assert_msg(dc <= 2 && dr <= 0.2 && fabs(df) <= 1, "camera %d from %s: %.3f mm, %.4f deg, "
                    "focal %.3f %%", i, names[s], dc, dr, df);
      ck_assert_double_le(res[s].rms_px[i], 0.3);
      /* the covariance is honest: the error is within 4 of its 1-sigma */
      ck_assert_msg(dc <= 4 * sc && dr * DEG <= 4 * sr, "camera %d: error %.3f mm %.4f deg beyond "
                    "4 sigma (%.3f mm, %.4f deg)", i, dc, dr, sc, sr / DEG);
    }
  }
  for (int s = 1; s < 3; s++)  /* every start reaches the same minimum */
    for (int i = 0; i < 2; i++) {
      ck_assert_double_le(max_abs_diff(res[s].rig.cam[i].c, res[0].rig.cam[i].c, 3), 1e-6);
      ck_assert_double_le(max_abs_diff(res[s].rig.cam[i].R, res[0].rig.cam[i].R, 9), 1e-8);
      ck_assert_double_le(fabs(res[s].rig.cam[i].fx - res[0].rig.cam[i].fx), 1e-6);
    }
}

START_TEST(test_calib__lab_three_starts_extrinsics) { lab_three_starts(false, false); }
END_TEST
START_TEST(test_calib__lab_three_starts_intrinsics_with_path_frames) { lab_three_starts(true, true); }
END_TEST

/* The 1-sigma of the covariance matches the scatter of the solutions over noise realisations:
 * the RMS of error / sigma over the centre and rotation components of both cameras (and the
 * focal lengths with intrinsics) is 1 within its sampling error (40 realisations, 480 or 640
 * components: about 3 %). */
static void covariance_scatter(bool intrinsics) {
  lab_setup();
  vs_calib_plan_t pl;
  vs_calib_plan_params_t pp;
  plan_home(&pl, &pp);
  vs_calib_options_t o;
  vs_calib_options_default(&o);
  o.intrinsics = intrinsics;
  double z2 = 0;
  int nz = 0;
  for (int seed = 1; seed <= 40; seed++) {
    tl_rng_t rng;
    tl_seed(&rng, (uint64_t)seed * 1000003);  /* streams far apart: no shared draws */
    vs_calib_problem_t p = observed(pl.pose, pl.npose, NOISE_PX, &rng);
    vs_calib_result_t res;
    ck_assert_int_eq(vs_calib_solve(&res, &p, &o), 0);
    for (int i = 0; i < 2; i++) {
      const vs_camera_t *s = &res.rig.cam[i], *t = &g_tru.cam[i];
      double dcW[3], dcC[3], d[3];
      for (int a = 0; a < 3; a++) dcW[a] = s->c[a] - t->c[a];
      tl_matvec(dcC, t->R, dcW);         /* along the camera's axes */
      tc_rel_rotvec(d, t->R, s->R);      /* R_s = Exp(d) R_t */
      for (int a = 0; a < 3; a++) {
        z2 += pow(dcC[a] / res.sigma[i].c_C_mm[a], 2) + pow(d[a] / res.sigma[i].rot_rad[a], 2);
        nz += 2;
      }
      if (intrinsics) {
        z2 += pow((s->fx - t->fx) / res.sigma[i].fx_px, 2) + pow((s->fy - t->fy) / res.sigma[i].fy_px, 2);
        nz += 2;
      }
    }
  }
  double zrms = sqrt(z2 / nz);
  fprintf(stderr, "covariance%s: RMS of error / 1-sigma %.3f over %d components\n",
          intrinsics ? " (intrinsics)" : "", zrms, nz);
  ck_assert_double_gt(zrms, 0.8);
  ck_assert_double_lt(zrms, 1.25);
}

START_TEST(test_calib__covariance_matches_scatter_extrinsics) { covariance_scatter(false); }
END_TEST
START_TEST(test_calib__covariance_matches_scatter_intrinsics) { covariance_scatter(true); }
END_TEST

/* A few 20 px errors (a tracker that jumped to another edge) do not break the solution; the same
 * data with the robust loss and the rejection switched off is broken by them. */
START_TEST(test_calib__outliers_do_not_break_the_solution) {
  vs_calib_plan_t pl;
  lab_plan(&pl);
  tl_rng_t rng = tl_seeded(2000006);
  int no = tc_observe(g_obs, MAX_OBS, &g_tru, g_size, pl.pose, pl.npose, TC_X_T, TC_NPOINT, NOISE_PX, &rng);
  const int bad[6] = {5, 23, 47, 80, 121, 170};
  for (int k = 0; k < 6; k++) {
    double a = tl_uniform(&rng, 0, 2 * M_PI);
    g_obs[bad[k]].u_px += 20 * cos(a);
    g_obs[bad[k]].v_px += 20 * sin(a);
  }
  int nbad[2] = {0, 0};
  for (int k = 0; k < 6; k++) nbad[g_obs[bad[k]].cam]++;
  vs_calib_problem_t p = problem(&g_nom, pl.pose, pl.npose, g_obs, no);
  vs_calib_options_t o;
  vs_calib_options_default(&o);
  vs_calib_result_t res, plain;
  ck_assert_int_eq(vs_calib_solve(&res, &p, &o), 0);
  o.huber_px = 1e6;  /* plain least squares */
  o.reject_px = 0;
  ck_assert_int_eq(vs_calib_solve(&plain, &p, &o), 0);
  for (int i = 0; i < 2; i++) {
    double dc, dr, df, pc, pr;
    tc_cam_error(&dc, &dr, &df, &res.rig.cam[i], &g_tru.cam[i]);
    tc_cam_error(&pc, &pr, &df, &plain.rig.cam[i], &g_tru.cam[i]);
    fprintf(stderr, "outliers: camera %d: robust %.3f mm %.4f deg (%d rejected), plain least "
            "squares %.3f mm %.4f deg, RMS %.3f px\n", i, dc, dr, res.n_rejected[i], pc, pr, plain.rms_px[i]);
    ck_assert_int_eq(res.n_rejected[i], nbad[i]);
    ck_assert_msg(dc <= 2 && dr <= 0.2, "camera %d: %.3f mm %.4f deg", i, dc, dr);
    ck_assert_double_le(res.rms_px[i], 0.3);
    ck_assert_double_gt(plain.rms_px[i], 1);  /* the outliers are in the plain solution */
  }
}
END_TEST

/* Translations only along one direction, no rotation: the tool offsets and the camera
 * positions trade off exactly (X + d, c + d). */
START_TEST(test_calib__poses_on_one_line_refused) {
  lab_setup();
  int np = home_poses(10);
  for (int k = 0; k < np; k++) g_poses[k].p_mm[1] -= 8.0 * k;  /* along -y, no rotation */
  tl_rng_t rng = tl_seeded(3000009);
  vs_calib_problem_t p = observed(g_poses, np, NOISE_PX, &rng);
  vs_calib_options_t o;
  vs_calib_options_default(&o);
  vs_calib_result_t res;
  expect_refused(&res, &p, &o, "one line");
  ck_assert_ptr_nonnull(strstr(res.verdict, "tool point offsets are not separable from camera 0 position"));
  ck_assert_ptr_nonnull(strstr(res.verdict, "camera 1 position"));
  ck_assert_ptr_nonnull(strstr(res.verdict, "the poses do not rotate the tool"));
  ck_assert_ptr_nonnull(strstr(res.verdict, "translations along one line"));
  ck_assert_double_lt(res.sigma_rel_min, o.sigma_rel_min);
}
END_TEST

START_TEST(test_calib__too_few_poses_refused) {
  vs_calib_plan_t pl;
  lab_plan(&pl);
  tl_rng_t rng = tl_seeded(4000012);
  vs_calib_problem_t p = observed(pl.pose, 5, NOISE_PX, &rng);
  vs_calib_options_t o;
  vs_calib_options_default(&o);
  vs_calib_result_t res;
  expect_refused(&res, &p, &o, "too few");
  ck_assert_ptr_nonnull(strstr(res.verdict, "too few poses: 5 < 6 needed"));
  /* the same 5 poses with a sixth are solved */
  p = observed(pl.pose, 6, NOISE_PX, &rng);
  ck_assert_int_eq(vs_calib_solve(&res, &p, &o), 0);
}
END_TEST

/* The tool held fixed, no rotation, translations across the cameras only: four coplanar
 * points at one depth. With the intrinsics free, focal length and distance trade off. */
START_TEST(test_calib__no_depth_variation_refused_with_intrinsics) {
  lab_setup();
  int np = home_poses(12);
  for (int k = 0; k < np; k++) {
    g_poses[k].p_mm[1] -= 6.0 * (k % 4);
    g_poses[k].p_mm[2] -= 6.0 * (k / 4);
  }
  tl_rng_t rng = tl_seeded(5000015);
  vs_calib_problem_t p = observed(g_poses, np, 0, &rng);
  vs_calib_options_t o;
  vs_calib_options_default(&o);
  o.intrinsics = true;
  o.fix_tool = true;
  vs_calib_result_t res;
  expect_refused(&res, &p, &o, "no depth");
  ck_assert_ptr_nonnull(strstr(res.verdict, "focal length"));
  ck_assert_ptr_nonnull(strstr(res.verdict, "not separable"));
  /* without the intrinsics the same poses determine the cameras */
  o.intrinsics = false;
  ck_assert_int_eq(vs_calib_solve(&res, &p, &o), 0);
}
END_TEST

START_TEST(test_calib__bad_arguments) {
  vs_calib_plan_t pl;
  lab_plan(&pl);
  tl_rng_t rng = tl_seeded(6000018);
  int no = tc_observe(g_obs, MAX_OBS, &g_tru, g_size, pl.pose, pl.npose, TC_X_T, TC_NPOINT, 0, &rng);
  vs_calib_options_t o;
  vs_calib_options_default(&o);
  vs_calib_result_t res;
  vs_calib_problem_t p = problem(&g_nom, pl.pose, pl.npose, g_obs, no);
  ck_assert_int_eq(vs_calib_solve(NULL, &p, &o), VS_E_ARG);
  ck_assert_int_eq(vs_calib_solve(&res, NULL, &o), VS_E_ARG);
  g_obs[3].point = 7;
  ck_assert_int_eq(vs_calib_solve(&res, &p, &o), VS_E_ARG);
  ck_assert_ptr_nonnull(strstr(res.verdict, "observation 3"));
  g_obs[3] = g_obs[2];
  ck_assert_int_eq(vs_calib_solve(&res, &p, &o), VS_E_ARG);
  ck_assert_ptr_nonnull(strstr(res.verdict, "repeats observation 2"));
  no = tc_observe(g_obs, MAX_OBS, &g_tru, g_size, pl.pose, pl.npose, TC_X_T, TC_NPOINT, 0, &rng);
  memcpy(g_poses, pl.pose, sizeof pl.pose[0] * pl.npose);
  g_poses[4].q[0] *= 2;
  p = problem(&g_nom, g_poses, pl.npose, g_obs, no);
  ck_assert_int_eq(vs_calib_solve(&res, &p, &o), VS_E_ARG);
  ck_assert_ptr_nonnull(strstr(res.verdict, "pose 4: quaternion norm"));
  g_poses[4] = pl.pose[4];
  g_obs[0].u_px = INFINITY;
  ck_assert_int_eq(vs_calib_solve(&res, &p, &o), VS_E_NONFINITE);
  g_obs[0].u_px = 100;
  o.reject_px = 0.5;  /* below huber_px */
  ck_assert_int_eq(vs_calib_solve(&res, &p, &o), VS_E_ARG);
  vs_calib_options_default(&o);
  p.rig.cam[1] = p.rig.cam[0];  /* both centres at one place */
  ck_assert_int_eq(vs_calib_solve(&res, &p, &o), VS_E_CAMERA);
}
END_TEST

/* ---------------------------------------------------------------------------------------- */
/* plan                                                                                      */

static double pose_margin(const vs_calib_pose_t *pose, const vs_calib_plan_params_t *pp) {
  double m = 1e300;
  for (int i = 0; i < 2; i++)
    for (int j = 0; j < TC_NPOINT; j++) {
      double P[3], u, v;
      tc_world(P, pose, TC_X_T[j]);
      ck_assert_int_eq(tc_pixel(&u, &v, &g_nom.cam[i], P), 0);
      m = fmin(m, fmin(fmin(u + 0.5, pp->width[i] - 0.5 - u), fmin(v + 0.5, pp->height[i] - 0.5 - v)));
    }
  return m;
}

/* The poses' translations span x, y and z (not in one plane) and their rotations (from the
 * start's orientation, W's axes) go both ways about all three axes. */
static void check_spread(const vs_calib_plan_t *pl) {
  double mean[3] = {0, 0, 0}, S[9] = {0}, rmin[3] = {0, 0, 0}, rmax[3] = {0, 0, 0};
  for (int k = 0; k < pl->npose; k++)
    for (int i = 0; i < 3; i++) mean[i] += pl->pose[k].p_mm[i] / pl->npose;
  for (int k = 0; k < pl->npose; k++) {
    double d[3], r[3];
    for (int i = 0; i < 3; i++) d[i] = pl->pose[k].p_mm[i] - mean[i];
    for (int i = 0; i < 9; i++) S[i] += d[i / 3] * d[i % 3] / pl->npose;
    const double *q = pl->pose[k].q;
    double sn = sqrt(1 - fmin(1, q[0] * q[0]));
    for (int i = 0; i < 3; i++) {
      r[i] = sn > 0 ? q[1 + i] / sn * 2 * acos(q[0]) : 0;
      rmin[i] = fmin(rmin[i], r[i]);
      rmax[i] = fmax(rmax[i], r[i]);
    }
  }
  double det = S[0] * (S[4] * S[8] - S[5] * S[7]) - S[1] * (S[3] * S[8] - S[5] * S[6]) +
               S[2] * (S[3] * S[7] - S[4] * S[6]);
  ck_assert_double_gt(det, pow(5.0, 6));  /* the scatter's volume: no plane */
  for (int i = 0; i < 3; i++) {
    ck_assert_double_gt(sqrt(S[4 * i]), 10);  /* RMS spread along each W axis > 10 mm */
    ck_assert_double_lt(rmin[i], -5 * DEG);
    ck_assert_double_gt(rmax[i], 5 * DEG);
  }
}

START_TEST(test_calib__plan_from_home_visible_spread_and_short) {
  lab_setup();
  vs_calib_plan_t pl;
  vs_calib_plan_params_t pp;
  double t0 = now_ms();
  plan_home(&pl, &pp);
  double ms = now_ms() - t0;
  ck_assert_int_ge(pl.npose, 12);
  ck_assert_int_eq(pl.npose, pp.npose);
  /* every tool point of every pose, and of the straight paths between them, inside both
   * nominal images with the margin; TCP and points in the box, TCP on the leash */
  int np = tc_path_frames(g_poses, MAX_POSES, &TC_HOME, pl.pose, pl.npose, 5, 1, 20);  /* 0.25 mm steps */
  double least = 1e300;
  for (int k = 0; k < np; k++) {
    least = fmin(least, pose_margin(&g_poses[k], &pp));
    for (int j = -1; j < TC_NPOINT; j++) {
      double P[3];
      if (j < 0) memcpy(P, g_poses[k].p_mm, sizeof P);
      else tc_world(P, &g_poses[k], TC_X_T[j]);
      for (int a = 0; a < 3; a++) {
        ck_assert_double_ge(P[a], pp.box_min_mm[a] - 1e-9);
        ck_assert_double_le(P[a], pp.box_max_mm[a] + 1e-9);
      }
    }
    for (int a = 0; a < 3; a++)
      ck_assert_double_le(fabs(g_poses[k].p_mm[a] - TC_HOME.p_mm[a]), pp.max_trans_mm[a] + 1e-9);
  }
  ck_assert_msg(least >= pp.margin_px - 0.5, "least margin %.2f px", least);  /* 0.5: samples vs planner's */
  double at_poses = 1e300;
  for (int k = 0; k < pl.npose; k++) at_poses = fmin(at_poses, pose_margin(&pl.pose[k], &pp));
  ck_assert_double_ge(at_poses, pp.margin_px);
  /* the motion time, recomputed here: <= 15 s */
  double T = 0;
  const vs_calib_pose_t *a = &TC_HOME;
  for (int k = 0; k <= pl.npose; k++) {
    const vs_calib_pose_t *b = k < pl.npose ? &pl.pose[k] : &TC_HOME;
    double d[3], dot = 0;
    for (int i = 0; i < 3; i++) d[i] = b->p_mm[i] - a->p_mm[i];
    for (int i = 0; i < 4; i++) dot += a->q[i] * b->q[i];
    double ang = 2 * acos(fmin(1, fabs(dot)));
    T += fmax(tl_norm(d) / 50, ang / 0.35);
    a = b;
  }
  ck_assert_double_eq_tol(T, pl.time_s, 1e-6);
  ck_assert_double_eq_tol(vs_calib_motion_time(&TC_HOME, pl.pose, pl.npose, 50, 0.35), T, 1e-9);
  ck_assert_double_le(T, 15);
  check_spread(&pl);
  fprintf(stderr, "plan: %d poses, %.2f s, %.0f mm, %.2f rad, least margin %.1f px (sampled %.1f), "
          "half-extents %.0f %.0f %.0f mm, rotation %.1f deg, %.1f ms\n", pl.npose, pl.time_s,
          pl.path_mm, pl.path_rad, pl.min_margin_px, least, pl.half_mm[0], pl.half_mm[1],
          pl.half_mm[2], pl.rot_rad / DEG, ms);
}
END_TEST

START_TEST(test_calib__plan_refuses_what_cannot_fit) {
  lab_setup();
  vs_calib_plan_t pl;
  vs_calib_plan_params_t pp;
  char msg[VS_CALIB_TEXT_LEN];
  ck_assert_int_eq(vs_calib_plan_params_default(&pp, &TC_HOME, &TC_X_T[0][0], TC_NPOINT), 0);
  pp.margin_px = 60;  /* the tool is 51 px from camera 0's top at home */
  ck_assert_int_eq(vs_calib_plan(&pl, &TC_HOME, &g_nom, &TC_X_T[0][0], TC_NPOINT, &pp, msg, sizeof msg),
                   VS_E_NO_SOLUTION);
  ck_assert_ptr_nonnull(strstr(msg, "not inside both nominal images"));
  pp.margin_px = 30;
  pp.npose = 8;
  ck_assert_int_eq(vs_calib_plan(&pl, &TC_HOME, &g_nom, &TC_X_T[0][0], TC_NPOINT, &pp, msg, sizeof msg),
                   VS_E_ARG);
  pp.npose = 24;
  for (int a = 0; a < 3; a++) pp.max_trans_mm[a] = 0;
  ck_assert_int_eq(vs_calib_plan(&pl, &TC_HOME, &g_nom, &TC_X_T[0][0], TC_NPOINT, &pp, msg, sizeof msg),
                   VS_E_NO_SOLUTION);
  ck_assert_ptr_nonnull(strstr(msg, "no ring fits"));
}
END_TEST

/* ---------------------------------------------------------------------------------------- */
/* cli: handeye-calib-solve run as a process                                                 */

static char g_dir[256];

static void tmpdir(void) {
  snprintf(g_dir, sizeof g_dir, "/tmp/test_calib.XXXXXX");
  ck_assert_ptr_nonnull(mkdtemp(g_dir));
}

/* Removes g_dir and the files in it (the tests make no subdirectories). */
static void rm_tmpdir(void) {
  DIR *d = opendir(g_dir);
  ck_assert_ptr_nonnull(d);
  char p[600];
  for (struct dirent *e = readdir(d); e; e = readdir(d)) {
    if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
    snprintf(p, sizeof p, "%s/%s", g_dir, e->d_name);
    unlink(p);
  }
  closedir(d);
  ck_assert_int_eq(rmdir(g_dir), 0);
}

static const char *tpath(const char *name) {
  static char p[16][512];  /* a few paths alive at once (argument lists) */
  static int k;
  k = (k + 1) % 16;
  snprintf(p[k], sizeof p[k], "%s/%s", g_dir, name);
  return p[k];
}

static const char *root(void) {
  const char *r = getenv("HANDEYE_ROOT");
  return r ? r : ".";
}

static const char *cameras_ini(void) {
  static char p[1024];
  snprintf(p, sizeof p, "%s/config/cameras.ini", root());
  return p;
}

/* Runs handeye-calib-solve with args (NULL-terminated), stdout and stderr into files; returns
 * the exit code (or -1). */
static int run_cli(const char *const *args) {
  const char *b = getenv("HANDEYE_BUILD");
  char exe[1024];
  snprintf(exe, sizeof exe, "%s/bin/handeye-calib-solve", b ? b : "build");
  const char *argv[32] = {exe};
  int n = 1;
  for (; args[n - 1] && n < 31; n++) argv[n] = args[n - 1];
  argv[n] = NULL;
  pid_t pid = fork();
  ck_assert_int_ge(pid, 0);
  if (pid == 0) {
    int o = open(tpath("stdout"), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    int e = open(tpath("stderr"), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (o < 0 || e < 0 || chdir(root()) != 0) _exit(127);
    dup2(o, 1);
    dup2(e, 2);
    execv(exe, (char *const *)argv);
    _exit(127);
  }
  int st;
  ck_assert_int_eq(waitpid(pid, &st, 0), pid);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static char *slurp(const char *path) {
  static char buf[1 << 16];
  FILE *f = fopen(path, "r");
  if (!f) return NULL;
  size_t n = fread(buf, 1, sizeof buf - 1, f);
  buf[n] = 0;
  fclose(f);
  return buf;
}

static bool exists(const char *path) {
  struct stat s;
  return stat(path, &s) == 0;
}

/* An observation file of poses and observations (the tool points by TC_POINT_NAME). */
static void write_obsfile(const char *path, const vs_calib_pose_t *poses, int np,
                          const vs_calib_obs_t *obs, int no) {
  FILE *f = fopen(path, "w");
  ck_assert_ptr_nonnull(f);
  fprintf(f, "# test_calib\n");
  for (int j = 0; j < TC_NPOINT; j++)
    fprintf(f, "point %s %.17g %.17g %.17g\n", TC_POINT_NAME[j], TC_X_T[j][0], TC_X_T[j][1], TC_X_T[j][2]);
  for (int k = 0; k < np; k++)
    fprintf(f, "pose %d %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", 100 + k, poses[k].p_mm[0],
            poses[k].p_mm[1], poses[k].p_mm[2], poses[k].q[0], poses[k].q[1], poses[k].q[2], poses[k].q[3]);
  for (int t = 0; t < no; t++)
    fprintf(f, "obs %d %s %d %.17g %.17g  # a comment\n", 100 + obs[t].pose,
            TC_POINT_NAME[obs[t].point], obs[t].cam, obs[t].u_px, obs[t].v_px);
  fclose(f);
}

START_TEST(test_calib__cli_writes_a_file_that_reloads_to_the_solution) {
  lab_setup();
  tmpdir();
  vs_calib_plan_t pl;
  vs_calib_plan_params_t pp;
  plan_home(&pl, &pp);
  tl_rng_t rng = tl_seeded(7000021);
  int no = tc_observe(g_obs, MAX_OBS, &g_tru, g_size, pl.pose, pl.npose, TC_X_T, TC_NPOINT, NOISE_PX, &rng);
  write_obsfile(tpath("lab.obs"), pl.pose, pl.npose, g_obs, no);
  const char *args[] = {tpath("lab.obs"), "--cameras", cameras_ini(), "--truth", cameras_ini(),
                        "--out", tpath("solved.ini"), "--json", tpath("report.json"), NULL};
  int rc = run_cli(args);
  ck_assert_msg(rc == 0, "exit %d: %s", rc, slurp(tpath("stderr")));
  char *out = slurp(tpath("stdout"));
  ck_assert_ptr_nonnull(strstr(out, "camera 0: reprojection RMS"));
  ck_assert_ptr_nonnull(strstr(out, "condition"));
  ck_assert_ptr_nonnull(strstr(out, "camera 1 against the truth"));
  /* the same problem solved here */
  vs_calib_problem_t p = problem(&g_nom, pl.pose, pl.npose, g_obs, no);
  vs_calib_options_t o;
  vs_calib_options_default(&o);
  vs_calib_result_t res;
  ck_assert_int_eq(vs_calib_solve(&res, &p, &o), 0);
  for (int i = 0; i < 2; i++) {
    he_camera_cfg_t cfg;
    char err[256];
    double c[3], R[9];
    ck_assert_msg(he_camera_cfg_load(&cfg, tpath("solved.ini"), "nominal", i, NULL, 0, err, sizeof err) == 0, "%s", err);
    ck_assert_int_eq(he_camera_cfg_pose(&cfg, c, R), 0);
    ck_assert_double_le(max_abs_diff(R, res.rig.cam[i].R, 9), 1e-9);
    ck_assert_double_le(max_abs_diff(c, res.rig.cam[i].c, 3), 1e-9);
    ck_assert_double_eq_tol(cfg.fx_px, res.rig.cam[i].fx, 1e-9);
    ck_assert_int_eq(cfg.width, g_size[i][0]);
    ck_assert_int_eq(cfg.height, g_size[i][1]);
  }
  char *ini = slurp(tpath("solved.ini"));
  ck_assert_ptr_nonnull(strstr(ini, "# calibrated by handeye-calib-solve at "));
  ck_assert_ptr_nonnull(strstr(ini, "from 24 poses"));
  ck_assert_ptr_nonnull(strstr(ini, "reprojection RMS camera 0"));
  char *js = slurp(tpath("report.json"));
  ck_assert_ptr_nonnull(strstr(js, "\"status\": \"ok\""));
  ck_assert_ptr_nonnull(strstr(js, "\"rms_px\""));
  ck_assert_ptr_nonnull(strstr(js, "\"translation_mm\""));
  ck_assert_ptr_nonnull(strstr(js, "\"tool.tl\""));
  ck_assert(!exists(tpath("solved.ini.tmp")));
  rm_tmpdir();
}
END_TEST

static void write_text(const char *path, const char *text) {
  FILE *f = fopen(path, "w");
  ck_assert_ptr_nonnull(f);
  fputs(text, f);
  fclose(f);
}

START_TEST(test_calib__cli_bad_input_exit_2_with_file_and_line) {
  tmpdir();
  const char *head = "point a 0 0 0\npoint b 10 0 0\n";
  struct { const char *body; int line; const char *what; } cases[] = {
      {"pose 1 0 0 500 1 0 0 0\nfoo 1 2 3\n", 4, "unknown keyword 'foo'"},
      {"pose 1 0 0 500 0.5 0 0 0\n", 3, "quaternion norm 0.5"},
      {"pose 1 0 0 500 1 0 0 0\nobs 1 c 0 10 10\n", 4, "point c is not defined"},
      {"pose 1 0 0 500 1 0 0 0\nobs 2 a 0 10 10\n", 4, "pose 2 is not defined"},
      {"pose 1 0 0 500 1 0 0 0\nobs 1 a 2 10 10\n", 4, "camera '2' is not 0 or 1"},
      {"pose 1 0 0 500 1 0 0 0\nobs 1 a 0 10 10\nobs 1 a 0 11 10\n", 5, "already observed on line 4"},
      {"pose 1 0 0 500 1 0 0 0\nobs 1 a 0 1O 10\n", 4, "is not two numbers"},
      {"pose 1 0 0 500 1 0 0\n", 3, "got 8 fields"},
      {"pose 1 0 0 500 1 0 0 0\npose 1 0 0 500 1 0 0 0\n", 4, "already defined on line 3"},
      {"point a 1 2 3\n", 3, "already defined on line 1"},
  };
  for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
    char text[512], want[256];
    snprintf(text, sizeof text, "%s%s", head, cases[k].body);
    write_text(tpath("bad.obs"), text);
    const char *args[] = {tpath("bad.obs"), "--cameras", cameras_ini(), "--out", tpath("never.ini"),
                          "--json", tpath("bad.json"), NULL};
    ck_assert_int_eq(run_cli(args), 2);
    char *err = slurp(tpath("stderr"));
    snprintf(want, sizeof want, "%s:%d: ", tpath("bad.obs"), cases[k].line);
    ck_assert_msg(strstr(err, want) && strstr(err, cases[k].what), "case %zu: want '%s' ... '%s', got: %s",
                  k, want, cases[k].what, err);
    ck_assert(!exists(tpath("never.ini")));
    ck_assert_ptr_nonnull(strstr(slurp(tpath("bad.json")), "\"status\": \"bad_input\""));
  }
  /* a bad cameras file names its file and line; a missing option is bad input */
  write_text(tpath("ok.obs"), "point a 0 0 0\npose 1 350 0 200 1 0 0 0\nobs 1 a 0 10 10\n");
  write_text(tpath("cams.ini"), "[nominal.camera0]\nwidth = 640\nheight = 480\nfx_px = -3\n");
  const char *a1[] = {tpath("ok.obs"), "--cameras", tpath("cams.ini"), NULL};
  ck_assert_int_eq(run_cli(a1), 2);
  ck_assert_ptr_nonnull(strstr(slurp(tpath("stderr")), "cams.ini:4: [nominal.camera0] fx_px"));
  const char *a2[] = {tpath("ok.obs"), NULL};
  ck_assert_int_eq(run_cli(a2), 2);
  const char *a3[] = {"--plan", "--start", "1", "2", "--cameras", cameras_ini(), NULL};
  ck_assert_int_eq(run_cli(a3), 2);
  rm_tmpdir();
}
END_TEST

START_TEST(test_calib__cli_ill_conditioned_exit_1_writes_nothing) {
  lab_setup();
  tmpdir();
  int np = 10;
  for (int k = 0; k < np; k++) {
    g_poses[k] = TC_HOME;
    g_poses[k].p_mm[0] -= 8.0 * k;  /* along -x only, no rotation */
  }
  tl_rng_t rng = tl_seeded(8000024);
  int no = tc_observe(g_obs, MAX_OBS, &g_tru, g_size, g_poses, np, TC_X_T, TC_NPOINT, NOISE_PX, &rng);
  write_obsfile(tpath("line.obs"), g_poses, np, g_obs, no);
  const char *args[] = {tpath("line.obs"), "--cameras", cameras_ini(), "--out", tpath("never.ini"),
                        "--json", tpath("line.json"), NULL};
  ck_assert_int_eq(run_cli(args), 1);
  char *err = slurp(tpath("stderr"));
  ck_assert_ptr_nonnull(strstr(err, "refused (nothing written)"));
  ck_assert_ptr_nonnull(strstr(err, "tool point offsets are not separable from camera 0 position"));
  ck_assert(!exists(tpath("never.ini")));
  ck_assert(!exists(tpath("never.ini.tmp")));
  char *js = slurp(tpath("line.json"));
  ck_assert_ptr_nonnull(strstr(js, "\"status\": \"unobservable\""));
  ck_assert_ptr_nonnull(strstr(js, "\"written\": null"));
  rm_tmpdir();
}
END_TEST

START_TEST(test_calib__cli_plan_prints_the_library_plan) {
  lab_setup();
  tmpdir();
  const char *args[] = {"--plan", "--start", "348.5", "120", "278", "1", "0", "0", "0", "--cameras",
                        cameras_ini(), "--json", tpath("plan.json"), NULL};
  int rc = run_cli(args);
  ck_assert_msg(rc == 0, "exit %d: %s", rc, slurp(tpath("stderr")));
  vs_calib_plan_t pl;
  vs_calib_plan_params_t pp;
  plan_home(&pl, &pp);
  char *out = slurp(tpath("stdout"));
  int n = 0, points = 0;
  for (char *line = strtok(out, "\n"); line; line = strtok(NULL, "\n")) {
    int id;
    double v[7];
    char name[64];
    if (sscanf(line, "point %63s %lf %lf %lf", name, &v[0], &v[1], &v[2]) == 4) {
      ck_assert_double_le(max_abs_diff(v, TC_X_T[points], 3), 1e-12);  /* from config/scene.ini */
      ck_assert_str_eq(name, TC_POINT_NAME[points]);
      points++;
    }
    if (sscanf(line, "pose %d %lf %lf %lf %lf %lf %lf %lf", &id, &v[0], &v[1], &v[2], &v[3], &v[4],
               &v[5], &v[6]) != 8)
      continue;
    ck_assert_int_eq(id, n);
    ck_assert_double_le(max_abs_diff(v, pl.pose[n].p_mm, 3), 1e-9);
    ck_assert_double_le(max_abs_diff(v + 3, pl.pose[n].q, 4), 1e-12);
    n++;
  }
  ck_assert_int_eq(points, TC_NPOINT);
  ck_assert_int_eq(n, pl.npose);
  char *js = slurp(tpath("plan.json"));
  ck_assert_ptr_nonnull(strstr(js, "\"poses\": ["));
  ck_assert_ptr_nonnull(strstr(js, "\"time_s\""));
  rm_tmpdir();
}
END_TEST

void he_check_suites(SRunner *sr)
{
  const he_check_case_t cases[] = {
      {"calib", "jacobian_blocks", test_calib__jacobian_blocks_vs_central_differences, 60, NULL},
      {"calib", "residual_arguments", test_calib__residual_arguments, 10, NULL},
      {"calib", "start_errors", test_calib__start_errors_are_as_stated, 10, NULL},
      {"calib", "known_answer_extrinsics", test_calib__known_answer_noise_free_extrinsics, 60, NULL},
      {"calib", "known_answer_intrinsics", test_calib__known_answer_noise_free_intrinsics, 60, NULL},
      {"calib", "lab_extrinsics", test_calib__lab_three_starts_extrinsics, 120, NULL},
      {"calib", "lab_intrinsics_path", test_calib__lab_three_starts_intrinsics_with_path_frames, 120, NULL},
      {"calib", "covariance_extrinsics", test_calib__covariance_matches_scatter_extrinsics, 60, NULL},
      {"calib", "covariance_intrinsics", test_calib__covariance_matches_scatter_intrinsics, 60, NULL},
      {"calib", "outliers", test_calib__outliers_do_not_break_the_solution, 60, NULL},
      {"calib", "one_line", test_calib__poses_on_one_line_refused, 60, NULL},
      {"calib", "too_few", test_calib__too_few_poses_refused, 60, NULL},
      {"calib", "no_depth", test_calib__no_depth_variation_refused_with_intrinsics, 60, NULL},
      {"calib", "bad_arguments", test_calib__bad_arguments, 60, NULL},
      {"calib", "plan_home", test_calib__plan_from_home_visible_spread_and_short, 60, NULL},
      {"calib", "plan_refuses", test_calib__plan_refuses_what_cannot_fit, 60, NULL},
      {"calib", "cli_writes", test_calib__cli_writes_a_file_that_reloads_to_the_solution, 120, NULL},
      {"calib", "cli_bad_input", test_calib__cli_bad_input_exit_2_with_file_and_line, 120, NULL},
      {"calib", "cli_ill_conditioned", test_calib__cli_ill_conditioned_exit_1_writes_nothing, 120, NULL},
      {"calib", "cli_plan", test_calib__cli_plan_prints_the_library_plan, 120, NULL},
  };
  he_check_add(sr, cases, HE_NCASES(cases));
}
