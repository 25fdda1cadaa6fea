/* paper-tables: the report's simulation (5.1) on libvs: Table 1 (3-DOF position) and Table 2
 * (6-DOF position and orientation), ours (mean +- sd over seeds) beside the report's. */
#include <getopt.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "he/geom.h"
#include "vs.h"

static const char *HELP =
    "usage: paper-tables [--seeds N] [--k2 K] [--steps N] [--start-offset MM] [--row-b lc|cl]\n"
    "                    [--line-sep MM] [--center true|estimate] [--delay] [--json] [--help]\n"
    "\n"
    "Reproduces Tables 1 and 2 of the report's 5.1 with libvs: a simulated stereo pair and an\n"
    "integrator robot, noise sigma = 0.005 mm on the image plane of an 8 mm lens (6.25e-4\n"
    "unit-focal, on every image coordinate of every observed point), cameras calibrated parallel,\n"
    "300 mm apart, looking at targets 800 mm away, dt = 0.1 s, k1 = k3 = k4 = 1, 1000 steps, RMS\n"
    "over all steps of the TRUE error, mean +- sd over the seeds, and the report's number with the\n"
    "ratio ours/report. Table 1: position skill (alpha, eq. 9-10), error |S - P|. Table 2: pose\n"
    "skill (beta, eq. 11-13, a = L_d), error |intersection of L, M - P| and the angles (deg)\n"
    "between L and PS, M and PT.\n"
    "\n"
    "Choices the report leaves open ('tools/handeye tables --sensitivity' runs each alternative\n"
    "against the defaults: docs/figures/paper-sensitivity.txt):\n"
    "  baseline offset  b mm moves each TRUE camera b/2 outward along the baseline (true baseline\n"
    "                   300 + b); the calibration stays at 300 (b per camera would double the\n"
    "                   change of the +-10 rows).\n"
    "  rotation         r deg turns each TRUE camera about its own y axis, r > 0 TOWARD the other\n"
    "                   camera (the report's qualitative statements fix this sign: +5 raises the\n"
    "                   error, as cameras verging more than calibrated do, 4.1).\n"
    "  start            S (Table 1) and the tool frame (Table 2) start exactly at the goal, so the\n"
    "                   RMS is the noise-driven steady state (--start-offset 20: transient-\n"
    "                   dominated cells, about equal everywhere).\n"
    "  k2               integral gain, default 0 (a static setpoint, 3: 'possible to set k2 = 0');\n"
    "                   the report's 'all other constants 1.0' would also allow k2 = 1 (--k2 1).\n"
    "  lines            each tool line is observed as the directed image line through two noisy\n"
    "                   points: L_d and L_d + line-sep * L_v (default 100 mm); L_d = M_d is observed\n"
    "                   once as a point.\n"
    "  centre           Table 2: the robot's tool frame is at the TRUE L_d (App. B: 'the origin of\n"
    "                   the manipulator tool frame is at L_d'); the regulator uses a = L_d^ (its\n"
    "                   estimate) in J. --center estimate makes the robot rotate about the\n"
    "                   commanded a = L_d^ instead (with a miscalibrated rig L_d^ is far off,\n"
    "                   most in the +5 row).\n"
    "  delay            none: the command computed from the images of step n moves the robot during\n"
    "                   step n (--delay: during step n + 1, the unit delay of 4.1's discrete\n"
    "                   model).\n"
    "  row B            the report prints only S = (100, 100, 800) for configuration B. Default\n"
    "                   'lc': L as in A (L_v = (1, 1, 0), S = (100, 100, 800)), M as in C\n"
    "                   (M_v = (-1, 1, -1), T = (-100, 100, 700)); 'cl' is the mirror choice\n"
    "                   (L_v = (1, 1, 1), S = (100, 100, 900), M as in A) and contradicts the\n"
    "                   printed S.\n"
    "\n"
    "--seeds N       seeds per cell (default 10, >= 1); seed k of every cell is the same stream.\n"
    "--steps N       control cycles per run (default 1000).\n"
    "--json          one JSON object: {\"k2\", \"seeds\", \"failed_cycles\", \"table1\": [cell...],\n"
    "                \"table2\": [cell...]} (failed_cycles: control cycles that returned an error)\n"
    "                Table 1 cell {baseline_mm, rotation_deg, target: [x, y, z], rms_mm, sd_mm,\n"
    "                paper_mm}; Table 2 cell {baseline_mm, rotation_deg, config, rms_mm, sd_mm,\n"
    "                rms_deg: [L, M], paper_mm, paper_deg: [L, M]}.\n";

static const double ROWS[5][2] = {{0, 0}, {10, 0}, {-10, 0}, {0, 5}, {0, -5}};
static const double T1_TARGET[3][3] = {{0, 0, 800}, {100, 0, 800}, {0, 100, 800}};
static const double T1_PAPER[5][3] = {{0.628, 0.695, 0.555}, {0.514, 0.407, 0.516},
                                      {0.7, 0.779, 0.709},   {1.337, 1.265, 1.17},
                                      {0.337, 0.365, 0.258}};
static const double T2_PAPER_MM[5][3] = {{1.135, 1.629, 1.823}, {0.931, 1.123, 1.335},
                                         {1.571, 2.009, 2.202}, {5.604, 7.918, 5.149},
                                         {0.590, 0.687, 0.819}};
static const double T2_PAPER_DEG[5][3][2] = {
    {{0.073, 0.847}, {0.759, 0.815}, {0.555, 0.536}}, {{0.804, 0.782}, {0.906, 0.816}, {0.504, 0.551}},
    {{0.821, 0.889}, {0.763, 0.893}, {0.515, 0.558}}, {{1.189, 1.187}, {1.249, 1.216}, {0.654, 0.604}},
    {{0.573, 0.511}, {0.477, 0.659}, {0.472, 0.485}}};

typedef struct {
  double Lv[3], Mv[3], P[3], S[3], T[3];
} config_t;

static config_t CONF[3] = {
    {{1, 1, 0}, {-1, 1, 0}, {0, 0, 800}, {100, 100, 800}, {-100, 100, 800}},
    {{1, 1, 0}, {-1, 1, -1}, {0, 0, 800}, {100, 100, 800}, {-100, 100, 700}},
    {{1, 1, 1}, {-1, 1, -1}, {0, 0, 800}, {100, 100, 900}, {-100, 100, 700}}};

static struct {
  int seeds, steps;
  double k2, start_offset, line_sep;
  int json, center_true, delay;
} opt = {10, 1000, 0.0, 0.0, 100.0, 0, 1, 0};

static const double SIGMA = 0.005 / 8.0, DT = 0.1;

/* splitmix64 + Box-Muller */
typedef struct {
  uint64_t s;
  int has;
  double spare;
} rng_t;
static uint64_t rnext(rng_t *r) {
  uint64_t z = (r->s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
static double runif(rng_t *r) { return ((rnext(r) >> 11) + 0.5) * (1.0 / 9007199254740992.0); }
static double rgauss(rng_t *r) {
  if (r->has) {
    r->has = 0;
    return r->spare;
  }
  double u1 = runif(r), u2 = runif(r), m = sqrt(-2 * log(u1));
  r->spare = m * sin(2 * M_PI * u2);
  r->has = 1;
  return m * cos(2 * M_PI * u2);
}

static void rig_make(vs_rig_t *rig, double baseline, double rot_rad) {
  for (int i = 0; i < 2; i++) {
    double sgn = i == 0 ? -1 : 1; /* camera 0 at -x, camera 1 at +x */
    double c[3] = {sgn * baseline / 2, 0, 0};
    double a = -sgn * rot_rad; /* positive: axis turned toward the other camera */
    /* rows x_i, y_i, z_i: rotation about the camera (= world) y axis */
    double R[9] = {cos(a), 0, -sin(a), 0, 1, 0, sin(a), 0, cos(a)};
    int rc = vs_camera_init_unit(&rig->cam[i], c, R);
    if (rc != 0) {
      fprintf(stderr, "paper-tables: camera %d (baseline %g mm, rotation %g rad): %s\n", i,
              baseline, rot_rad, vs_strerror(rc));
      exit(1);
    }
  }
}

/* The rotation of the angular velocity w (rad/s) over DT. */
static void turn_dt(double R[9], const double w[3]) {
  double r[3] = {w[0] * DT, w[1] * DT, w[2] * DT};
  he_so3_exp(R, r);
}
static void move_point(double X[3], const vs_twist_t *tw) {
  double R[9], d[3];
  turn_dt(R, tw->w);
  for (int i = 0; i < 3; i++) d[i] = X[i] - tw->a[i];
  for (int i = 0; i < 3; i++)
    X[i] = tw->a[i] + R[3 * i] * d[0] + R[3 * i + 1] * d[1] + R[3 * i + 2] * d[2] + DT * tw->u[i];
}
static void move_dir(double V[3], const vs_twist_t *tw) {
  double R[9], d[3] = {V[0], V[1], V[2]};
  turn_dt(R, tw->w);
  for (int i = 0; i < 3; i++) V[i] = R[3 * i] * d[0] + R[3 * i + 1] * d[1] + R[3 * i + 2] * d[2];
}

static int observe_pt(vs_point_obs_t *o, const vs_rig_t *rig, const double X[3], rng_t *r) {
  for (int i = 0; i < 2; i++) {
    if (vs_project_point(o->x[i], NULL, &rig->cam[i], X)) return -1;
    o->x[i][0] += SIGMA * rgauss(r);
    o->x[i][1] += SIGMA * rgauss(r);
  }
  return 0;
}
static int observe_line(vs_line_obs_t *o, const vs_rig_t *rig, const double Ld[3], const double Lv[3], rng_t *r) {
  double Y[3] = {Ld[0] + opt.line_sep * Lv[0], Ld[1] + opt.line_sep * Lv[1], Ld[2] + opt.line_sep * Lv[2]};
  vs_point_obs_t a, b;
  if (observe_pt(&a, rig, Ld, r) || observe_pt(&b, rig, Y, r)) return -1;
  for (int i = 0; i < 2; i++)
    if (vs_line_from_points(o->l[i], a.x[i], b.x[i])) return -1;
  return 0;
}

static double params_fail(const char *what) {
  fprintf(stderr, "paper-tables: %s\n", what);
  exit(1);
}

static vs_skill_t *make_skill(vs_skill_kind_t k, const vs_rig_t *cal) {
  vs_skill_params_t p;
  vs_skill_params_default(&p);
  p.k1 = 1;
  p.k2 = opt.k2;
  p.k3 = p.k4 = 1;
  p.v_max = 1e4;
  p.w_max = 100;
  p.z_max = 1e6;
  p.cond_max = 1e12;
  p.center = VS_CENTER_LINE_PT;
  int err;
  vs_skill_t *s = vs_skill_create(k, cal, &p, &err);
  if (!s) params_fail(vs_strerror(err));
  return s;
}

/* Table 1 cell, one seed: RMS of |S - P| over the steps */
static double run_t1(const vs_rig_t *tru, const vs_rig_t *cal, const double P[3], uint64_t seed, int *fails) {
  rng_t r = {seed, 0, 0};
  vs_skill_t *s = make_skill(VS_SKILL_POSITION, cal);
  double S[3] = {P[0] + opt.start_offset, P[1], P[2]};
  double sum = 0;
  vs_twist_t prev;
  int have = 0;
  for (int n = 0; n < opt.steps; n++) {
    vs_obs_t o = {0};
    memset(&o, 0, sizeof o);
    observe_pt(&o.target[0], tru, P, &r);
    observe_pt(&o.tool, tru, S, &r);
    vs_skill_out_t out;
    if (vs_skill_step(&out, NULL, s, &o, have ? &prev : NULL, DT)) (*fails)++;
    vs_twist_t act = out.twist;
    if (opt.delay) { /* the robot executes the previous command (one-step delay) */
      act = have ? prev : (vs_twist_t){{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
    }
    move_point(S, &act);
    prev = out.twist;
    have = 1;
    double d[3] = {S[0] - P[0], S[1] - P[1], S[2] - P[2]};
    sum += d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
  }
  vs_skill_destroy(s);
  return sqrt(sum / opt.steps);
}

static double angle_deg(const double a[3], const double b[3]) {
  double c[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  double sn = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
  double cs = fabs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2]); /* angle between lines */
  return atan2(sn, cs) * 180 / M_PI;
}

static void unit(double v[3]) {
  double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  for (int i = 0; i < 3; i++) v[i] /= n;
}

/* Table 2 cell, one seed */
static void run_t2(double res[3], const vs_rig_t *tru, const vs_rig_t *cal, const config_t *cf,
                   uint64_t seed, int *fails) {
  rng_t r = {seed, 0, 0};
  vs_skill_t *s = make_skill(VS_SKILL_POSE, cal);
  double X[3], Lv[3], Mv[3], PS[3], PT[3];
  for (int i = 0; i < 3; i++) {
    X[i] = cf->P[i] + (i == 0 ? opt.start_offset : 0);
    Lv[i] = cf->Lv[i];
    Mv[i] = cf->Mv[i];
    PS[i] = cf->S[i] - cf->P[i];
    PT[i] = cf->T[i] - cf->P[i];
  }
  unit(Lv);
  unit(Mv);
  double sum = 0, sa = 0, sb = 0;
  vs_twist_t prev;
  int have = 0;
  for (int n = 0; n < opt.steps; n++) {
    vs_obs_t o = {0};
    memset(&o, 0, sizeof o);
    observe_pt(&o.target[0], tru, cf->P, &r);
    observe_pt(&o.target[1], tru, cf->S, &r);
    observe_pt(&o.target[2], tru, cf->T, &r);
    observe_pt(&o.line_pt[0], tru, X, &r);
    o.line_pt[1] = o.line_pt[0];
    observe_line(&o.line[0], tru, X, Lv, &r);
    observe_line(&o.line[1], tru, X, Mv, &r);
    vs_skill_out_t out;
    if (vs_skill_step(&out, NULL, s, &o, have ? &prev : NULL, DT)) (*fails)++;
    vs_twist_t act = out.twist;
    if (opt.delay) /* the robot executes the previous command (one-step delay) */
      act = have ? prev : (vs_twist_t){{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
    if (opt.center_true) /* the robot's tool frame is at the true L_d (App. B's assumption) */
      memcpy(act.a, X, sizeof act.a);
    move_point(X, &act);
    move_dir(Lv, &act);
    move_dir(Mv, &act);
    prev = out.twist;
    have = 1;
    double d[3] = {X[0] - cf->P[0], X[1] - cf->P[1], X[2] - cf->P[2]};
    sum += d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    double a = angle_deg(Lv, PS), b = angle_deg(Mv, PT);
    sa += a * a;
    sb += b * b;
  }
  vs_skill_destroy(s);
  res[0] = sqrt(sum / opt.steps);
  res[1] = sqrt(sa / opt.steps);
  res[2] = sqrt(sb / opt.steps);
}

static void mean_sd(double *m, double *sd, const double *v, int n) {
  double s = 0, q = 0;
  for (int i = 0; i < n; i++) s += v[i];
  *m = s / n;
  for (int i = 0; i < n; i++) q += (v[i] - *m) * (v[i] - *m);
  *sd = n > 1 ? sqrt(q / (n - 1)) : 0;
}

/* An option's value: a whole number in [lo, hi] or a number in [lo, hi], else exit with msg. */
static int int_arg(const char *text, int lo, int hi, const char *msg) {
  char *end;
  int v = (int)strtol(text, &end, 10);
  if (*end || v < lo || v > hi) params_fail(msg);
  return v;
}
static double num_arg(const char *text, double lo, double hi, const char *msg) {
  char *end;
  double v = strtod(text, &end);
  if (*end || !(v >= lo && v <= hi)) params_fail(msg);
  return v;
}

static void row_b_arg(const char *text) {
  if (!strcmp(text, "lc")) return;
  if (strcmp(text, "cl")) params_fail("--row-b: 'lc' or 'cl'");
  config_t b = {{1, 1, 1}, {-1, 1, 0}, {0, 0, 800}, {100, 100, 900}, {-100, 100, 800}};
  CONF[1] = b;
}

static void center_arg(const char *text) {
  if (!strcmp(text, "true")) opt.center_true = 1;
  else if (!strcmp(text, "estimate")) opt.center_true = 0;
  else params_fail("--center: 'true' or 'estimate'");
}

/* Fills opt; returns -1 to go on, or the exit code. */
static int parse_args(int argc, char **argv) {
  static struct option lo[] = {{"seeds", required_argument, 0, 's'}, {"k2", required_argument, 0, 'k'},
                               {"steps", required_argument, 0, 'n'}, {"start-offset", required_argument, 0, 'o'},
                               {"row-b", required_argument, 0, 'b'}, {"line-sep", required_argument, 0, 'l'},
                               {"json", no_argument, 0, 'j'},        {"help", no_argument, 0, 'h'},
                               {"center", required_argument, 0, 'c'}, {"delay", no_argument, 0, 'd'},
                               {0, 0, 0, 0}};
  int c;
  while ((c = getopt_long(argc, argv, "h", lo, NULL)) != -1) {
    switch (c) {
      case 's': opt.seeds = int_arg(optarg, 1, 10000, "--seeds: an integer 1..10000"); break;
      case 'n': opt.steps = int_arg(optarg, 1, 1000000, "--steps: an integer 1..1000000"); break;
      case 'k': opt.k2 = num_arg(optarg, 0, 10, "--k2: a number in [0, 10]"); break;
      case 'o': opt.start_offset = num_arg(optarg, -200, 200, "--start-offset: mm in [-200, 200]"); break;
      case 'l': opt.line_sep = num_arg(optarg, 5, 500, "--line-sep: mm in [5, 500]"); break;
      case 'b': row_b_arg(optarg); break;
      case 'c': center_arg(optarg); break;
      case 'd': opt.delay = 1; break;
      case 'j': opt.json = 1; break;
      case 'h': fputs(HELP, stdout); return 0;
      default: fputs(HELP, stderr); return 2;
    }
  }
  if (optind < argc) {
    fprintf(stderr, "paper-tables: unexpected argument '%s'\n", argv[optind]);
    return 2;
  }
  return -1;
}

typedef struct {
  double t1[5][3][2];  /* row, target: mean, sd of the RMS error, mm */
  double t2[5][3][6];  /* row, config: mean, sd (mm), mean L, M angle (deg), sd L, M angle */
  int fails;           /* control cycles that returned an error */
} tables_t;

/* One row of both tables; v holds 3 * opt.seeds doubles. */
static void tables_row(tables_t *tb, int row, const vs_rig_t *cal, double *v) {
  vs_rig_t tru;
  rig_make(&tru, 300 + ROWS[row][0], ROWS[row][1] * M_PI / 180);
  for (int t = 0; t < 3; t++) {
    for (int k = 0; k < opt.seeds; k++) v[k] = run_t1(&tru, cal, T1_TARGET[t], 1000 + k, &tb->fails);
    mean_sd(&tb->t1[row][t][0], &tb->t1[row][t][1], v, opt.seeds);
  }
  for (int cfi = 0; cfi < 3; cfi++) {
    double *va = v + opt.seeds, *vb = v + 2 * opt.seeds, *cell = tb->t2[row][cfi];
    for (int k = 0; k < opt.seeds; k++) {
      double res[3];
      run_t2(res, &tru, cal, &CONF[cfi], 2000 + k, &tb->fails);
      v[k] = res[0];
      va[k] = res[1];
      vb[k] = res[2];
    }
    mean_sd(&cell[0], &cell[1], v, opt.seeds);
    mean_sd(&cell[2], &cell[4], va, opt.seeds);
    mean_sd(&cell[3], &cell[5], vb, opt.seeds);
  }
}

static const char *CONFIG_NAMES = "ABC";

static void print_json(const tables_t *tb) {
  printf("{\"k2\": %g, \"seeds\": %d, \"failed_cycles\": %d, \"table1\": [", opt.k2, opt.seeds,
         tb->fails);
  for (int row = 0, first = 1; row < 5; row++)
    for (int t = 0; t < 3; t++, first = 0)
      printf("%s{\"baseline_mm\": %g, \"rotation_deg\": %g, \"target\": [%g, %g, %g], \"rms_mm\": %.4f, "
             "\"sd_mm\": %.4f, \"paper_mm\": %g}",
             first ? "" : ", ", ROWS[row][0], ROWS[row][1], T1_TARGET[t][0], T1_TARGET[t][1],
             T1_TARGET[t][2], tb->t1[row][t][0], tb->t1[row][t][1], T1_PAPER[row][t]);
  printf("], \"table2\": [");
  for (int row = 0, first = 1; row < 5; row++)
    for (int k = 0; k < 3; k++, first = 0) {
      const double *c = tb->t2[row][k];
      printf("%s{\"baseline_mm\": %g, \"rotation_deg\": %g, \"config\": \"%c\", \"rms_mm\": %.4f, "
             "\"sd_mm\": %.4f, \"rms_deg\": [%.4f, %.4f], \"paper_mm\": %g, \"paper_deg\": [%g, %g]}",
             first ? "" : ", ", ROWS[row][0], ROWS[row][1], CONFIG_NAMES[k], c[0], c[1], c[2], c[3],
             T2_PAPER_MM[row][k], T2_PAPER_DEG[row][k][0], T2_PAPER_DEG[row][k][1]);
    }
  printf("]}\n");
}

static void print_text(const tables_t *tb) {
  printf("Table 1: RMS 3-D position error, mm (ours mean +- sd over %d seeds | report | ratio), k2 = %g\n",
         opt.seeds, opt.k2);
  printf("%8s %8s | %-30s | %-30s | %-30s\n", "baseline", "rotation", "(0, 0, 800)", "(100, 0, 800)", "(0, 100, 800)");
  for (int row = 0; row < 5; row++) {
    printf("%8g %8g", ROWS[row][0], ROWS[row][1]);
    for (int t = 0; t < 3; t++)
      printf(" | %6.3f +- %5.3f  %6.3f  x%4.2f", tb->t1[row][t][0], tb->t1[row][t][1], T1_PAPER[row][t],
             tb->t1[row][t][0] / T1_PAPER[row][t]);
    printf("\n");
  }
  printf("\nTable 2: RMS position error, mm, and RMS angle errors L, M, deg (ours | report | ratio)\n");
  for (int k = 0; k < 3; k++) {
    printf("config %c\n", CONFIG_NAMES[k]);
    for (int row = 0; row < 5; row++) {
      const double *c = tb->t2[row][k];
      const double *deg = T2_PAPER_DEG[row][k];
      printf("%8g %8g | %6.3f +- %5.3f  %6.3f  x%4.2f | L %5.3f %5.3f x%4.2f | M %5.3f %5.3f x%4.2f\n",
             ROWS[row][0], ROWS[row][1], c[0], c[1], T2_PAPER_MM[row][k], c[0] / T2_PAPER_MM[row][k],
             c[2], deg[0], c[2] / deg[0], c[3], deg[1], c[3] / deg[1]);
    }
  }
  if (tb->fails) printf("\n%d control cycles returned an error (zero twist)\n", tb->fails);
}

int main(int argc, char **argv) {
  int rc = parse_args(argc, argv);
  if (rc >= 0) return rc;
  vs_rig_t cal;
  rig_make(&cal, 300, 0);
  static tables_t tb;
  double *v = malloc(sizeof(double) * 3 * (size_t)opt.seeds);
  if (!v) return 1;
  for (int row = 0; row < 5; row++) tables_row(&tb, row, &cal, v);
  free(v);
  if (opt.json) print_json(&tb);
  else print_text(&tb);
  return 0;
}
