/* test_libvs: libvs through its C API. Suites: camera, jacobian, estimate, skill (closed
 * loops), singular, station, stability. Seeded, deterministic. */
#include "check_main.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "stab2d_check.h"
#include "tl_util.h"
#include "vs.h"

static const vs_skill_kind_t KINDS[] = {VS_SKILL_POSITION, VS_SKILL_POSE, VS_SKILL_ALIGN,
                                        VS_SKILL_ALIGN_POINT, VS_SKILL_GAMMA, VS_SKILL_HOLD};
static const char *KNAME[] = {"position", "pose", "align", "align_point", "gamma", "hold"};
#define NKINDS 6

static bool translation_only(vs_skill_kind_t k) { return k == VS_SKILL_POSITION || k == VS_SKILL_HOLD; }

/* ---------------------------------------------------------------------------------------- */
/* camera                                                                                    */

/* The lab rig (tl_rig_lab). */
static vs_rig_t lab_rig(void) {
  vs_rig_t rig;
  tl_rig_lab(&rig);
  return rig;
}

START_TEST(test_camera__pixel_point_roundtrip_with_distortion) {
  double c[3] = {0, 0, 0}, R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  vs_camera_t cam;
  ck_assert_int_eq(vs_camera_init(&cam, 800, 790, 320, 240, -0.2, 0.05, 0.001, -0.002, c, R), 0);
  tl_rng_t r;
  tl_seed(&r, 1);
  for (int k = 0; k < 200; k++) {
    double p[2] = {tl_uniform(&r, -0.35, 0.35), tl_uniform(&r, -0.28, 0.28)}, q[2], u, v;
    ck_assert_int_eq(vs_camera_point_to_pixel(&u, &v, &cam, p), 0);
    ck_assert_int_eq(vs_camera_pixel_to_point(q, &cam, u, v), 0);
    ck_assert_double_eq_tol(q[0], p[0], 1e-10);
    ck_assert_double_eq_tol(q[1], p[1], 1e-10);
  }
}
END_TEST

START_TEST(test_camera__pixel_line_keeps_direction_and_zero_on_line) {
  /* App. A with the sign fix: l = (n, -n.p), p.l = 0 on the line, n at theta + pi/2 */
  double c[3] = {0, 0, 0}, R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  vs_camera_t cam;
  ck_assert_int_eq(vs_camera_init(&cam, 1136.4, 1136.4, 319.5, 239.5, 0, 0, 0, 0, c, R), 0);
  tl_rng_t r;
  tl_seed(&r, 2);
  for (int k = 0; k < 100; k++) {
    double th = tl_uniform(&r, -M_PI, M_PI), u0 = tl_uniform(&r, 100, 500), v0 = tl_uniform(&r, 100, 400);
    double nx = cos(th + M_PI / 2), ny = sin(th + M_PI / 2), d = nx * u0 + ny * v0, l[3];
    ck_assert_int_eq(vs_camera_pixel_line_to_line(l, &cam, u0 + 3 * nx, v0 + 3 * ny, nx, ny, d), 0);
    for (double t = -50; t <= 50; t += 25) {
      double p[2];
      ck_assert_int_eq(vs_camera_pixel_to_point(p, &cam, u0 + t * cos(th), v0 + t * sin(th)), 0);
      ck_assert_double_eq_tol(p[0] * l[0] + p[1] * l[1] + l[2], 0, 1e-12);
    }
    ck_assert_double_eq_tol(l[0], nx, 1e-9); /* fx = fy: the normal is unchanged, sign kept */
    ck_assert_double_eq_tol(l[1], ny, 1e-9);
  }
  double l[3];
  ck_assert_int_eq(vs_camera_pixel_line_to_line(l, &cam, 0, 0, 0.5, 0.5, 0), VS_E_ARG);
  ck_assert_int_eq(vs_camera_pixel_line_to_line(l, &cam, NAN, 0, 1, 0, 0), VS_E_NONFINITE);
}
END_TEST

START_TEST(test_camera__invalid_models_rejected) {
  double c[3] = {0, 0, 0}, R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, Rbad[9] = {1, 0, 0, 0, 1, 0, 0, 0, -1};
  vs_camera_t cam;
  ck_assert_int_eq(vs_camera_init(&cam, -1, 1, 0, 0, 0, 0, 0, 0, c, R), VS_E_CAMERA);
  ck_assert_int_eq(vs_camera_init(&cam, 1, 1, 0, 0, 0, 0, 0, 0, c, Rbad), VS_E_CAMERA);
  ck_assert_int_eq(vs_camera_init(&cam, 1, NAN, 0, 0, 0, 0, 0, 0, c, R), VS_E_NONFINITE);
  ck_assert_int_eq(vs_camera_init(NULL, 1, 1, 0, 0, 0, 0, 0, 0, c, R), VS_E_ARG);
  ck_assert_int_eq(vs_camera_init_unit(&cam, c, R), 0);
  double P[3] = {0, 0, -5}, p[2];
  ck_assert_int_eq(vs_project_point(p, NULL, &cam, P), VS_E_BEHIND);
  double Ld[3] = {0, 0, 10}, Lv[3] = {0, 0, 1}, l[3];
  ck_assert_int_eq(vs_project_line(l, &cam, Ld, Lv), VS_E_LINE_OF_SIGHT);
  ck_assert_str_eq(vs_strerror(VS_E_BASELINE), "point on the camera baseline");
  ck_assert_str_eq(vs_strerror(12345), "unknown error");
}
END_TEST

/* The pixel conversions remember the cameras last found valid: a camera changed after it passed
 * is checked again (a bad rotation, a bad focal length, a NaN), and passes again once restored. */
START_TEST(test_camera__conversions_check_a_changed_camera) {
  vs_rig_t rig = lab_rig();
  double p[2], l[3], u, v;
  for (int pass = 0; pass < 2; pass++)
    for (int i = 0; i < 2; i++) ck_assert_int_eq(vs_camera_pixel_to_point(p, &rig.cam[i], 0.01, 0.02), 0);
  vs_camera_t bad = rig.cam[0];
  bad.R[0] += 1e-3;   /* no longer orthonormal */
  ck_assert_int_eq(vs_camera_pixel_to_point(p, &bad, 0.01, 0.02), VS_E_CAMERA);
  ck_assert_int_eq(vs_camera_pixel_line_to_line(l, &bad, 0.01, 0.02, 1, 0, 0.01), VS_E_CAMERA);
  ck_assert_int_eq(vs_camera_point_to_pixel(&u, &v, &bad, p), VS_E_CAMERA);
  bad = rig.cam[1];
  bad.fx = -bad.fx;
  ck_assert_int_eq(vs_camera_pixel_to_point(p, &bad, 0.01, 0.02), VS_E_CAMERA);
  bad = rig.cam[1];
  bad.k1 = NAN;
  ck_assert_int_eq(vs_camera_pixel_to_point(p, &bad, 0.01, 0.02), VS_E_NONFINITE);
  for (int i = 0; i < 2; i++) ck_assert_int_eq(vs_camera_pixel_to_point(p, &rig.cam[i], 0.01, 0.02), 0);
}
END_TEST

/* ---------------------------------------------------------------------------------------- */
/* Jacobians against central differences                                                     */

static void move_tool(vs_geometry_t *g, vs_skill_kind_t k, const vs_twist_t *tw, double h) {
  (void)k;
  tl_move_point(g->tool, tw, h);
  for (int j = 0; j < 2; j++) {
    tl_move_point(g->line_d[j], tw, h);
    tl_move_dir(g->line_v[j], tw, h);
  }
}

/* ||J_fd - J|| / ||J|| (Frobenius), -1 if the configuration is undefined */
static double jac_rel_err(vs_skill_kind_t kind, const vs_rig_t *rig, const vs_geometry_t *g, int xcam) {
  double e[VS_MAX_ROWS], J[VS_MAX_ROWS * 6];
  int rows;
  if (vs_skill_error(e, J, &rows, kind, rig, g, xcam)) return -1;
  int nc = translation_only(kind) ? 3 : 6;
  double num = 0, den = 0;
  for (int c = 0; c < nc; c++) {
    double h = c < 3 ? 1e-4 : 1e-6;
    vs_twist_t tw;
    memset(&tw, 0, sizeof tw);
    memcpy(tw.a, g->a, sizeof tw.a);
    if (c < 3) tw.u[c] = 1;
    else tw.w[c - 3] = 1;
    vs_geometry_t gp = *g, gm = *g;
    move_tool(&gp, kind, &tw, h);
    move_tool(&gm, kind, &tw, -h);
    double ep[VS_MAX_ROWS], em[VS_MAX_ROWS];
    if (vs_skill_error(ep, NULL, NULL, kind, rig, &gp, xcam) ||
        vs_skill_error(em, NULL, NULL, kind, rig, &gm, xcam))
      return -1;
    for (int j = 0; j < rows; j++) {
      double d = (ep[j] - em[j]) / (2 * h) - J[j * 6 + c];
      num += d * d;
      den += J[j * 6 + c] * J[j * 6 + c];
    }
  }
  if (!translation_only(kind)) { /* nothing else may be set */
  } else {
    for (int j = 0; j < rows; j++)
      for (int c = 3; c < 6; c++) ck_assert(J[j * 6 + c] == 0);
  }
  return sqrt(num / (den > 0 ? den : 1e-300));
}

static void random_geometry(vs_geometry_t *g, tl_rng_t *r) {
  memset(g, 0, sizeof *g);
  for (int i = 0; i < 3; i++) {
    double lo = (i == 0 ? 250 : i == 1 ? -120 : 70), hi = lo + (i == 1 ? 240 : 200);
    for (int j = 0; j < 3; j++) g->target[j][i] = tl_uniform(r, lo, hi);
    g->tool[i] = tl_uniform(r, lo, hi);
    g->line_d[0][i] = tl_uniform(r, lo, hi);
    g->line_d[1][i] = tl_uniform(r, lo, hi);
    g->a[i] = tl_uniform(r, lo, hi);
  }
  tl_unit(r, g->line_v[0]);
  tl_unit(r, g->line_v[1]);
}

START_TEST(test_jacobian__all_skills_random_vs_central_differences) {
  vs_rig_t rig;
  tl_rig_lab(&rig);
  for (int ki = 0; ki < NKINDS; ki++) {
    tl_rng_t r;
    tl_seed(&r, 100 + ki);
    int ok = 0;
    double worst = 0;
    for (int n = 0; n < 400 && ok < 120; n++) {
      vs_geometry_t g;
      random_geometry(&g, &r);
      for (int xcam = 0; xcam < (KINDS[ki] == VS_SKILL_ALIGN_POINT ? 2 : 1); xcam++) {
        double err = jac_rel_err(KINDS[ki], &rig, &g, xcam);
        if (err < 0) continue;
        ok++;
        if (err > worst) worst = err;
        ck_assert_msg(err < 1e-6, "%s: Jacobian rel err %g at sample %d", KNAME[ki], err, n);
      }
    }
    ck_assert_msg(ok >= 100, "%s: only %d defined configurations", KNAME[ki], ok);
  }
}
END_TEST

START_TEST(test_jacobian__hard_cases) {
  vs_rig_t rig;
  tl_rig_lab(&rig);
  vs_geometry_t g0;
  tl_goal_lab(&g0);
  for (int ki = 0; ki < NKINDS; ki++) {
    vs_skill_kind_t k = KINDS[ki];
    /* at the goal with tiny offsets (e ~ 0) */
    vs_geometry_t g = g0;
    g.tool[0] += 1e-7;
    g.line_d[0][1] += 1e-7;
    double err = jac_rel_err(k, &rig, &g, 0);
    ck_assert_msg(err >= 0 && err < 1e-6, "%s tiny offsets: %g", KNAME[ki], err);
    /* a tool point and lines near the baseline (1 mm in front of its midpoint) */
    g = g0;
    double nb[3] = {999, 3, 200};
    memcpy(g.tool, nb, sizeof nb);
    if (!translation_only(k)) memcpy(g.line_d[0], nb, sizeof nb);
    err = jac_rel_err(k, &rig, &g, 0);
    ck_assert_msg(err >= 0 && err < 1e-6, "%s near baseline: %g", KNAME[ki], err);
    /* lines nearly in an epipolar plane (direction ~ baseline, 1e-4 off) */
    g = g0;
    double ev[3] = {1e-4, 1, 1e-4};
    double n = tl_norm(ev);
    for (int i = 0; i < 3; i++) g.line_v[0][i] = g.line_v[1][i] = ev[i] / n;
    g.line_v[1][0] = -g.line_v[1][0];
    err = jac_rel_err(k, &rig, &g, 0);
    ck_assert_msg(err >= 0 && err < 1e-6, "%s near epipolar: %g", KNAME[ki], err);
    /* rotation about a far-away centre, tiny rotations dominate */
    g = g0;
    g.a[0] = -5000;
    g.a[2] = 3000;
    err = jac_rel_err(k, &rig, &g, 1);
    ck_assert_msg(err >= 0 && err < 1e-6, "%s far centre: %g", KNAME[ki], err);
  }
}
END_TEST

START_TEST(test_jacobian__printed_normalisation_jacobian_is_wrong) {
  /* the derived N(m) is the one vs uses (the FD tests above); the report's printed one fails */
  double m[3] = {0.3, -0.7, 0.4};
  double r2 = m[0] * m[0] + m[1] * m[1], r3 = r2 * sqrt(r2);
  double printed[9] = {m[0] * m[0], -m[0] * m[1], 0, -m[0] * m[1], m[1] * m[1], 0,
                       -m[2] * m[0], -m[2] * m[0], r2};
  double worst = 0;
  for (int c = 0; c < 3; c++) {
    double mp[3], mm[3], h = 1e-6;
    memcpy(mp, m, sizeof m);
    memcpy(mm, m, sizeof m);
    mp[c] += h;
    mm[c] -= h;
    double np = hypot(mp[0], mp[1]), nm = hypot(mm[0], mm[1]);
    for (int j = 0; j < 3; j++) {
      double fd = (mp[j] / np - mm[j] / nm) / (2 * h);
      double d = fabs(fd - printed[j * 3 + c] / r3);
      if (d > worst) worst = d;
    }
  }
  ck_assert(worst > 0.1);
}
END_TEST

/* ---------------------------------------------------------------------------------------- */
/* estimation                                                                                */

START_TEST(test_estimate__noise_free_triangulation_and_lines_exact) {
  vs_rig_t rig;
  tl_rig_lab(&rig);
  tl_rng_t r;
  tl_seed(&r, 7);
  for (int n = 0; n < 200; n++) {
    vs_geometry_t g;
    random_geometry(&g, &r);
    vs_obs_t o = {0};
    if (vs_observe(&o, &rig, &g, VS_SKILL_POSE)) continue;
    double P[3], cond;
    ck_assert_int_eq(vs_point_triangulate(P, &cond, &rig, &o.target[0]), 0);
    for (int i = 0; i < 3; i++) ck_assert_double_eq_tol(P[i], g.target[0][i], 1e-9);
    ck_assert(cond >= 1 && isfinite(cond));
    double Lv[3];
    int rc = vs_line_dir_estimate(Lv, &rig, &o.line[0], g.line_d[0]);
    if (rc == VS_E_EPIPOLAR) continue;
    ck_assert_int_eq(rc, 0);
    /* observations are h_i(L) exactly: the sign rule must return +L_v */
    for (int i = 0; i < 3; i++) ck_assert_double_eq_tol(Lv[i], g.line_v[0][i], 1e-9);
    /* flipping both observations flips the estimate (the two consistent assignments, 4.2) */
    vs_line_obs_t f = o.line[0];
    for (int i = 0; i < 2; i++)
      for (int j = 0; j < 3; j++) f.l[i][j] = -f.l[i][j];
    ck_assert_int_eq(vs_line_dir_estimate(Lv, &rig, &f, g.line_d[0]), 0);
    for (int i = 0; i < 3; i++) ck_assert_double_eq_tol(Lv[i], -g.line_v[0][i], 1e-9);
    /* flipping one is inconsistent */
    for (int j = 0; j < 3; j++) f.l[0][j] = -f.l[0][j];
    ck_assert_int_eq(vs_line_dir_estimate(Lv, &rig, &f, g.line_d[0]), VS_E_SIGN);
  }
}
END_TEST

START_TEST(test_estimate__sequential_estimators_converge_under_noise) {
  vs_rig_t rig;
  tl_rig_lab(&rig);
  vs_geometry_t g;
  tl_goal_lab(&g);
  tl_rng_t r;
  tl_seed(&r, 9);
  /* a moving tool point with feed-forward, k3 = 0.3, sigma = 1e-4 (0.1 px at 1000 px) */
  double X[3] = {320, 30, 200}, Xh[3] = {340, 10, 180};
  vs_twist_t tw = {{5, -3, 2}, {0.02, -0.01, 0.03}, {350, 0, 170}};
  double err_sum = 0;
  int cnt = 0;
  for (int n = 0; n < 400; n++) {
    tl_move_point(X, &tw, 0.1);
    vs_point_obs_t o = {0};
    for (int i = 0; i < 2; i++) {
      vs_project_point(o.x[i], NULL, &rig.cam[i], X);
      o.x[i][0] += 1e-4 * tl_gauss(&r);
      o.x[i][1] += 1e-4 * tl_gauss(&r);
    }
    ck_assert_int_eq(vs_point_update(Xh, &rig, &o, tw.u, tw.w, tw.a, 0.1, 0.3), 0);
    if (n >= 100) {
      double d[3] = {Xh[0] - X[0], Xh[1] - X[1], Xh[2] - X[2]};
      err_sum += tl_dot(d, d);
      cnt++;
    }
  }
  double rms = sqrt(err_sum / cnt);
  ck_assert_msg(rms < 1.0, "point estimator rms %g mm", rms);
  /* without noise, a translating point is tracked exactly through the feed-forward (k3 < 1) */
  double Y[3] = {320, 30, 200}, Yh[3] = {330, 35, 190};
  vs_twist_t tt = {{5, -3, 2}, {0, 0, 0}, {0, 0, 0}};
  for (int n = 0; n < 80; n++) {
    tl_move_point(Y, &tt, 0.1);
    vs_point_obs_t o = {0};
    for (int i = 0; i < 2; i++) vs_project_point(o.x[i], NULL, &rig.cam[i], Y);
    ck_assert_int_eq(vs_point_update(Yh, &rig, &o, tt.u, tt.w, tt.a, 0.1, 0.5), 0);
  }
  for (int i = 0; i < 3; i++) ck_assert_double_eq_tol(Yh[i], Y[i], 1e-9);
  /* a rotating one: the first-order prediction leaves at most O((w dt)^2 |X - a|) with k3 = 0.5 */
  double Z[3] = {320, 30, 200}, Zh[3] = {330, 35, 190};
  for (int n = 0; n < 80; n++) {
    tl_move_point(Z, &tw, 0.1);
    vs_point_obs_t o = {0};
    for (int i = 0; i < 2; i++) vs_project_point(o.x[i], NULL, &rig.cam[i], Z);
    ck_assert_int_eq(vs_point_update(Zh, &rig, &o, tw.u, tw.w, tw.a, 0.1, 0.5), 0);
  }
  double dz[3] = {Zh[0] - Z[0], Zh[1] - Z[1], Zh[2] - Z[2]};
  ck_assert_msg(tl_norm(dz) < 1e-3, "rotating point lag %g mm", tl_norm(dz));
  /* line direction: eq. 21 and eq. 22, rotating line, from a 10 deg wrong start */
  for (int exact = 0; exact < 2; exact++) {
    double Ld[3], Lv[3], Lh[3];
    memcpy(Ld, g.line_d[0], sizeof Ld);
    memcpy(Lv, g.line_v[0], sizeof Lv);
    double rv[3] = {0.1, -0.12, 0.05}, Rr[9];
    he_so3_exp(Rr, rv);
    tl_matvec(Lh, Rr, Lv);
    vs_twist_t lw = {{0, 0, 0}, {0.01, 0.02, -0.01}, {350, 0, 170}};
    double angsum = 0;
    int acnt = 0;
    for (int n = 0; n < 300; n++) {
      tl_move_point(Ld, &lw, 0.1);
      tl_move_dir(Lv, &lw, 0.1);
      vs_line_obs_t lo = {0};
      for (int i = 0; i < 2; i++) vs_project_line(lo.l[i], &rig.cam[i], Ld, Lv);
      if (n >= 150) {
        for (int i = 0; i < 2; i++) {
          double th = 1e-3 * tl_gauss(&r);
          double nx = lo.l[i][0] * cos(th) - lo.l[i][1] * sin(th);
          double ny = lo.l[i][0] * sin(th) + lo.l[i][1] * cos(th);
          lo.l[i][0] = nx;
          lo.l[i][1] = ny;
        }
      }
      ck_assert_int_eq(vs_line_dir_update(Lh, &rig, &lo, Ld, lw.w, 0.1, 0.5, exact), 0);
      if (n == 149) /* noise-free phase: converged */
        ck_assert_msg(acos(fmin(1, tl_dot(Lh, Lv))) < 1e-8, "line (exact=%d) not converged", exact);
      if (n >= 200) {
        double c = acos(fmin(1, tl_dot(Lh, Lv)));
        angsum += c * c;
        acnt++;
      }
    }
    ck_assert_msg(sqrt(angsum / acnt) < 0.02, "line noise rms %g rad", sqrt(angsum / acnt));
  }
}
END_TEST

START_TEST(test_estimate__centre_of_rotation_and_tool_offset) {
  tl_rng_t r;
  tl_seed(&r, 11);
  for (int n = 0; n < 50; n++) {
    double rv[3], Om[9], a[3];
    tl_unit(&r, rv);
    double th = tl_uniform(&r, 0, 3.0);
    for (int i = 0; i < 3; i++) {
      rv[i] *= th;
      a[i] = tl_uniform(&r, -500, 500);
    }
    he_so3_exp(Om, rv);
    int np = 3 + n % 4;
    double PF[21], PW[21];
    for (int k = 0; k < np; k++) {
      for (int i = 0; i < 3; i++) PF[3 * k + i] = tl_uniform(&r, -60, 60);
      tl_matvec(PW + 3 * k, Om, PF + 3 * k);
      for (int i = 0; i < 3; i++) PW[3 * k + i] += a[i];
    }
    double ah[3], Oh[9], rms;
    ck_assert_int_eq(vs_center_estimate(ah, Oh, &rms, PF, PW, np), 0);
    for (int i = 0; i < 3; i++) ck_assert_double_eq_tol(ah[i], a[i], 1e-8);
    for (int i = 0; i < 9; i++) ck_assert_double_eq_tol(Oh[i], Om[i], 1e-10);
    ck_assert(rms < 1e-9);
    double Ld[3] = {a[0] + 10, a[1] - 20, a[2] + 5}, off[3], back[3];
    ck_assert_int_eq(vs_tool_offset(off, ah, Oh, Ld), 0);
    tl_matvec(back, Om, off);
    for (int i = 0; i < 3; i++) ck_assert_double_eq_tol(back[i] + a[i], Ld[i], 1e-8);
  }
  double PF[9] = {0, 0, 0, 1, 1, 1, 2, 2, 2}, a[3], Om[9];
  ck_assert_int_eq(vs_center_estimate(a, Om, NULL, PF, PF, 3), VS_E_DEGENERATE);
  ck_assert_int_eq(vs_center_estimate(a, Om, NULL, PF, PF, 2), VS_E_ARG);
}
END_TEST

/* ---------------------------------------------------------------------------------------- */
/* closed loops with an integrator robot                                                     */

typedef struct {
  vs_geometry_t g; /* the true geometry, moved by the commands */
} robot_t;

static void robot_apply(robot_t *rb, const vs_twist_t *tw, double dt) {
  tl_move_point(rb->g.tool, tw, dt);
  for (int j = 0; j < 2; j++) {
    tl_move_point(rb->g.line_d[j], tw, dt);
    tl_move_dir(rb->g.line_v[j], tw, dt);
  }
}

/* The tool of rb moved by the rigid motion m. */
static void robot_apply_motion(robot_t *rb, const tl_motion_t *m) {
  tl_motion_point(rb->g.tool, m);
  for (int j = 0; j < 2; j++) {
    tl_motion_point(rb->g.line_d[j], m);
    tl_motion_dir(rb->g.line_v[j], m);
  }
}

static void goal_for(vs_geometry_t *g, vs_skill_kind_t k) {
  tl_goal_lab(g);
  if (k == VS_SKILL_ALIGN_POINT) /* L_d elsewhere on L; X must come to P */
    for (int i = 0; i < 3; i++) g->line_d[0][i] = g->target[0][i] - 30 * g->line_v[0][i];
}

/* 3-D distance of the true geometry from the goal set of the skill (mm) */
static double goal_dist(vs_skill_kind_t k, const vs_geometry_t *g, const double hold[3]) {
  switch (k) {
    case VS_SKILL_POSITION: {
      double d[3] = {g->tool[0] - g->target[0][0], g->tool[1] - g->target[0][1], g->tool[2] - g->target[0][2]};
      return tl_norm(d);
    }
    case VS_SKILL_HOLD: {
      double d[3] = {g->tool[0] - hold[0], g->tool[1] - hold[1], g->tool[2] - hold[2]};
      return tl_norm(d);
    }
    default: {
      double m = fmax(tl_line_dist(g->target[0], g->line_d[0], g->line_v[0]),
                      tl_line_dist(g->target[1], g->line_d[0], g->line_v[0]));
      if (k == VS_SKILL_POSE || k == VS_SKILL_GAMMA)
        m = fmax(m, tl_line_dist(g->target[2], g->line_d[1], g->line_v[1]));
      if (k == VS_SKILL_ALIGN_POINT) {
        double d[3] = {g->tool[0] - g->target[0][0], g->tool[1] - g->target[0][1], g->tool[2] - g->target[0][2]};
        m = fmax(m, tl_norm(d));
      }
      return m;
    }
  }
}

/* Runs a loop; returns the final e_norm (or 1e9 after an error code), *d the goal distance. */
static double run_loop(vs_skill_kind_t k, const vs_rig_t *rig_true, const vs_rig_t *rig_cal,
                       robot_t *rb, int steps, double *d, double *e0, double kick_scale) {
  vs_skill_params_t p;
  vs_skill_params_default(&p);
  p.v_max = 200;
  p.w_max = 2;
  int err;
  vs_skill_t *s = vs_skill_create(k, rig_cal, &p, &err);
  ck_assert_ptr_nonnull(s);
  double hold[3];
  memcpy(hold, rb->g.tool, sizeof hold);
  vs_twist_t prev;
  bool have = false;
  double en = 0;
  int rc = 0;
  for (int n = 0; n < steps; n++) {
    vs_obs_t o = {0};
    if (vs_observe(&o, rig_true, &rb->g, k)) {
      rc = -100;
      break;
    }
    vs_skill_out_t out;
    rc = vs_skill_step(&out, NULL, s, &o, have ? &prev : NULL, 0.1);
    if (k == VS_SKILL_HOLD && n == 0) {
      /* disturbance after latching: the hold must bring the tool back */
      double kick[3] = {12, -8, 15};
      for (int i = 0; i < 3; i++) rb->g.tool[i] += kick_scale * kick[i];
    }
    if (rc) break;
    if (n == 0 && e0) *e0 = out.e_norm;
    if (n == 1 && e0 && k == VS_SKILL_HOLD) *e0 = out.e_norm;
    en = out.e_norm;
    for (int i = 0; i < 3; i++) {
      ck_assert(isfinite(out.twist.u[i]) && isfinite(out.twist.w[i]));
    }
    robot_apply(rb, &out.twist, 0.1);
    prev = out.twist;
    have = true;
  }
  vs_skill_destroy(s);
  *d = goal_dist(k, &rb->g, hold);
  return rc ? 1e9 : en;
}

START_TEST(test_skill__closed_loop_exact_calibration_converges) {
  vs_rig_t rig = lab_rig();
  for (int ki = 0; ki < NKINDS; ki++) {
    vs_skill_kind_t k = KINDS[ki];
    tl_rng_t r = tl_seeded(500 + ki);
    for (int n = 0; n < 50; n++) {
      robot_t rb;
      goal_for(&rb.g, k);
      tl_motion_t m;
      double tmax = translation_only(k) ? 100 : 25, rmax = translation_only(k) ? 0 : 0.25;
      tl_motion_random(&m, &r, rb.g.target[0], tmax, rmax);
      tl_motion_point(rb.g.tool, &m);
      for (int j = 0; j < 2; j++) {
        tl_motion_point(rb.g.line_d[j], &m);
        tl_motion_dir(rb.g.line_v[j], &m);
      }
      double d;
      double en = run_loop(k, &rig, &rig, &rb, 350, &d, NULL, 1.0);
      ck_assert_msg(en < 1e-9 && d < 1e-5, "%s start %d: e %g, distance %g mm", KNAME[ki], n, en, d);
    }
  }
}
END_TEST

/* Gamma near the goal (seed: a random offset of 2 mm, 0.01 rad: the linear regime), exact
 * calibration, run for steps cycles of dt with params p: e0 the error rows at the start, en after. */
static void gamma_near_goal(double e0[VS_MAX_ROWS], double en[VS_MAX_ROWS],
                            const vs_skill_params_t *p, uint64_t seed, int steps, double dt) {
  vs_rig_t rig;
  tl_rig_lab(&rig);
  tl_rng_t r;
  tl_seed(&r, seed);
  robot_t rb;
  goal_for(&rb.g, VS_SKILL_GAMMA);
  tl_motion_t m;
  tl_motion_random(&m, &r, rb.g.target[0], 2, 0.01);
  tl_motion_point(rb.g.tool, &m);
  for (int j = 0; j < 2; j++) {
    tl_motion_point(rb.g.line_d[j], &m);
    tl_motion_dir(rb.g.line_v[j], &m);
  }
  int err;
  vs_skill_t *sk = vs_skill_create(VS_SKILL_GAMMA, &rig, p, &err);
  ck_assert_ptr_nonnull(sk);
  vs_twist_t prev;
  for (int n = 0; n <= steps; n++) {
    vs_obs_t o = {0};
    ck_assert_int_eq(vs_observe(&o, &rig, &rb.g, VS_SKILL_GAMMA), 0);
    vs_skill_out_t out;
    ck_assert_int_eq(vs_skill_step(&out, NULL, sk, &o, n ? &prev : NULL, dt), 0);
    memcpy(n ? en : e0, out.e, sizeof out.e);
    if (n == steps) break;
    robot_apply(&rb, &out.twist, dt);
    prev = out.twist;
  }
  vs_skill_destroy(sk);
}

/* What gamma adds to pose (eq. 23): rows 3-4 (the alignment rows, 0-based 2-3) regulated at
 * k1_align, the other rows at k1. With an exact calibration J(C) = J(C*) is square and
 * invertible, so near the goal each row decays on its own: e_j <- (1 - dt k_j) e_j per cycle.
 * Checked for k1_align faster, slower and unset (0 = k1) against k1 = 1: a gamma that ignored
 * k1_align would leave rows 2-3 at (1 - dt k1)^n. */
START_TEST(test_skill__gamma_alignment_rows_decay_at_k1_align) {
  const double dt = 0.1, k1 = 1.0, k1_align[] = {3.0, 0.4, 0.0};
  const int steps = 5;
  for (int c = 0; c < 3; c++) {
    vs_skill_params_t p;
    vs_skill_params_default(&p);
    p.k1 = k1;
    p.k1_align = k1_align[c];
    p.v_max = 200;
    p.w_max = 2;
    double e0[VS_MAX_ROWS] = {0}, en[VS_MAX_ROWS] = {0};
    gamma_near_goal(e0, en, &p, 1300 + c, steps, dt);
    for (int j = 0; j < 6; j++) {
      double kj = (j == 2 || j == 3) && k1_align[c] > 0 ? k1_align[c] : k1;
      double want = pow(1 - dt * kj, steps), got = en[j] / e0[j];
      ck_assert_msg(fabs(e0[j]) > 1e-5, "k1_align %g: row %d starts at %g (too near the goal)",
                    k1_align[c], j, e0[j]);
      ck_assert_msg(fabs(got - want) < 0.005, "k1_align %g: row %d decayed to %.4f of its start, "
                    "not (1 - dt k)^%d = %.4f", k1_align[c], j, got, steps, want);
    }
  }
}
END_TEST

/* The integral (k2) and derivative (kd) terms of q = -J^+ (k1 e + k2 z + kd de/dt). With an
 * exact calibration and a square, invertible J near the goal (gamma with k1_align unset = pose,
 * 6 rows, 6 DOF), each row follows the scalar recurrence of the law on an integrator robot:
 *   z_{n+1} = z_n + dt e_n,  d_n = (e_n - e_{n-1}) / dt (0 in the first cycle),
 *   e_{n+1} = e_n - dt (k1 e_n + k2 z_{n+1} + kd d_n).
 * Checked over 8 cycles for kd alone, k2 alone and both: a law that ignored either term would
 * follow the recurrence without it, which differs by more than the tolerance (asserted too). */
static double gain_recurrence(double k1, double k2, double kd, double dt, int steps)
{
  double e = 1, eprev = 1, z = 0;
  for (int n = 0; n < steps; n++) {
    z += dt * e;
    double d = n ? (e - eprev) / dt : 0;
    eprev = e;
    e -= dt * (k1 * e + k2 * z + kd * d);
  }
  return e;
}

START_TEST(test_skill__integral_and_derivative_terms_follow_the_law) {
  const double dt = 0.1, k1 = 1.0;
  const double gains[][2] = {{0.0, 0.3}, {0.8, 0.0}, {0.8, 0.3}};   /* (k2, kd) */
  const int steps = 8;
  for (int c = 0; c < 3; c++) {
    double k2 = gains[c][0], kd = gains[c][1];
    double want = gain_recurrence(k1, k2, kd, dt, steps);
    double without = gain_recurrence(k1, kd > 0 ? k2 : 0, kd > 0 ? 0 : kd, dt, steps);
    ck_assert_msg(fabs(want - without) > 0.02, "k2 %g kd %g: the term is not visible in %d "
                  "cycles (%.4f vs %.4f)", k2, kd, steps, want, without);
    vs_skill_params_t p;
    vs_skill_params_default(&p);
    p.k1 = k1;
    p.k2 = k2;
    p.kd = kd;
    p.v_max = 200;
    p.w_max = 2;
    double e0[VS_MAX_ROWS] = {0}, en[VS_MAX_ROWS] = {0};
    gamma_near_goal(e0, en, &p, 1400 + c, steps, dt);
    for (int j = 0; j < 6; j++) {
      double got = en[j] / e0[j];
      ck_assert_msg(fabs(e0[j]) > 1e-5, "row %d starts at %g (too near the goal)", j, e0[j]);
      ck_assert_msg(fabs(got - want) < 0.005, "k2 %g kd %g: row %d at %.4f of its start after %d "
                    "cycles, not the law's %.4f (without the term: %.4f)", k2, kd, j, got, steps,
                    want, without);
    }
  }
}
END_TEST

/* A trajectory: the target moves at a constant speed v (a ramped setpoint of 5.2). The law on
 * an integrator robot is a type-1 loop with k2 = 0: the tool trails the target by the steady
 * lag |v| / k1 (the discrete loop has the same: x = x - dt k1 x - dt v gives x = -v / k1). With
 * k2 > 0 it is a type-2 loop, which has no steady lag for a constant J; here J changes along
 * the 300 mm path, z has to follow J v / k2, and what is left is e = d(J v)/dt / k2: a lag that
 * falls as 1 / k2. Here |v| = 10 mm/s along (2, 1, 0) for 30 s, k1 = 1: without the integrator
 * 10 mm (asserted within 5 %); with k2 = 0.3 below 15 % of that, and with k2 = 1 below half of
 * the k2 = 0.3 lag (the transient, roots of z^2 - (2 - k1 dt - k2 dt^2) z + 1 - k1 dt = 0 of
 * modulus 0.95, is gone by then); then the target stops and the tool comes within 0.5 mm of it
 * in 20 s every time. */
/* One cycle of a position skill on the integrator robot: observe, step (feed-forward of *prev
 * after the first cycle n = 0), move the tool by the twist; *prev = the twist. */
static void position_cycle(robot_t *rb, vs_skill_t *sk, const vs_rig_t *rig, vs_twist_t *prev,
                           int n, double dt) {
  vs_obs_t o = {0};
  ck_assert_int_eq(vs_observe(&o, rig, &rb->g, VS_SKILL_POSITION), 0);
  vs_skill_out_t out;
  ck_assert_int_eq(vs_skill_step(&out, NULL, sk, &o, n ? prev : NULL, dt), 0);
  robot_apply(rb, &out.twist, dt);
  *prev = out.twist;
}

static double ramp_lag(double k2, double *final_mm)
{
  vs_rig_t rig;
  tl_rig_lab(&rig);
  robot_t rb;
  goal_for(&rb.g, VS_SKILL_POSITION);
  const double dt = 0.1, vel[3] = {10 / sqrt(1.25), 5 / sqrt(1.25), 0};
  vs_skill_params_t p;
  vs_skill_params_default(&p);
  p.k1 = 1.0;
  p.k2 = k2;
  int err;
  vs_skill_t *sk = vs_skill_create(VS_SKILL_POSITION, &rig, &p, &err);
  ck_assert_ptr_nonnull(sk);
  vs_twist_t prev;
  double lag = 0;
  for (int n = 0; n < 500; n++) {
    position_cycle(&rb, sk, &rig, &prev, n, dt);
    if (n < 300)
      for (int i = 0; i < 3; i++) rb.g.target[0][i] += vel[i] * dt;
    double d[3];
    for (int i = 0; i < 3; i++) d[i] = rb.g.tool[i] - rb.g.target[0][i];
    if (n == 299) lag = tl_norm(d);
    *final_mm = tl_norm(d);
  }
  vs_skill_destroy(sk);
  return lag;
}

START_TEST(test_skill__ramp_lag_with_and_without_the_integrator) {
  double fin0, fin3, fin10;
  double lag0 = ramp_lag(0.0, &fin0), lag3 = ramp_lag(0.3, &fin3), lag10 = ramp_lag(1.0, &fin10);
  const double expect0 = 10.0 / 1.0;                            /* |v| / k1 */
  fprintf(stderr, "ramp lag at 10 mm/s: k2 0: %.3f mm, k2 0.3: %.3f mm, k2 1: %.3f mm\n", lag0,
          lag3, lag10);
  ck_assert_msg(fabs(lag0 - expect0) < 0.05 * expect0, "k2 = 0: lag %.3f mm, not v / k1 = %.3f",
                lag0, expect0);
  ck_assert_msg(lag3 < 0.15 * expect0, "k2 = 0.3: lag %.3f mm after 30 s of the ramp", lag3);
  ck_assert_msg(lag10 < 0.5 * lag3, "k2 = 1: lag %.3f mm, k2 = 0.3: %.3f mm", lag10, lag3);
  ck_assert_msg(fin0 < 0.5 && fin3 < 0.5 && fin10 < 0.5, "final errors %.3f, %.3f, %.3f mm",
                fin0, fin3, fin10);
}
END_TEST

/* Partial observations (lost[]): a point seen by one camera is corrected only across that
 * camera's ray; a skill with a camera's rows missing moves only in the directions the observed
 * rows see, at lost_gain, and says which rows it used; nothing observed is VS_E_UNOBSERVED, as
 * is a start without both images. */
START_TEST(test_skill__partial_observations) {
  vs_rig_t rig;
  tl_rig_lab(&rig);
  /* one camera: the correction is perpendicular to camera 1's ray */
  double X[3] = {350, 20, 170}, Xh[3] = {356, 12, 176};
  vs_point_obs_t o = {0};
  for (int i = 0; i < 2; i++) vs_project_point(o.x[i], NULL, &rig.cam[i], X);
  o.lost[0] = 1;
  o.x[0][0] = NAN;                                     /* ignored: lost */
  double before[3] = {Xh[0], Xh[1], Xh[2]};
  ck_assert_int_eq(vs_point_update(Xh, &rig, &o, NULL, NULL, NULL, 0.1, 1.0), 0);
  double ray[3] = {X[0] - rig.cam[1].c[0], X[1] - rig.cam[1].c[1], X[2] - rig.cam[1].c[2]};
  double dx[3] = {Xh[0] - before[0], Xh[1] - before[1], Xh[2] - before[2]};
  ck_assert_double_lt(fabs(tl_dot(dx, ray)) / (tl_norm(dx) * tl_norm(ray)), 1e-6);
  double p1[2];
  vs_project_point(p1, NULL, &rig.cam[1], Xh);           /* now on camera 1's ray: exact image */
  ck_assert_double_lt(hypot(p1[0] - o.x[1][0], p1[1] - o.x[1][1]), 1e-12);
  o.lost[1] = 1;                                         /* nothing: the prediction only */
  double Y[3] = {Xh[0], Xh[1], Xh[2]};
  double u[3] = {10, 0, 0};
  ck_assert_int_eq(vs_point_update(Y, &rig, &o, u, NULL, NULL, 0.1, 1.0), 0);
  ck_assert_double_eq_tol(Y[0], Xh[0] + 1.0, 1e-12);
  ck_assert_int_eq(vs_point_triangulate(Y, NULL, &rig, &o), VS_E_UNOBSERVED);

  /* the position skill with the tool lost in camera 0 after the start */
  vs_skill_params_t p;
  vs_skill_params_default(&p);
  p.v_max = 1e4;
  vs_skill_t *s = vs_skill_create(VS_SKILL_POSITION, &rig, &p, NULL);
  ck_assert_ptr_nonnull(s);
  vs_geometry_t g = {0};
  double P[3] = {350, 45, 144}, S[3] = {360, 60, 170};
  memcpy(g.target[0], P, sizeof P);
  memcpy(g.tool, S, sizeof S);
  vs_obs_t ob = {0};
  ck_assert_int_eq(vs_observe(&ob, &rig, &g, VS_SKILL_POSITION), 0);
  ob.tool.lost[0] = 1;
  vs_skill_out_t out;
  ck_assert_int_eq(vs_skill_step(&out, NULL, s, &ob, NULL, 0.1), VS_E_UNOBSERVED);  /* start */
  ob.tool.lost[0] = 0;
  ck_assert_int_eq(vs_skill_step(&out, NULL, s, &ob, NULL, 0.1), 0);
  ck_assert_uint_eq(out.rows_valid, 0xf);
  ob.tool.lost[0] = 1;
  double J[VS_MAX_ROWS * 6];
  ck_assert_int_eq(vs_skill_step(&out, J, s, &ob, NULL, 0.1), 0);
  ck_assert_uint_eq(out.rows_valid, 0xc);                /* camera 1's rows only */
  ck_assert_double_eq(out.e[0], 0);
  ck_assert_double_eq(out.e[1], 0);
  ck_assert_double_eq_tol(out.e_norm, hypot(out.e[2], out.e[3]), 1e-15);
  /* J_valid u = -k1 lost_gain e_valid, and u has no component along camera 1's ray */
  for (int r = 2; r < 4; r++) {
    double Ju = J[r * 6] * out.twist.u[0] + J[r * 6 + 1] * out.twist.u[1] +
                J[r * 6 + 2] * out.twist.u[2];
    ck_assert_double_eq_tol(Ju, -p.k1 * p.lost_gain * out.e[r], 1e-12);
  }
  double ray1[3] = {S[0] - rig.cam[1].c[0], S[1] - rig.cam[1].c[1], S[2] - rig.cam[1].c[2]};
  ck_assert_double_lt(fabs(tl_dot(out.twist.u, ray1)) / (tl_norm(out.twist.u) * tl_norm(ray1)), 1e-3);
  ob.target[0].lost[1] = 1;                              /* no camera has both: no row */
  ck_assert_int_eq(vs_skill_step(&out, NULL, s, &ob, NULL, 0.1), VS_E_UNOBSERVED);
  ck_assert_uint_eq(out.rows_valid, 0);
  ck_assert_double_eq(tl_norm(out.twist.u), 0);
  vs_skill_destroy(s);

  /* the pose skill with line L lost in camera 1: the rows of camera 0 (0, 2, 4... minus M's) */
  vs_geometry_t pg;
  tl_goal_lab(&pg);
  vs_skill_t *ps = vs_skill_create(VS_SKILL_POSE, &rig, &p, NULL);
  ck_assert_ptr_nonnull(ps);
  vs_obs_t po = {0};
  ck_assert_int_eq(vs_observe(&po, &rig, &pg, VS_SKILL_POSE), 0);
  ck_assert_int_eq(vs_skill_step(&out, NULL, ps, &po, NULL, 0.1), 0);
  po.line[0].lost[1] = 1;
  ck_assert_int_eq(vs_skill_step(&out, NULL, ps, &po, NULL, 0.1), 0);
  ck_assert_uint_eq(out.rows_valid, 0x3f & ~((1u << 1) | (1u << 3)));
  vs_skill_destroy(ps);
}
END_TEST

/* The error of TRUE camera 1 in case n of the calibration-error test (the calibration stays
 * nominal): cases 0-59 small errors in any direction (up to 0.6 rad, 60 mm: mostly the stable
 * side of the map); 60-99 camera 1 rolled 1.6-3.1 rad about its optical axis (the points stay
 * in view, the image motion turns against the calibration's); 100-139 turned 0.6-2.5 rad;
 * 140-179 moved 100-400 mm: the unstable side. */
static void calerr_error(double rot[3], double sh[3], tl_rng_t *r, int n, const vs_rig_t *rig) {
  tl_unit(r, rot);
  tl_unit(r, sh);
  double ang = tl_uniform(r, 0, 0.6), dist = tl_uniform(r, 0, 60);
  if (n >= 100 && n < 140) ang = tl_uniform(r, 0.6, 2.5);
  if (n >= 140) dist = tl_uniform(r, 100, 400);
  for (int i = 0; i < 3; i++) {
    rot[i] *= ang;
    sh[i] *= dist;
  }
  if (n >= 60 && n < 100) {
    double roll = tl_uniform(r, 1.6, 3.1);
    for (int i = 0; i < 3; i++) rot[i] = 0.1 * rot[i] / 0.6 + roll * rig->cam[1].R[6 + i];
  }
}

START_TEST(test_skill__closed_loop_calibration_error_follows_stability_analysis) {
  vs_rig_t rig = lab_rig();
  for (int ki = 0; ki < NKINDS; ki++) {
    vs_skill_kind_t k = KINDS[ki];
    tl_rng_t r = tl_seeded(900 + ki);
    int nstable = 0, nunstable = 0, ndiverged = 0;
    for (int n = 0; n < 180; n++) {
      double rot[3], sh[3];
      calerr_error(rot, sh, &r, n, &rig);
      vs_rig_t tru;
      tl_rig_perturb(&tru, &rig, 1, rot, sh);
      vs_geometry_t goal;
      goal_for(&goal, k);
      if (k == VS_SKILL_HOLD) memcpy(goal.target[0], goal.tool, sizeof goal.tool);
      double re[6], im[6];
      int ne;
      if (vs_stability_eigs(re, im, &ne, k, &tru, &rig, &goal, 0)) {
        continue;
      }
      /* discrete loop e+ = (I - dt k1 M) e: multipliers 1 - 0.1 lambda */
      double rho = 0;
      for (int i = 0; i < ne; i++) {
        if (fabs(re[i]) < 1e-9 && fabs(im[i]) < 1e-9 && !translation_only(k) && k != VS_SKILL_POSE &&
            k != VS_SKILL_GAMMA)
          continue; /* the free directions of the under-determined skills */
        double mr = hypot(1 - 0.1 * re[i], 0.1 * im[i]);
        if (mr > rho) rho = mr;
      }
      robot_t rb;
      rb.g = goal;
      tl_motion_t m;
      tl_motion_random(&m, &r, goal.target[0], 3, translation_only(k) ? 0 : 0.02);
      tl_motion_point(rb.g.tool, &m);
      for (int j = 0; j < 2; j++) {
        tl_motion_point(rb.g.line_d[j], &m);
        tl_motion_dir(rb.g.line_v[j], &m);
      }
      double d, e0 = 0;
      if (rho < 0.97) {
        double en = run_loop(k, &tru, &rig, &rb, 600, &d, &e0, 0.15);
        ck_assert_msg(en < 1e-9 && d < 1e-4, "%s: stable (rho %.4f) but e %g d %g", KNAME[ki], rho, en, d);
        nstable++;
      } else if (rho > 1.03) {
        double en = run_loop(k, &tru, &rig, &rb, 600, &d, &e0, 0.15);
        /* never converges; the large errors (cases 60 on) grow from where they started */
        ck_assert_msg(en > 1e-6, "%s: unstable (rho %.4f, case %d) but e %g -> %g", KNAME[ki],
                      rho, n, e0, en);
        ck_assert_msg(n < 60 || en > e0, "%s: unstable (rho %.4f, case %d) but e %g -> %g",
                      KNAME[ki], rho, n, e0, en);
        nunstable++;
        if (n >= 60) ndiverged++;
      }
    }
    fprintf(stderr, "calerr %s: %d stable, %d unstable (%d of them large errors that grew)\n",
            KNAME[ki], nstable, nunstable, ndiverged);
    ck_assert_msg(nstable >= 15, "%s: only %d stable cases", KNAME[ki], nstable);
    ck_assert_msg(nunstable >= 3, "%s: only %d unstable cases", KNAME[ki], nunstable);
    ck_assert_msg(ndiverged >= 3, "%s: only %d large unstable cases that grew",
                  KNAME[ki], ndiverged);
  }
}
END_TEST

/* ---------------------------------------------------------------------------------------- */
/* singular and invalid input                                                                */

static void check_zero(const vs_skill_out_t *o) {
  for (int i = 0; i < 3; i++) {
    ck_assert(o->twist.u[i] == 0 && o->twist.w[i] == 0);
    ck_assert(isfinite(o->twist.a[i]));
  }
  for (int j = 0; j < VS_MAX_ROWS; j++) ck_assert(isfinite(o->e[j]));
  ck_assert(isfinite(o->e_norm) && isfinite(o->cond) && isfinite(o->sigma_min));
}

START_TEST(test_singular__codes_and_zero_twist) {
  vs_rig_t rig;
  tl_rig_lab(&rig);
  vs_skill_params_t p;
  vs_skill_params_default(&p);
  vs_skill_out_t out;
  vs_obs_t o = {0};
  vs_geometry_t g;
  /* position: target on the baseline (between the cameras, in front of both) */
  tl_goal_lab(&g);
  double bl[3] = {1000, 10, 200};
  memcpy(g.target[0], bl, sizeof bl);
  ck_assert_int_eq(vs_observe(&o, &rig, &g, VS_SKILL_POSITION), 0);
  vs_skill_t *s = vs_skill_create(VS_SKILL_POSITION, &rig, &p, NULL);
  ck_assert_int_eq(vs_skill_step(&out, NULL, s, &o, NULL, 0.1), VS_E_BASELINE);
  ck_assert(out.diag & VS_DIAG_BASELINE);
  check_zero(&out);
  /* tool point on the baseline: same */
  tl_goal_lab(&g);
  memcpy(g.tool, bl, sizeof bl);
  vs_observe(&o, &rig, &g, VS_SKILL_POSITION);
  vs_skill_reset(s);
  ck_assert_int_eq(vs_skill_step(&out, NULL, s, &o, NULL, 0.1), VS_E_BASELINE);
  check_zero(&out);
  /* near the baseline: a warning flag, whatever the status */
  tl_goal_lab(&g);
  double nbl[3] = {999.5, 3, 200};
  memcpy(g.tool, nbl, sizeof nbl);
  vs_observe(&o, &rig, &g, VS_SKILL_POSITION);
  vs_skill_reset(s);
  int rcn = vs_skill_step(&out, NULL, s, &o, NULL, 0.1);
  ck_assert(out.diag & VS_DIAG_BASELINE);
  if (rcn) check_zero(&out);
  /* far from it: no warning */
  tl_goal_lab(&g);
  vs_observe(&o, &rig, &g, VS_SKILL_POSITION);
  vs_skill_reset(s);
  ck_assert_int_eq(vs_skill_step(&out, NULL, s, &o, NULL, 0.1), 0);
  ck_assert_uint_eq(out.diag, 0);
  /* NaN input */
  tl_goal_lab(&g);
  vs_observe(&o, &rig, &g, VS_SKILL_POSITION);
  o.tool.x[1][0] = NAN;
  ck_assert_int_eq(vs_skill_step(&out, NULL, s, &o, NULL, 0.1), VS_E_NONFINITE);
  ck_assert(out.diag & VS_DIAG_NONFINITE);
  check_zero(&out);
  o.tool.x[1][0] = INFINITY;
  ck_assert_int_eq(vs_skill_step(&out, NULL, s, &o, NULL, 0.1), VS_E_NONFINITE);
  check_zero(&out);
  ck_assert_int_eq(vs_skill_step(&out, NULL, s, &o, NULL, -1), VS_E_ARG);
  check_zero(&out);
  vs_skill_destroy(s);

  /* pose: line L in the epipolar plane (direction along the baseline through L_d) */
  s = vs_skill_create(VS_SKILL_POSE, &rig, &p, NULL);
  tl_goal_lab(&g);
  double base[3] = {0, 1, 0};
  memcpy(g.line_v[0], base, sizeof base);
  ck_assert_int_eq(vs_observe(&o, &rig, &g, VS_SKILL_POSE), 0);
  ck_assert_int_eq(vs_skill_step(&out, NULL, s, &o, NULL, 0.1), VS_E_EPIPOLAR);
  ck_assert(out.diag & VS_DIAG_EPIPOLAR);
  check_zero(&out);
  /* pose: L 0.005 rad out of its epipolar plane: a warning (and a large cond(J)) */
  tl_goal_lab(&g);
  {
    double c0[3], n[3], d[3], b[3] = {0, 250, 0};
    for (int i = 0; i < 3; i++) {
      c0[i] = rig.cam[0].c[i];
      d[i] = g.line_d[0][i] - c0[i];
    }
    tl_cross(n, b, d);
    double nn = tl_norm(n), v[3];
    tl_cross(v, n, b); /* in the plane, perpendicular to the baseline */
    double nv = tl_norm(v);
    for (int i = 0; i < 3; i++) g.line_v[0][i] = v[i] / nv + 0.005 * n[i] / nn;
    double l = tl_norm(g.line_v[0]);
    for (int i = 0; i < 3; i++) g.line_v[0][i] /= l;
  }
  vs_observe(&o, &rig, &g, VS_SKILL_POSE);
  vs_skill_reset(s);
  rcn = vs_skill_step(&out, NULL, s, &o, NULL, 0.1);
  ck_assert(out.diag & VS_DIAG_EPIPOLAR);
  ck_assert(out.cond > 100);
  if (rcn) check_zero(&out);
  /* pose: inconsistent sign of M's observations */
  tl_goal_lab(&g);
  vs_observe(&o, &rig, &g, VS_SKILL_POSE);
  for (int j = 0; j < 3; j++) o.line[1].l[0][j] = -o.line[1].l[0][j];
  vs_skill_reset(s);
  ck_assert_int_eq(vs_skill_step(&out, NULL, s, &o, NULL, 0.1), VS_E_SIGN);
  ck_assert(out.diag & VS_DIAG_SIGN);
  check_zero(&out);
  /* pose: L parallel to M makes beta's J singular (T on M and S on L rows dependent) */
  tl_goal_lab(&g);
  memcpy(g.line_v[1], g.line_v[0], sizeof g.line_v[0]);
  vs_observe(&o, &rig, &g, VS_SKILL_POSE);
  vs_skill_reset(s);
  int rc = vs_skill_step(&out, NULL, s, &o, NULL, 0.1);
  ck_assert_int_eq(rc, VS_E_SINGULAR);
  ck_assert(out.diag & VS_DIAG_SINGULAR);
  ck_assert(out.cond > p.cond_max);
  check_zero(&out);
  vs_skill_destroy(s);
  /* bad params */
  p.k1 = 0;
  int err = 0;
  ck_assert_ptr_null(vs_skill_create(VS_SKILL_POSE, &rig, &p, &err));
  ck_assert_int_eq(err, VS_E_ARG);
  vs_skill_destroy(NULL);
}
END_TEST

START_TEST(test_singular__clamp_and_anti_windup) {
  vs_rig_t rig;
  tl_rig_lab(&rig);
  vs_skill_params_t p;
  vs_skill_params_default(&p);
  p.v_max = 5;
  p.k2 = 0.5;
  vs_skill_t *s = vs_skill_create(VS_SKILL_POSITION, &rig, &p, NULL);
  vs_geometry_t g;
  tl_goal_lab(&g);
  g.tool[1] += 80;
  vs_obs_t o = {0};
  vs_observe(&o, &rig, &g, VS_SKILL_POSITION);
  vs_skill_out_t out;
  for (int n = 0; n < 20; n++) {
    ck_assert_int_eq(vs_skill_step(&out, NULL, s, &o, NULL, 0.1), 0);
    ck_assert(tl_norm(out.twist.u) <= 5 + 1e-9);
    ck_assert(out.diag & VS_DIAG_SATURATED);
    for (int j = 0; j < 4; j++) ck_assert(out.z[j] == 0); /* no wind-up while saturated */
  }
  /* small error: not saturated, the integrator runs, reset clears it */
  tl_goal_lab(&g);
  g.tool[1] += 0.5;
  vs_observe(&o, &rig, &g, VS_SKILL_POSITION);
  ck_assert_int_eq(vs_skill_step(&out, NULL, s, &o, NULL, 0.1), 0);
  ck_assert(!(out.diag & VS_DIAG_SATURATED));
  ck_assert(fabs(out.z[2]) > 0);
  vs_skill_reset_integrator(s);
  ck_assert_int_eq(vs_skill_step(&out, NULL, s, &o, NULL, 0.1), 0);
  ck_assert_double_eq_tol(out.z[2], out.e[2] * 0.1, 1e-15);
  double dx[3], dr[3];
  ck_assert_int_eq(vs_twist_offset(dx, dr, &out.twist, 0.3), 0);
  for (int i = 0; i < 3; i++) ck_assert_double_eq_tol(dx[i], out.twist.u[i] * 0.3, 1e-15);
  ck_assert_int_eq(vs_twist_offset(dx, dr, &out.twist, 0), VS_E_ARG);
  vs_skill_destroy(s);
}
END_TEST

/* ---------------------------------------------------------------------------------------- */
/* Appendix B                                                                                */

static void station_case(bool intersecting, uint64_t seed) {
  vs_rig_t rig;
  tl_rig_lab(&rig);
  tl_rng_t r;
  tl_seed(&r, seed);
  int total = 0;
  for (int n = 0; n < 40; n++) {
    vs_geometry_t g;
    tl_goal_lab(&g);
    if (!intersecting) /* M offset from L by 15 mm along their common normal */
      for (int i = 0; i < 3; i++) {
        double c[3];
        tl_cross(c, g.line_v[0], g.line_v[1]);
        double nc = tl_norm(c);
        g.line_d[1][i] += 15 * c[i] / nc;
        g.target[2][i] += 15 * c[i] / nc;
      }
    /* displace the tool */
    tl_motion_t m;
    tl_motion_random(&m, &r, g.target[0], 80, 0.8);
    for (int j = 0; j < 2; j++) {
      tl_motion_point(g.line_d[j], &m);
      tl_motion_dir(g.line_v[j], &m);
    }
    vs_station_t st[VS_STATION_MAX];
    int ns = 0;
    ck_assert_int_eq(vs_station_solve(st, &ns, g.target[0], g.target[1], g.target[2], g.line_d[0],
                                      g.line_v[0], g.line_d[1], g.line_v[1]), 0);
    ck_assert_msg(ns >= 2 && ns <= 4, "%d candidates", ns);
    total += ns;
    for (int c = 0; c < ns; c++) {
      vs_geometry_t h = g;
      for (int j = 0; j < 2; j++)
        vs_station_apply(h.line_d[j], h.line_v[j], &st[c], g.line_d[0], g.line_d[j], g.line_v[j]);
      ck_assert(st[c].residual < 1e-6);
      double dmax = fmax(fmax(tl_line_dist(h.target[0], h.line_d[0], h.line_v[0]),
                              tl_line_dist(h.target[1], h.line_d[0], h.line_v[0])),
                         tl_line_dist(h.target[2], h.line_d[1], h.line_v[1]));
      ck_assert_msg(dmax < 1e-6, "candidate %d leaves %g mm", c, dmax);
      /* and the image error beta is zero there (where the images are defined) */
      double e[VS_MAX_ROWS];
      memcpy(h.a, h.line_d[0], sizeof h.a);
      if (vs_skill_error(e, NULL, NULL, VS_SKILL_POSE, &rig, &h, 0) == 0)
        for (int j = 0; j < 6; j++) ck_assert_double_eq_tol(e[j], 0, 1e-9);
    }
  }
  ck_assert(total >= 80);
}

START_TEST(test_station__intersecting_lines_candidates_zero_error) { station_case(true, 21); }
END_TEST

START_TEST(test_station__non_intersecting_lines_candidates_zero_error) { station_case(false, 22); }
END_TEST

START_TEST(test_station__degenerate_input) {
  double P[3] = {0, 0, 0}, S[3] = {1, 1, 1}, T[3] = {2, 2, 2}, Ld[3] = {0, 0, 0}, Lv[3] = {1, 0, 0},
         Md[3] = {0, 0, 0}, Mv[3] = {0, 1, 0};
  vs_station_t st[VS_STATION_MAX];
  int n;
  ck_assert_int_eq(vs_station_solve(st, &n, P, S, T, Ld, Lv, Md, Mv), VS_E_DEGENERATE);
  ck_assert_int_eq(n, 0);
  double T2[3] = {0, 5, 0};
  ck_assert_int_eq(vs_station_solve(st, &n, P, S, T2, Ld, Lv, Md, Lv), VS_E_DEGENERATE);
}
END_TEST

/* ---------------------------------------------------------------------------------------- */
/* 2-D stability map vs eq. 27-30                                                            */

START_TEST(test_stability__map_boundary_matches_eq27_30) {
  /* the edge of the stable region of the 2-D map, and every sign change of det M, lie within
   * one grid step of the analytic curves (eq. 27-30, 29 corrected; 31-32 for the trace) */
  const double dths[] = {0.3, -0.3, 0.15, -0.1};
  for (int i = 0; i < 4; i++) {
    stab2d_result_t res;
    ck_assert_int_eq(stab2d_check(&res, dths[i], 0.02), 0);
    ck_assert_msg(res.n_stab_edges > 100, "dth %g: only %d edge cells", dths[i], res.n_stab_edges);
    ck_assert_msg(res.max_dist_stab <= res.step, "dth %g: edge %g from the curves (step %g)",
                  dths[i], res.max_dist_stab, res.step);
    ck_assert_msg(res.max_dist <= res.step, "dth %g: det M = 0 %g from eq. 27-30 (step %g)",
                  dths[i], res.max_dist, res.step);
    if (dths[i] > 0) ck_assert(res.n_boundary > 100);
  }
}
END_TEST

/* The 2-D projection of 4.1 written out here, independently of libvs: camera i at
 * (-+l/2, 0), optical axis (sin th, cos th), image axis (cos th, -sin th), u = x'/z'. */
static void proj2d(double u[2], const vs_cam2d_t *c, double x, double z) {
  const double cx[2] = {-c->l / 2, c->l / 2}, th[2] = {c->th1, c->th2};
  for (int i = 0; i < 2; i++) {
    double dx = x - cx[i], dz = z;
    u[i] = (cos(th[i]) * dx - sin(th[i]) * dz) / (sin(th[i]) * dx + cos(th[i]) * dz);
  }
}
static void jac2d(double J[4], const vs_cam2d_t *c, double x, double z) {
  const double h = 1e-6;
  double a[2], b[2];
  proj2d(a, c, x + h, z), proj2d(b, c, x - h, z);
  J[0] = (a[0] - b[0]) / (2 * h), J[2] = (a[1] - b[1]) / (2 * h);
  proj2d(a, c, x, z + h), proj2d(b, c, x, z - h);
  J[1] = (a[0] - b[0]) / (2 * h), J[3] = (a[1] - b[1]) / (2 * h);
}

START_TEST(test_stability__map_sign_matches_an_independent_closed_loop) {
  /* M = -J(P, true) J^-1(P^, calibrated) (eq. 26) rebuilt here by finite differences, P^ the
   * point the calibrated cameras triangulate from the true images; libvs's M and its
   * stable flag (both eigenvalues in the left half plane) must agree with it at every grid
   * point, and for dth > 0 the grid must hold both stable and unstable points: a map with its
   * sides swapped fails (for dth < 0 the unstable region lies at z < 0.15, off the grid).
   * Exact calibration (dth = 0): every point stable, M = -I. */
  const double dths[] = {0.0, 0.3, -0.3, 0.15};
  for (int i = 0; i < 4; i++) {
    vs_cam2d_t tc, cc;
    stab2d_setup(&tc, &cc, dths[i]);
    int n_stable = 0, n_unstable = 0;
    for (double x = -2.75; x <= 2.75; x += 0.25)
      for (double z = 0.25; z <= 5.5; z += 0.25) {
        double M[4];
        int s = vs_stability_2d(M, &tc, &cc, x, z);
        if (s < 0) continue;
        double u[2], ph[2];
        proj2d(u, &tc, x, z);
        /* P^: the calibrated cameras (parallel, th = 0) triangulate the true images */
        ck_assert(cc.th1 == 0 && cc.th2 == 0);
        if (fabs(u[0] - u[1]) < 1e-9) continue;
        ph[1] = cc.l / (u[0] - u[1]);
        ph[0] = -cc.l / 2 + u[0] * ph[1];
        double Jt[4], Jc[4], Ji[4], Mf[4];
        jac2d(Jt, &tc, x, z);
        jac2d(Jc, &cc, ph[0], ph[1]);
        double dc = Jc[0] * Jc[3] - Jc[1] * Jc[2];
        Ji[0] = Jc[3] / dc, Ji[1] = -Jc[1] / dc, Ji[2] = -Jc[2] / dc, Ji[3] = Jc[0] / dc;
        for (int r = 0; r < 2; r++)
          for (int k = 0; k < 2; k++)
            Mf[2 * r + k] = -(Jt[2 * r] * Ji[k] + Jt[2 * r + 1] * Ji[2 + k]);
        double scale = 1 + fabs(Mf[0]) + fabs(Mf[1]) + fabs(Mf[2]) + fabs(Mf[3]);
        if (scale > 1e3) continue;    /* next to a singular J: finite differences too coarse */
        for (int k = 0; k < 4; k++)
          ck_assert_msg(fabs(M[k] - Mf[k]) < 1e-5 * scale, "dth %g (%g, %g): M[%d] %g vs %g",
                        dths[i], x, z, k, M[k], Mf[k]);
        double det = Mf[0] * Mf[3] - Mf[1] * Mf[2], tr = Mf[0] + Mf[3];
        int stable = det > 0 && tr < 0;
        if (fabs(det) < 1e-6 || fabs(tr) < 1e-6) continue;   /* on a boundary: either */
        ck_assert_msg(s == stable, "dth %g (%g, %g): libvs says %s, det %g tr %g", dths[i], x,
                      z, s ? "stable" : "unstable", det, tr);
        stable ? n_stable++ : n_unstable++;
        if (dths[i] == 0.0)
          ck_assert(fabs(M[0] + 1) < 1e-6 && fabs(M[3] + 1) < 1e-6 && fabs(M[1]) < 1e-6);
      }
    ck_assert_msg(n_stable > 50, "dth %g: %d stable points", dths[i], n_stable);
    if (dths[i] > 0)    /* verging more than calibrated: an unstable region in front */
      ck_assert_msg(n_unstable >= 10, "dth %g: %d unstable points", dths[i], n_unstable);
    if (dths[i] == 0.0) ck_assert_int_eq(n_unstable, 0);
    printf("stability_2d_sign: dth %+.2f: %d stable, %d unstable grid points agree\n", dths[i],
           n_stable, n_unstable);
  }
}
END_TEST

/* A recorded closed loop per skill: the twists and conditions of 12 cycles on fixed inputs
 * (goal_for's geometry, the tool and line points offset, seeded image noise, camera 1's view of
 * the tool point and the first line lost in cycles 7-8, the previous twist fed forward, integrator
 * and derivative on), recorded from the SVD regulator and eq. 17 by the SVD left inverse: the
 * cycle's fast paths must give the same twist within 1e-9 (relative to 1 + |twist|) and the same
 * singular values within 1e-8 relative. */
#define NREC 12
static void rec_run(vs_skill_kind_t kind, double tw[NREC][6], double sv[NREC][2], int rc[NREC]) {
  vs_rig_t rig = lab_rig();
  vs_geometry_t g;
  goal_for(&g, kind);
  for (int i = 0; i < 3; i++) {
    g.tool[i] += 2.0 + i;
    g.line_d[0][i] += (i == 1 ? 3.0 : -1.5);
    g.target[2][i] += (i == 2 ? 2.0 : 0.0);
  }
  vs_skill_params_t p;
  vs_skill_params_default(&p);
  p.k2 = 0.3;
  p.kd = 0.05;
  vs_skill_t *s = vs_skill_create(kind, &rig, &p, NULL);
  ck_assert_ptr_nonnull(s);
  vs_obs_t o0;
  ck_assert_int_eq(vs_observe(&o0, &rig, &g, kind), 0);
  tl_rng_t r = tl_seeded(14);
  vs_twist_t prev = {{0.5, -0.2, 0.1}, {0.002, 0.001, -0.001}, {350, 0, 170}};
  for (int c = 0; c < NREC; c++) {
    vs_obs_t o = o0;
    double *x[] = {o.tool.x[0], o.tool.x[1], o.target[0].x[0], o.target[1].x[1],
                   o.line_pt[0].x[0], o.line_pt[1].x[1]};
    for (int k = 0; k < 6; k++) {
      x[k][0] += 2e-4 * tl_gauss(&r);
      x[k][1] += 2e-4 * tl_gauss(&r);
    }
    o.line[0].l[0][2] += 1e-4 * tl_gauss(&r);
    if (c == 7 || c == 8) o.tool.lost[1] = o.line[0].lost[1] = true;
    vs_skill_out_t out;
    rc[c] = vs_skill_step(&out, NULL, s, &o, c ? &prev : NULL, 0.1);
    for (int k = 0; k < 3; k++) {
      tw[c][k] = out.twist.u[k];
      tw[c][3 + k] = out.twist.w[k];
    }
    sv[c][0] = out.sigma_min;
    sv[c][1] = out.cond;
    if (!rc[c]) prev = out.twist;
  }
  vs_skill_destroy(s);
}

static const struct {
  int rc;
  double tw[6];     /* u (mm/s), w (rad/s) */
  double sv[2];     /* sigma_min, cond */
} REC[NKINDS][NREC] = {
    {/* position */
     {0, {-2.131131654812092, -3.0281510220738759, -4.1255784342902491, 0, 0, 0}, {0.0004053812094981788, 5.2830558126829237}},
     {0, {-3.4898175519849528, -3.0545086961773595, -4.09528693638359, 0, 0, 0}, {0.00040583120991854012, 5.2801176016262668}},
     {0, {-1.7755135278277532, -3.4520444564738249, -4.5062467974755807, 0, 0, 0}, {0.00040515374740502459, 5.2845390869444797}},
     {0, {-2.4384498626588038, -3.3963154140069536, -4.6680214549520276, 0, 0, 0}, {0.00040512574743098564, 5.2847236751044697}},
     {0, {-3.1866308361893303, -3.4816627590626328, -4.5140638147484591, 0, 0, 0}, {0.00040586613399010065, 5.2798898695215195}},
     {0, {-2.2109898228494207, -3.6139759558241984, -4.7808433146263605, 0, 0, 0}, {0.00040534271857427994, 5.2833034401578374}},
     {0, {-2.0965057461541465, -3.3513953530163167, -4.8963986643949893, 0, 0, 0}, {0.00040531286951484956, 5.2834982326307482}},
     {0, {-0.33270131238919304, -2.1897530890447769, -2.486489624943589, 0, 0, 0}, {0.0015126014511888659, 1.0000301651021195}},
     {0, {-0.27783800167337569, -1.9292148356675662, -2.5642546023862782, 0, 0, 0}, {0.001512600357809135, 1.0000294822560032}},
     {0, {-4.0737286748070538, -4.0185546869570352, -4.8858391692376584, 0, 0, 0}, {0.00040570041475446986, 5.2809674462682636}},
     {0, {-3.9244834467967031, -3.8427978523818664, -5.3257494418837297, 0, 0, 0}, {0.00040576958087524493, 5.2805188461190156}},
     {0, {-4.5917409485652128, -3.7614016457098449, -5.6413876925835753, 0, 0, 0}, {0.00040687735552492725, 5.2733383792224728}}},
    {/* pose */
     {0, {1.8167347419363451, -2.6437922171583121, 2.9976203271322532, 0.010793151069712646, 0.0066661657797553418, 0.052346624618328966}, {0.0002986217436852887, 731.09003451288868}},
     {0, {1.3708972518955012, -2.476716050294443, 4.2513097098864154, 0.0066789599682954906, 0.022159484411815346, 0.027946504820905708}, {0.00029967914514787496, 729.1904853042339}},
     {0, {2.7426909055877551, -2.7605582834296065, 2.7945286912825402, 0.016774285240666494, 0.01923922495289327, 0.056230982721706312}, {0.00029560327565433521, 739.29231387255038}},
     {0, {2.3220653008188901, -2.745965303192778, 3.4895669364315935, 0.013846452726804574, 0.022253979058189245, 0.046273216794860891}, {0.00029813275456648162, 732.18766899677371}},
     {0, {2.28716606675717, -2.9785567403089361, 3.1022940961496004, 0.013674222608845746, 0.0080130857731133421, 0.062431206453027993}, {0.00029740534433259438, 734.26990407512585}},
     {0, {2.1371032040853231, -2.9139743100313877, 3.7858385814312721, 0.014656139230014385, 0.021731635592954487, 0.04457565921594972}, {0.00029976679077873847, 728.41790644664582}},
     {0, {2.3820553649930973, -3.1476044080009342, 3.2178813330008147, 0.015744662442776999, 0.0092760536039564155, 0.063764806811108452}, {0.00029763535834184749, 733.94906833342964}},
     {0, {-0.37823435154517565, -1.7633563836582855, 0.68205162636368244, -0.0049864294942246791, -0.057898134900687126, 0.0709077556785883}, {0.0014969184193047249, 123.5686129524673}},
     {0, {-0.34733175102043096, -1.6180056899130735, 0.62587908268956616, -0.0020671154697997698, -0.050799622745516144, 0.061287322218831639}, {0.0014958437212642282, 123.68206225554817}},
     {0, {2.0529803690362733, -2.976967456600653, 4.4376370397943274, 0.011718400125607376, 0.023386807077631938, 0.042379229204165175}, {0.00029269988701039477, 746.8378121038628}},
     {0, {1.8967774916381059, -3.147048192192841, 4.3119218782115798, 0.012337677798162444, 0.015354232243467436, 0.04932004876428539}, {0.00029724936747745133, 734.93881847451144}},
     {0, {2.4634261973636868, -3.3168592768936414, 3.7279409488200592, 0.016842679648406744, 0.012529978659221265, 0.063778020256005125}, {0.00030022363587387554, 726.98565303082967}}},
    {/* align */
     {0, {1.2113642492923815, -3.3702467751309424, 0.76982117360254598, -0.0024354665273935506, -0.0092083931322959785, 0.0036645308537544582}, {0.00039554055848408423, 442.02469453912801}},
     {0, {0.49215477066130264, -3.5311539837401082, 1.017727439733872, -0.0018379641617214297, 0.011939689567761277, -0.0033939338755097546}, {0.00039609722853894871, 442.38974219098532}},
     {0, {2.1345600606151089, -3.4899885852740948, 0.55777876642218494, 0.0013253152632064572, 0.00070876078222211186, -0.00059146383221872316}, {0.00039504896572339606, 443.00257183023268}},
     {0, {1.5791134612847144, -3.6371468699987357, 0.75679745842367319, 0.00064882710338535284, 0.006423234647391746, -0.0022710717669218398}, {0.00039635443014723274, 441.04493716755098}},
     {0, {1.6532072155795945, -3.7391289598045168, 0.76996531508317845, -0.0021619352429517276, -0.010985847206923884, 0.0041701274087795285}, {0.00039564132214806112, 441.39609451150909}},
     {0, {1.3506135930884333, -3.8579080541858017, 0.8910323677510037, 0.0018459417358725385, 0.00635701714290972, -0.0025744096292173802}, {0.00039689750114468885, 440.66447809442371}},
     {0, {1.7285726472443459, -3.9319410773681676, 0.81250055519572073, -0.00061547479705177687, -0.010360051842388352, 0.0035453724326364251}, {0.00039551669482584042, 442.26820130499641}},
     {0, {-0.37920425722568279, -1.7646663448222486, 0.6781002389606462, -0.0010871103140454169, 0.00030798577158741482, 0.00019356322137076536}, {0.001500032388372623, 83.180378063959992}},
     {0, {-0.34814032624661023, -1.6191469327935903, 0.62245823972094261, 0.0015598252632220977, -0.00044212783928626511, -0.00027766016706810273}, {0.001498943369810807, 83.243326983238575}},
     {0, {1.1258378057371605, -4.089077223764976, 1.0274058826380155, -0.00053422296606237148, 0.0086897559238640412, -0.0026885751555086731}, {0.00039455230497666106, 443.48342387054777}},
     {0, {1.0214111735348612, -4.1973340950236011, 1.0911249518535215, -0.00094530414113376689, -0.00058301412969620926, 0.00044703809648158604}, {0.00039577903936741462, 442.06207920405598}},
     {0, {1.699828539036105, -4.233041729615457, 0.91838469452232885, 0.0001603323788540825, -0.0074858944539197923, 0.0023975372275586064}, {0.00039613928161396348, 441.66892859957812}}},
    {/* align_point */
     {0, {0.16355819509289676, -1.7902519378266857, -1.2068168479915058, 0.12414402224275627, 0.14660243304071977, 0.46162321038692516}, {0.00027667622788497289, 897.63760134356141}},
     {0, {-0.32940296267804908, -1.6124879535018135, -0.92682065967796523, 0.12446608405320062, 0.1543401543284588, 0.45900687433014453}, {0.00027726908256975888, 897.13560373580447}},
     {0, {0.38577763013250732, -2.0279796764363049, -1.6704827179417874, 0.12577683920508037, 0.1504282128530362, 0.45994732252446141}, {0.00027649424828880809, 898.75197629987531}},
     {0, {0.03824693686591922, -1.6105622364562138, -1.2147138886661633, 0.12538678929707572, 0.15231926933785792, 0.45943116269812595}, {0.00027722340202967837, 895.47742234067528}},
     {0, {0.36831014355929104, -2.5243796742523767, -1.8956022557773873, 0.12399633408870936, 0.14418133485880139, 0.46242475259321414}, {0.00027698997529545844, 895.55310908583249}},
     {0, {-0.032232827618356878, -1.7910894150111034, -1.1795446429024803, 0.12584085075945964, 0.15266532608920835, 0.45919209323572968}, {0.00027762307639216929, 894.40109624676393}},
     {0, {0.25914979975223196, -1.7469340760980097, -1.2994153273364328, 0.12484466242659051, 0.14620358414916557, 0.46156074599723979}, {0.00027680361472506295, 897.37680001503998}},
     {0, {-0.32488694727915896, -1.5164060292415589, 0.55909696545292875, 0.047290641141392739, 0.22037543928672332, -0.07850280657383181}, {0.0010566950012633948, 167.69664085055518}},
     {0, {-0.27725525727382072, -1.2933988553923568, 0.47650833318923674, 0.046921215648714439, 0.20474059842871417, -0.072903533558819691}, {0.0010557577298469726, 169.06175807072614}},
     {0, {-0.33156362494749386, -2.7511641120224768, -1.8660974594318176, 0.12486388750880718, 0.15526467061736074, 0.45858684199862343}, {0.00027626377000297637, 899.52684376990715}},
     {0, {-0.19395510939828622, -1.8729649599963551, -1.3609941724192334, 0.12476342652298202, 0.14984853311767518, 0.46041232012699818}, {0.00027710085928192845, 896.50243709550898}},
     {0, {0.16384320667501051, -1.6492431145099524, -1.1977181274756206, 0.1251871935769725, 0.14741480072154711, 0.46108246886272769}, {0.00027743075546139538, 895.66582250045224}}},
    {/* gamma */
     {0, {1.8167347419363487, -2.6437922171583152, 2.9976203271322497, 0.010793151069712664, 0.0066661657797552039, 0.052346624618329375}, {0.00037212029610970862, 584.30898906325433}},
     {0, {1.3708972518955052, -2.4767160502944412, 4.2513097098864119, 0.0066789599682955565, 0.02215948441181511, 0.027946504820906312}, {0.0003729142704264736, 583.64625366301425}},
     {0, {2.7426909055877577, -2.7605582834296101, 2.7945286912825291, 0.016774285240666563, 0.019239224952893538, 0.056230982721705805}, {0.00037023053406876326, 588.05946550642295}},
     {0, {2.3220653008188901, -2.7459653031927806, 3.4895669364315962, 0.013846452726804582, 0.022253979058189145, 0.046273216794860954}, {0.00037187908700917052, 585.26779500732403}},
     {0, {2.2871660667571776, -2.978556740308937, 3.1022940961495964, 0.013674222608845743, 0.0080130857731134375, 0.062431206453027896}, {0.00037098852469635819, 587.00624311446347}},
     {0, {2.13710320408532, -2.9139743100313824, 3.7858385814312738, 0.014656139230014355, 0.021731635592954539, 0.044575659215949769}, {0.00037281214454237187, 584.17561622001972}},
     {0, {2.3820553649931004, -3.1476044080009351, 3.2178813330008138, 0.015744662442777006, 0.009276053603956504, 0.06376480681110841}, {0.0003714356533489042, 585.98528090745378}},
     {0, {-0.37823435154517626, -1.7633563836582846, 0.68205162636368233, -0.0049864294942246236, -0.057898134900687175, 0.070907755678587703}, {0.0015034913994381998, 122.89794868207258}},
     {0, {-0.3473317510204314, -1.6180056899130728, 0.62587908268956594, -0.0020671154697995925, -0.050799622745515867, 0.061287322218831874}, {0.001503860239956777, 122.84250701367979}},
     {0, {2.0529803690362805, -2.9769674566006565, 4.4376370397943194, 0.011718400125607396, 0.023386807077631914, 0.042379229204165307}, {0.00036874391495952334, 590.37152603348341}},
     {0, {1.8967774916381139, -3.147048192192845, 4.3119218782115682, 0.012337677798162403, 0.015354232243467103, 0.049320048764286521}, {0.00037121094962902631, 586.61165700829758}},
     {0, {2.4634261973636753, -3.3168592768936458, 3.7279409488200543, 0.016842679648406807, 0.012529978659221291, 0.063778020256005485}, {0.00037315711420196298, 582.60160074377268}}},
    {/* hold */
     {0, {-0, -0, -0, 0, 0, 0}, {0.0004053812094981788, 5.2830558126829237}},
     {0, {-0.57433469455534192, 0.19700288622066997, 0.097811120249724881, 0, 0, 0}, {0.00040583120991854018, 5.2801176016262676}},
     {0, {0.46420084588020755, -0.24919464682393158, 0.029758956739307216, 0, 0, 0}, {0.00040515374740502459, 5.2845390869444788}},
     {0, {0.2275815051147988, -0.036523111275161876, -0.024940087809601268, 0, 0, 0}, {0.0004051257474309857, 5.2847236751044697}},
     {0, {-0.72886023436578673, -0.086891077840463335, 0.21071161346840039, 0, 0, 0}, {0.00040586613399010081, 5.2798898695215168}},
     {0, {0.2367906134508895, -0.14331640649791066, 0.064800457118093596, 0, 0, 0}, {0.00040534271857427972, 5.2833034401578391}},
     {0, {0.061646155386430299, 0.14194984399341012, 0.0074282656092104615, 0, 0, 0}, {0.00040531286951484956, 5.2834982326307482}},
     {0, {-0.010355519425387254, -0.031070427767086232, 0.10510035763046457, 0, 0, 0}, {0.00151297496911701, 1.0000301651021197}},
     {0, {0.0045475215458646145, 0.037201836039489525, 0.069613446310594254, 0, 0, 0}, {0.0015129739440677319, 1.0000294822560034}},
     {0, {-0.59677506748581677, -0.20252919958911261, 0.21524898438646498, 0, 0, 0}, {0.00040570041475446986, 5.2809674462682636}},
     {0, {-0.37711420392394779, 0.065261790088178367, 0.086633360442136875, 0, 0, 0}, {0.00040576958087524482, 5.2805188461190147}},
     {0, {-1.7390509802891843, 0.088428841008884415, -0.23090809188038197, 0, 0, 0}, {0.00040687735552492736, 5.2733383792224719}}},
};

START_TEST(test_skill__cycles_match_recorded_twists) {
  for (int ki = 0; ki < NKINDS; ki++) {
    double tw[NREC][6], sv[NREC][2];
    int rc[NREC];
    rec_run(KINDS[ki], tw, sv, rc);
    for (int c = 0; c < NREC; c++) {
      ck_assert_msg(rc[c] == REC[ki][c].rc, "%s cycle %d: rc %d, recorded %d", KNAME[ki], c, rc[c],
                    REC[ki][c].rc);
      for (int k = 0; k < 6; k++) {
        double ref = REC[ki][c].tw[k];
        ck_assert_msg(fabs(tw[c][k] - ref) <= 1e-9 * (1 + fabs(ref)),
                      "%s cycle %d twist[%d]: %.17g, recorded %.17g", KNAME[ki], c, k, tw[c][k], ref);
      }
      for (int k = 0; k < 2; k++) {
        double ref = REC[ki][c].sv[k];
        ck_assert_msg(fabs(sv[c][k] - ref) <= 1e-8 * fabs(ref),
                      "%s cycle %d %s: %.17g, recorded %.17g", KNAME[ki], c,
                      k ? "cond" : "sigma_min", sv[c][k], ref);
      }
    }
  }
}
END_TEST

/* ---------------------------------------------------------------------------------------- */
/* gain: the adaptive schedule lambda(|e|)                                                   */

/* lambda(0) = l0, lambda -> linf, monotone between them, |lambda'(0)| = slope (central
 * differences), in both orders (fast far / fast near the goal); fixed where it must be. */
START_TEST(test_gain__schedule_values_and_limits) {
  const double cases[][3] = {{4.0, 0.5, 30.0}, {0.5, 4.0, 30.0}, {2.0, 1.0, 0.1}};
  for (int c = 0; c < 3; c++) {
    double l0 = cases[c][0], li = cases[c][1], sl = cases[c][2];
    ck_assert_double_eq_tol(vs_gain_adaptive(l0, li, sl, 0), l0, 1e-15);
    ck_assert_double_eq_tol(vs_gain_adaptive(l0, li, sl, 1e6), li, 1e-12);
    ck_assert_double_eq_tol(vs_gain_adaptive(l0, li, sl, INFINITY), li, 1e-15);
    double h = 1e-7, d = (vs_gain_adaptive(l0, li, sl, 2 * h) - vs_gain_adaptive(l0, li, sl, 0)) /
                         (2 * h);
    ck_assert_msg(fabs(fabs(d) - sl) < 1e-5 * sl, "case %d: slope at 0 %g, not %g", c, d, sl);
    ck_assert_msg((d < 0) == (l0 > li), "case %d: slope %g has the wrong sign", c, d);
    double prev = l0;
    for (double x = 0.001; x < 10; x *= 1.5) {
      double g = vs_gain_adaptive(l0, li, sl, x);
      ck_assert(g >= fmin(l0, li) && g <= fmax(l0, li));
      ck_assert(l0 > li ? g <= prev : g >= prev);
      /* the closed form */
      ck_assert_double_eq_tol(g, (l0 - li) * exp(-sl * x / fabs(l0 - li)) + li, 1e-14);
      prev = g;
    }
  }
  ck_assert_double_eq(vs_gain_adaptive(1.5, 1.5, 10, 0.3), 1.5);  /* l0 = linf: fixed */
  ck_assert_double_eq(vs_gain_adaptive(1.5, 0.5, 0, 0.3), 1.5);   /* slope 0: fixed */
  ck_assert_double_eq(vs_gain_adaptive(1.5, 0.5, 10, -1), 1.5);   /* bad arguments: l0 */
  ck_assert_double_eq(vs_gain_adaptive(1.5, 0.5, 10, NAN), 1.5);
  ck_assert_double_eq(vs_gain_adaptive(1.5, 0, 10, 0.3), 1.5);
  ck_assert_double_eq(vs_gain_adaptive(1.5, 0.5, -1, 0.3), 1.5);
  ck_assert_double_eq(vs_gain_adaptive(NAN, 0.5, 1, 0.3), 0.0);
  vs_skill_params_t p;
  vs_skill_params_default(&p);
  ck_assert(p.k1_slope == 0 && p.k1_inf == 0);
  vs_rig_t rig = lab_rig();
  p.k1_slope = 10;   /* on without a linf */
  ck_assert_ptr_null(vs_skill_create(VS_SKILL_POSITION, &rig, &p, NULL));
  p.k1_inf = 0.5;
  p.k1_slope = -1;
  ck_assert_ptr_null(vs_skill_create(VS_SKILL_POSITION, &rig, &p, NULL));
  p.k1_slope = 10;
  vs_skill_t *sk = vs_skill_create(VS_SKILL_POSITION, &rig, &p, NULL);
  ck_assert_ptr_nonnull(sk);
  vs_skill_destroy(sk);
}
END_TEST

/* The regulator applies lambda(|e|): with k2 = kd = 0 the adaptive twist is the fixed-gain
 * (k1 = l0) twist scaled by lambda(|e|) / l0, at errors from far to near the goal (a regulator
 * that ignored the schedule gives the ratio 1); vs_skill_predict's command uses the same gain;
 * and the adaptive loop converges to the goal (exact calibration, integrator robot). */
START_TEST(test_gain__regulator_applies_the_schedule) {
  vs_rig_t rig = lab_rig();
  const double l0 = 3.0, li = 0.6, sl = 40.0, dt = 0.1;
  vs_skill_params_t pf, pa;
  vs_skill_params_default(&pf);
  pf.k1 = l0;
  pf.v_max = 1e4;
  pf.w_max = 1e2;
  pa = pf;
  pa.k1_inf = li;
  pa.k1_slope = sl;
  const vs_skill_kind_t kinds[] = {VS_SKILL_POSITION, VS_SKILL_POSE, VS_SKILL_ALIGN};
  for (int ki = 0; ki < 3; ki++) {
    vs_skill_kind_t k = kinds[ki];
    for (int c = 0; c < 4; c++) {
      robot_t rb;
      goal_for(&rb.g, k);
      tl_rng_t r = tl_seeded(2100 + 10 * ki + c);
      tl_motion_t m;
      double sz = pow(0.25, c);
      tl_motion_random(&m, &r, rb.g.target[0], 60 * sz, translation_only(k) ? 0 : 0.2 * sz);
      robot_apply_motion(&rb, &m);
      vs_obs_t o = {0};
      ck_assert_int_eq(vs_observe(&o, &rig, &rb.g, k), 0);
      vs_skill_t *sf = vs_skill_create(k, &rig, &pf, NULL), *sa = vs_skill_create(k, &rig, &pa, NULL);
      ck_assert(sf && sa);
      vs_skill_out_t of, oa;
      double J[VS_MAX_ROWS * 6];
      ck_assert_int_eq(vs_skill_step(&of, NULL, sf, &o, NULL, dt), 0);
      ck_assert_int_eq(vs_skill_step(&oa, J, sa, &o, NULL, dt), 0);
      double want = vs_gain_adaptive(l0, li, sl, oa.e_norm) / l0;
      ck_assert_msg(fabs(want - 1) > 0.02 || c == 3, "case %d: the schedule is flat here", c);
      for (int i = 0; i < 3; i++) {
        ck_assert_double_eq_tol(oa.twist.u[i], want * of.twist.u[i], 1e-9 * (1 + fabs(of.twist.u[i])));
        ck_assert_double_eq_tol(oa.twist.w[i], want * of.twist.w[i], 1e-9 * (1 + fabs(of.twist.w[i])));
      }
      double dq[6] = {0.3, -0.2, 0.1, 0, 0, 0}, ep[VS_MAX_ROWS], du[3], dw[3];
      ck_assert_int_eq(vs_skill_predict(ep, du, dw, k, &pa, J, oa.e, oa.rows, oa.rows_valid, dq), 0);
      if (translation_only(k) || k == VS_SKILL_POSE)   /* the shortcut: -lambda dq */
        for (int i = 0; i < 3; i++)
          ck_assert_double_eq_tol(du[i], -want * l0 * dq[i], 1e-9);
      vs_skill_destroy(sf);
      vs_skill_destroy(sa);
    }
  }
  robot_t rb;
  goal_for(&rb.g, VS_SKILL_POSITION);
  rb.g.tool[0] += 60;
  rb.g.tool[2] -= 40;
  vs_skill_t *sa = vs_skill_create(VS_SKILL_POSITION, &rig, &pa, NULL);
  vs_twist_t prev;
  for (int n = 0; n < 60; n++) position_cycle(&rb, sa, &rig, &prev, n, dt);
  vs_skill_destroy(sa);
  ck_assert_msg(goal_dist(VS_SKILL_POSITION, &rb.g, NULL) < 1e-6, "adaptive loop ends %g mm off",
                goal_dist(VS_SKILL_POSITION, &rb.g, NULL));
}
END_TEST

/* ---------------------------------------------------------------------------------------- */
/* null: the secondary task's projection (I - J^+ J) q2                                      */

/* For random configurations of every skill, and with rows missing: J q = 0 on the rows used
 * (the primary error's rate is unchanged), the projection is idempotent, and the free
 * directions are the skill's: rotations about a pass the position and hold skills untouched,
 * pose and gamma (square, full rank) leave nothing, align keeps two directions and
 * align-point one. */
static int null_rank(const double *J, int rows, unsigned valid) {
  double tr = 0;   /* the trace of the projector is its rank */
  for (int b = 0; b < 6; b++) {
    double q[6] = {0}, o[6];
    q[b] = 1;
    ck_assert_int_eq(vs_null_project(o, J, rows, valid, q), 0);
    tr += o[b];
  }
  return (int)lround(tr);
}

START_TEST(test_null__projected_motion_leaves_the_primary_rate_unchanged) {
  vs_rig_t rig = lab_rig();
  const int free_dim[NKINDS] = {3, 0, 2, 1, 0, 3};
  for (int ki = 0; ki < NKINDS; ki++) {
    vs_skill_kind_t k = KINDS[ki];
    tl_rng_t r = tl_seeded(2200 + ki);
    int done = 0;
    for (int n = 0; n < 400 && done < 40; n++) {
      vs_geometry_t g;
      random_geometry(&g, &r);
      if (translation_only(k)) memcpy(g.a, g.tool, sizeof g.a);  /* the skill's centre */
      double e[VS_MAX_ROWS], J[VS_MAX_ROWS * 6];
      int rows;
      if (vs_skill_error(e, J, &rows, k, &rig, &g, 0)) continue;
      done++;
      unsigned all = (1u << rows) - 1, valid = done % 4 == 3 ? all & ~1u : all;
      double q2[6], q[6], qq[6], Jn = 0, qn = 0;
      for (int i = 0; i < 6; i++) q2[i] = tl_uniform(&r, -1, 1) * (i < 3 ? 20 : 0.2);
      ck_assert_int_eq(vs_null_project(q, J, rows, valid, q2), 0);
      for (int i = 0; i < rows * 6; i++) Jn = fmax(Jn, fabs(J[i]));
      for (int i = 0; i < 6; i++) qn = fmax(qn, fabs(q2[i]));
      for (int j = 0; j < rows; j++) {
        if (!(valid & (1u << j))) continue;
        double rate = 0;
        for (int c = 0; c < 6; c++) rate += J[j * 6 + c] * q[c];
        ck_assert_msg(fabs(rate) < 1e-9 * Jn * qn, "%s config %d row %d: J q = %g",
                      KNAME[ki], done, j, rate);
      }
      ck_assert_int_eq(vs_null_project(qq, J, rows, valid, q), 0);
      for (int i = 0; i < 6; i++) ck_assert_double_eq_tol(qq[i], q[i], 1e-9 * qn);
      if (valid == all)
        ck_assert_msg(null_rank(J, rows, valid) == free_dim[ki], "%s: %d free directions, not %d",
                      KNAME[ki], null_rank(J, rows, valid), free_dim[ki]);
      if (translation_only(k))
        for (int i = 0; i < 6; i++)
          ck_assert_double_eq_tol(q[i], i < 3 ? 0 : q2[i], 1e-12 * qn);
    }
    ck_assert_msg(done == 40, "%s: only %d valid configurations", KNAME[ki], done);
  }
  double J[6] = {1, 0, 0, 0, 0, 0}, q[6] = {1, 2, 3, 4, 5, 6}, o[6];
  ck_assert_int_eq(vs_null_project(o, J, 1, 1, q), 0);
  ck_assert(o[0] == 0 && o[1] == 2 && o[5] == 6);
  ck_assert_int_eq(vs_null_project(o, J, 1, 0, q), VS_E_ARG);
  ck_assert_int_eq(vs_null_project(o, J, 0, 1, q), VS_E_ARG);
  ck_assert_int_eq(vs_null_project(o, NULL, 1, 1, q), VS_E_ARG);
  q[2] = NAN;
  ck_assert_int_eq(vs_null_project(o, J, 1, 1, q), VS_E_NONFINITE);
  ck_assert(o[0] == 0 && o[1] == 0);
}
END_TEST

void he_check_suites(SRunner *sr)
{
  const he_check_case_t cases[] = {
      {"libvs", "camera_roundtrip", test_camera__pixel_point_roundtrip_with_distortion, 60, NULL},
      {"libvs", "camera_line", test_camera__pixel_line_keeps_direction_and_zero_on_line, 60, NULL},
      {"libvs", "camera_invalid", test_camera__invalid_models_rejected, 60, NULL},
      {"libvs", "camera_changed", test_camera__conversions_check_a_changed_camera, 60, NULL},
      {"libvs", "jacobian_random", test_jacobian__all_skills_random_vs_central_differences, 60, NULL},
      {"libvs", "jacobian_hard", test_jacobian__hard_cases, 60, NULL},
      {"libvs", "jacobian_printed_N", test_jacobian__printed_normalisation_jacobian_is_wrong, 60, NULL},
      {"libvs", "estimate_exact", test_estimate__noise_free_triangulation_and_lines_exact, 60, NULL},
      {"libvs", "estimate_noise", test_estimate__sequential_estimators_converge_under_noise, 60, NULL},
      {"libvs", "estimate_centre", test_estimate__centre_of_rotation_and_tool_offset, 60, NULL},
      {"libvs", "skill_exact", test_skill__closed_loop_exact_calibration_converges, 60, NULL},
      {"libvs", "skill_calerr", test_skill__closed_loop_calibration_error_follows_stability_analysis, 60, NULL},
      {"libvs", "skill_gamma", test_skill__gamma_alignment_rows_decay_at_k1_align, 60, NULL},
      {"libvs", "skill_k2_kd", test_skill__integral_and_derivative_terms_follow_the_law, 60, NULL},
      {"libvs", "skill_ramp_lag", test_skill__ramp_lag_with_and_without_the_integrator, 60, NULL},
      {"libvs", "skill_partial", test_skill__partial_observations, 60, NULL},
      {"libvs", "singular_codes", test_singular__codes_and_zero_twist, 60, NULL},
      {"libvs", "singular_clamp", test_singular__clamp_and_anti_windup, 60, NULL},
      {"libvs", "station_int", test_station__intersecting_lines_candidates_zero_error, 60, NULL},
      {"libvs", "station_nonint", test_station__non_intersecting_lines_candidates_zero_error, 60, NULL},
      {"libvs", "station_degenerate", test_station__degenerate_input, 60, NULL},
      {"libvs", "stability_2d", test_stability__map_boundary_matches_eq27_30, 60, NULL},
      {"libvs", "stability_2d_sign", test_stability__map_sign_matches_an_independent_closed_loop, 60, NULL},
      {"libvs", "skill_recorded", test_skill__cycles_match_recorded_twists, 60, NULL},
      {"libvs", "gain_schedule", test_gain__schedule_values_and_limits, 60, NULL},
      {"libvs", "gain_regulator", test_gain__regulator_applies_the_schedule, 60, NULL},
      {"libvs", "null_project", test_null__projected_motion_leaves_the_primary_rate_unchanged, 60, NULL},
  };
  he_check_add(sr, cases, HE_NCASES(cases));
}
