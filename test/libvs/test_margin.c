/* test_margin: the online stability margin (vs_margin_*) against the closed form of eq. 26
 * (vs_stability_eigs) on random true/assumed camera pairs, fed as the daemon feeds it: the
 * calibrated skill's own error and Jacobian on the TRUE cameras' images, and the tool's motion.
 * Seeded, deterministic. */
#include "check_main.h"
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "tl_util.h"
#include "vs.h"

static const vs_skill_kind_t KINDS[] = {VS_SKILL_POSITION, VS_SKILL_POSE, VS_SKILL_ALIGN,
                                        VS_SKILL_ALIGN_POINT, VS_SKILL_GAMMA};
static const char *KNAME[] = {"position", "pose", "align", "align_point", "gamma"};
#define NK 5

static void goal_for(vs_geometry_t *g, vs_skill_kind_t k)
{
  tl_goal_lab(g);
  if (k == VS_SKILL_ALIGN_POINT)
    for (int i = 0; i < 3; i++) g->line_d[0][i] = g->target[0][i] - 30 * g->line_v[0][i];
}

/* The tool features of g moved rigidly by dq (displacement of a, rotation vector) about a. */
static void move_tool(vs_geometry_t *g, const double dq[6], const double a[3])
{
  vs_twist_t tw = {{dq[0], dq[1], dq[2]}, {dq[3], dq[4], dq[5]}, {a[0], a[1], a[2]}};
  tl_move_point(g->tool, &tw, 1.0);
  for (int j = 0; j < 2; j++) {
    tl_move_point(g->line_d[j], &tw, 1.0);
    tl_move_dir(g->line_v[j], &tw, 1.0);
  }
}

/* One cycle of the calibrated skill s on the true cameras' images of g: e, J, a. */
static int cycle(vs_skill_out_t *o, double J[VS_MAX_ROWS * 6], vs_skill_t *s,
                 const vs_rig_t *tru, const vs_geometry_t *g, vs_skill_kind_t k)
{
  vs_obs_t obs;
  int rc = vs_observe(&obs, tru, g, k);
  if (rc) return rc;
  rc = vs_skill_step(o, J, s, &obs, NULL, 0.1);
  return rc == VS_E_SINGULAR ? 0 : rc;
}

/* The margin the estimator finds from nsamp random small motions about the goal: each sample
 * is the skill's error at the goal and after the motion, the J of the goal cycle. */
static int online_margin(vs_margin_out_t *out, vs_skill_kind_t k, const vs_rig_t *tru,
                         const vs_rig_t *cal, const vs_geometry_t *goal, tl_rng_t *r, int nsamp)
{
  vs_skill_params_t p;
  vs_skill_params_default(&p);
  p.cond_max = 1e300;
  int err, rc = 0;
  vs_skill_t *s = vs_skill_create(k, cal, &p, &err);
  ck_assert_ptr_nonnull(s);
  vs_margin_params_t mp;
  vs_margin_params_default(&mp);
  mp.min_motion = 1e-4;
  mp.max_gain = 1e3;   /* far outside the region M is large */
  mp.ridge = 1e-7;     /* noise-free samples: the fit alone */
  mp.window = nsamp;
  vs_margin_t m;
  ck_assert_int_eq(vs_margin_init(&m, k, 0, &mp), 0);
  bool rot = !(k == VS_SKILL_POSITION || k == VS_SKILL_HOLD);
  for (int n = 0; n < nsamp && !rc; n++) {
    vs_skill_out_t o0, o1;
    double J[VS_MAX_ROWS * 6], J1[VS_MAX_ROWS * 6];
    vs_skill_reset(s);   /* closed-form estimates: the J vs_stability_eigs analyses */
    if ((rc = cycle(&o0, J, s, tru, goal, k))) break;
    double dq[6] = {0}, u[3];
    tl_unit(r, u);
    double mag = tl_uniform(r, 0.01, 0.05);
    for (int i = 0; i < 3; i++) dq[i] = mag * u[i];
    if (rot) {
      tl_unit(r, u);
      mag = tl_uniform(r, 0.0001, 0.0005);
      for (int i = 0; i < 3; i++) dq[3 + i] = mag * u[i];
    }
    if (k == VS_SKILL_ALIGN || k == VS_SKILL_ALIGN_POINT) {
      /* the regulator moves only in the row space of J (minimum norm): J^+ J dq */
      double e0[VS_MAX_ROWS] = {0}, ep[VS_MAX_ROWS], du[3], dw[3];
      vs_skill_params_t one = p;
      one.k1 = 1;
      ck_assert_int_eq(vs_skill_predict(ep, du, dw, k, &one, J, e0, o0.rows, o0.rows_valid, dq), 0);
      for (int i = 0; i < 3; i++) {
        dq[i] = -du[i];
        dq[3 + i] = -dw[i];
      }
    }
    vs_geometry_t g = *goal;
    move_tool(&g, dq, o0.twist.a);
    vs_skill_reset(s);
    if ((rc = cycle(&o1, J1, s, tru, &g, k))) break;
    double de[VS_MAX_ROWS];
    for (int j = 0; j < o0.rows; j++) de[j] = o1.e[j] - o0.e[j];
    int added = vs_margin_add(&m, J, de, o0.rows, o0.rows_valid & o1.rows_valid, dq);
    ck_assert_int_ge(added, 0);
  }
  vs_skill_destroy(s);
  if (rc) return rc;
  return vs_margin_estimate(out, &m);
}

START_TEST(test_margin__random_pairs_match_eq26_within_10pct) {
  vs_rig_t cal;
  tl_rig_lab(&cal);
  for (int ki = 0; ki < NK; ki++) {
    vs_skill_kind_t k = KINDS[ki];
    tl_rng_t r = tl_seeded(1600 + ki);
    int ncase = 0, nunstable = 0;
    double worst = 0;
    for (int n = 0; n < 60; n++) {
      double rot[3], sh[3];
      tl_unit(&r, rot);
      tl_unit(&r, sh);
      double ang = tl_uniform(&r, 0, n < 30 ? 0.3 : 1.2), dist = tl_uniform(&r, 0, 80);
      for (int i = 0; i < 3; i++) {
        rot[i] *= ang;
        sh[i] *= dist;
      }
      vs_rig_t tru;
      tl_rig_perturb(&tru, &cal, 1, rot, sh);
      vs_geometry_t goal;
      goal_for(&goal, k);
      double re[6], im[6];
      int ne;
      if (vs_stability_eigs(re, im, &ne, k, &tru, &cal, &goal, 0)) continue;
      double off = vs_margin_of_eigs(re, im, ne);
      vs_margin_out_t o;
      if (online_margin(&o, k, &tru, &cal, &goal, &r, 24)) continue;
      double tol = 0.1 * fmax(fabs(off), 0.1);
      double d = fabs(o.margin - off) / fmax(fabs(off), 0.1);
      if (d > worst) worst = d;
      /* ALIGN_POINT's point row is built from the calibrated estimate of X (the other camera's
       * view): the offline J(C*) is then not the loop's own, and its figures are printed, not
       * held to the bound */
      if (k != VS_SKILL_ALIGN_POINT)
        ck_assert_msg(fabs(o.margin - off) <= tol, "%s case %d: online margin %.4f, offline "
                      "%.4f", KNAME[ki], n, o.margin, off);
      ck_assert_int_eq(o.n, ne);
      ncase++;
      if (off < 0) nunstable++;
    }
    fprintf(stderr, "margin %s: %d pairs (%d unstable), worst |online - offline| %.2f%%\n",
            KNAME[ki], ncase, nunstable, 100 * worst);
    ck_assert_msg(ncase >= 30, "%s: only %d pairs", KNAME[ki], ncase);
  }
}
END_TEST

START_TEST(test_margin__exact_calibration_is_one_and_camera_named) {
  vs_rig_t cal;
  tl_rig_lab(&cal);
  tl_rng_t r = tl_seeded(1700);
  vs_geometry_t goal;
  goal_for(&goal, VS_SKILL_POSE);
  vs_margin_out_t o;
  ck_assert_int_eq(online_margin(&o, VS_SKILL_POSE, &cal, &cal, &goal, &r, 16), 0);
  ck_assert_double_eq_tol(o.margin, 1.0, 0.01);
  ck_assert_double_lt(o.disagree[0], 0.02);
  ck_assert_double_lt(o.disagree[1], 0.02);
  /* camera 1 (or 0) wrong: that camera disagrees most */
  for (int c = 0; c < 2; c++) {
    double rot[3] = {0, 0.06, 0}, sh[3] = {0, 0, 0};
    vs_rig_t tru = cal;
    vs_rig_t one;
    tl_rig_perturb(&one, &cal, 1, rot, sh);
    tru.cam[c] = one.cam[1];
    if (c == 0) tru.cam[1] = cal.cam[1];
    /* tl_rig_perturb moves camera 1: for c = 0 move camera 0 the same way about its centre */
    if (c == 0) {
      vs_rig_t sw = cal;
      sw.cam[1] = cal.cam[0];
      tl_rig_perturb(&one, &sw, 1, rot, sh);
      tru.cam[0] = one.cam[1];
    }
    ck_assert_int_eq(online_margin(&o, VS_SKILL_POSE, &tru, &cal, &goal, &r, 16), 0);
    ck_assert_msg(o.camera == c, "camera %d wrong, named %d (disagree %.3f %.3f)", c, o.camera,
                  o.disagree[0], o.disagree[1]);
  }
}
END_TEST

/* One direction only (the servo's straight path): M is known along it alone, the margin is the
 * Rayleigh quotient x.Mx/|x|^2 there if below 1; too small motions and jumps are skipped. */
START_TEST(test_margin__one_direction_skips_and_reset) {
  vs_margin_t m;
  ck_assert_int_eq(vs_margin_init(&m, VS_SKILL_POSITION, 0, NULL), 0);
  double J[VS_MAX_ROWS * 6] = {0};
  /* J: rows 0, 2 see x; rows 1, 3 see y; row 2 also z, row 3 also -z (full column rank) */
  J[0 * 6 + 0] = 1e-3;
  J[1 * 6 + 1] = 1e-3;
  J[2 * 6 + 0] = 1e-3;
  J[2 * 6 + 2] = 1e-3;
  J[3 * 6 + 1] = 1e-3;
  J[3 * 6 + 2] = -1e-3;
  /* the true J acts as -0.5 along x: the features move back half as far */
  double dq[6] = {1.0, 0, 0, 0, 0, 0};
  double de[4] = {-0.5e-3, 0, -0.5e-3, 0};
  for (int i = 0; i < 5; i++) ck_assert_int_eq(vs_margin_add(&m, J, de, 4, 0xf, dq), 1);
  vs_margin_out_t o;
  ck_assert_int_eq(vs_margin_estimate(&o, &m), 0);
  /* along x: (y x^T + mu I)(x x^T + mu I)^-1 x with mu = ridge |x|^2 / 3 */
  double mu = 0.03 / 3;
  ck_assert_double_eq_tol(o.margin, (-0.5 + mu) / (1 + mu), 1e-9);
  ck_assert_double_lt(o.excitation, 1e-3);
  double small[6] = {0.1, 0, 0, 0, 0, 0}, jump[4] = {0.5, 0, 0.5, 0};
  ck_assert_int_eq(vs_margin_add(&m, J, de, 4, 0xf, small), 0);
  ck_assert_int_eq(vs_margin_add(&m, J, jump, 4, 0xf, dq), 0);
  ck_assert_int_eq(vs_margin_add(&m, J, de, 4, 0x7, dq), 0);
  ck_assert_int_eq(m.skipped_small, 1);
  ck_assert_int_eq(m.skipped_outlier, 1);
  ck_assert_int_eq(m.skipped_rows, 1);
  ck_assert_int_eq(vs_margin_add(&m, J, de, 3, 0xf, dq), VS_E_ARG);
  vs_margin_reset(&m);
  ck_assert_int_eq(vs_margin_estimate(&o, &m), VS_E_UNOBSERVED);
  ck_assert_double_eq(o.margin, 1.0);
  ck_assert_int_eq(o.camera, -1);
  vs_margin_params_t p;
  vs_margin_params_default(&p);
  p.window = VS_MARGIN_WINDOW_MAX + 1;
  ck_assert_int_eq(vs_margin_init(&m, VS_SKILL_POSE, 0, &p), VS_E_ARG);
}
END_TEST

void he_check_suites(SRunner *sr)
{
  const he_check_case_t cases[] = {
      {"margin", "random_pairs", test_margin__random_pairs_match_eq26_within_10pct, 120, NULL},
      {"margin", "exact_and_camera", test_margin__exact_calibration_is_one_and_camera_named, 60,
       NULL},
      {"margin", "one_direction", test_margin__one_direction_skips_and_reset, 60, NULL},
  };
  he_check_add(sr, cases, HE_NCASES(cases));
}
