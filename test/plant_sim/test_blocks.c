/* Unit tests of sim_blocks (in-process, sim time, no LCM): blocks settling on the table and on
 * each other, toppling, grasping by friction while the palm moves, releasing, closing on
 * nothing, and the scene file's errors. Physics at config/plant.ini's sim.physics_hz. */
#include "check_main.h"
#include <math.h>
#include <ode/ode.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "he/log.h"
#include "sim_arm.h"
#include "sim_blocks.h"
#include "sim_config.h"

void he_check_setup(void)
{
  he_log_init("test_blocks", HE_LOG_WARN);
}

#define TABLE_Z 40.0
#define CUBE 40.0
#define MASS 0.05

static dWorldID world;
static double dt;
static int ode_messages;   /* ODE's warnings (an LCP the solver failed on) in this test */

static void count_message(int num, const char *msg, va_list ap)
{
  fprintf(stderr, "ODE message %d: ", num);
  vfprintf(stderr, msg, ap);
  fputc('\n', stderr);
  ode_messages++;
}

static void world_setup(void)
{
  sim_config_t c;
  char err[512];
  ck_assert_msg(sim_config_load(&c, "config/plant.ini", NULL, 0, err, sizeof err) == 0, "%s", err);
  dt = 1.0 / c.physics_hz;
  dInitODE2(0);
  dSetMessageHandler(count_message);
  world = dWorldCreate();
  dWorldSetGravity(world, 0, 0, -c.gravity_mmps2 * 1e-3);
  dWorldSetERP(world, 0.2);
  dWorldSetCFM(world, 1e-10);
}

static void world_teardown(void)
{
  dWorldDestroy(world);
  dCloseODE();
}

static void scene_init(sim_blocks_scene_t *s)
{
  memset(s, 0, sizeof *s);
  s->table_z_mm = TABLE_Z;
  s->table_mu = 0.5;
}

/* Adds a CUBE mm block of MASS kg with its bottom-face centre at (x, y, z), yaw 0. */
static void scene_add(sim_blocks_scene_t *s, const char *name, double x, double y, double z)
{
  sim_block_params_t *p = &s->block[s->nblocks++];
  memset(p, 0, sizeof *p);
  snprintf(p->name, sizeof p->name, "%s", name);
  for (int k = 0; k < 3; k++) p->size_mm[k] = CUBE;
  p->mass_kg = MASS;
  p->mu = 0.5;
  sim_v3_set(p->origin_mm, x, y, z);
}

/* The end of a physics test: the solver never complained. */
static void done(sim_blocks_t *b)
{
  sim_blocks_destroy(b);
  ck_assert_msg(ode_messages == 0, "ODE reported %d problems (stderr)", ode_messages);
}

static void run(sim_blocks_t *b, double dur_s)
{
  for (int n = (int)lround(dur_s / dt); n > 0; n--) sim_blocks_step(b, dt);
}

static double speed(const sim_blocks_t *b, int i)
{
  sim_tf_t T;
  double v[3], w[3];
  sim_blocks_pose(b, i, &T, v, w);
  /* the fastest point of the block: its origin's speed plus rotation at a corner's distance */
  return sim_v3_norm(v) + sim_v3_norm(w) * CUBE;
}

/* Angle between the block's z axis and W's z, deg. */
static double tilt_deg(const sim_blocks_t *b, int i)
{
  sim_tf_t T;
  sim_blocks_pose(b, i, &T, NULL, NULL);
  return acos(fmin(1, T.R[8])) * 180 / M_PI;
}

static sim_tf_t pose(const sim_blocks_t *b, int i)
{
  sim_tf_t T;
  sim_blocks_pose(b, i, &T, NULL, NULL);
  return T;
}

/* ---------------- settling ---------------- */

START_TEST(test_blocks__dropped_block_settles_on_table)
{
  sim_blocks_scene_t s;
  scene_init(&s);
  scene_add(&s, "a", 350, 0, TABLE_Z + 5);
  sim_blocks_t *b = sim_blocks_create(world, &s, NULL, NULL);
  ck_assert_ptr_nonnull(b);
  run(b, 1.0);
  sim_tf_t T0 = pose(b, 0);
  ck_assert_msg(fabs(T0.p[2] - TABLE_Z) < 0.1, "bottom at %.4f mm, table %.1f", T0.p[2], TABLE_Z);
  /* at rest from 1 s on, and it stays */
  double vmax = 0;
  for (int n = 0; n < (int)lround(1.0 / dt); n++) {
    sim_blocks_step(b, dt);
    vmax = fmax(vmax, speed(b, 0));
  }
  sim_tf_t T1 = pose(b, 0);
  double d[3];
  sim_v3_sub(T1.p, T0.p, d);
  printf("dropped block: bottom %.5f mm above the table, max speed %.5f mm/s, drift %.5f mm\n",
         T1.p[2] - TABLE_Z, vmax, sim_v3_norm(d));
  ck_assert_msg(vmax < 0.1, "still moving at %.4f mm/s after 1 s", vmax);
  ck_assert_msg(fabs(T1.p[2] - TABLE_Z) < 0.1 && sim_v3_norm(d) < 0.1, "drifted %.4f mm", sim_v3_norm(d));
  ck_assert_msg(tilt_deg(b, 0) < 0.1, "tilted %.3f deg", tilt_deg(b, 0));
  done(b);
}
END_TEST

START_TEST(test_blocks__aligned_block_settles_where_released)
{
  sim_blocks_scene_t s;
  scene_init(&s);
  scene_add(&s, "base", 350, 0, TABLE_Z);
  scene_add(&s, "top", 350, 0, TABLE_Z + CUBE + 2);   /* let go 2 mm above */
  sim_blocks_t *b = sim_blocks_create(world, &s, NULL, NULL);
  ck_assert_ptr_nonnull(b);
  run(b, 2.0);
  sim_tf_t T = pose(b, 1);
  double e[3] = {T.p[0] - 350, T.p[1], T.p[2] - (TABLE_Z + CUBE)};
  printf("aligned stack: top block %.4f mm from where it was let go (on the base), tilt %.4f deg, speed %.5f mm/s\n",
         sim_v3_norm(e), tilt_deg(b, 1), speed(b, 1));
  ck_assert_msg(sim_v3_norm(e) < 1, "top block %.3f mm off", sim_v3_norm(e));
  ck_assert_msg(tilt_deg(b, 1) < 1 && speed(b, 1) < 0.1, "top block not at rest");
  done(b);
}
END_TEST

/* The upper block shifted along x so that overhang (a fraction of its width) hangs over the
 * lower one's edge: returns its tilt (deg) and its bottom's height above the lower block's top
 * (mm) after 2 s. */
static void overhang_run(double overhang, double *tilt, double *dz)
{
  sim_blocks_scene_t s;
  scene_init(&s);
  scene_add(&s, "base", 350, 0, TABLE_Z);
  scene_add(&s, "top", 350 + overhang * CUBE, 0, TABLE_Z + CUBE + 0.5);
  sim_blocks_t *b = sim_blocks_create(world, &s, NULL, NULL);
  ck_assert_ptr_nonnull(b);
  run(b, 2.0);
  *tilt = tilt_deg(b, 1);
  *dz = pose(b, 1).p[2] - (TABLE_Z + CUBE);
  ck_assert_msg(tilt_deg(b, 0) < 30, "the lower block tipped over too");
  done(b);
}

START_TEST(test_blocks__block_past_the_edge_topples)
{
  /* 60 % over the edge: its centre 4 mm beyond the edge of the one below */
  double tilt, dz;
  overhang_run(0.6, &tilt, &dz);
  printf("60 %% over the edge: tilt %.1f deg, bottom %.1f mm from the lower top\n", tilt, dz);
  ck_assert_msg(tilt > 30 || dz < -5, "stayed: tilt %.2f deg, dz %.2f mm", tilt, dz);
  /* 40 % over the edge: its centre still 4 mm inside: it stays */
  overhang_run(0.4, &tilt, &dz);
  printf("40 %% over the edge: tilt %.3f deg, bottom %.3f mm from the lower top\n", tilt, dz);
  ck_assert_msg(tilt < 1 && fabs(dz) < 0.5, "fell: tilt %.2f deg, dz %.2f mm", tilt, dz);
}
END_TEST

/* ---------------- gripper ---------------- */

/* Moves the palm from its pose to p (mm, same rotation) over dur_s (cosine profile), calling
 * watch after each step when not NULL. */
static void palm_move(sim_blocks_t *b, const double p[3], double dur_s,
                      void (*watch)(sim_blocks_t *, void *), void *user)
{
  sim_gripper_state_t st;
  sim_tf_t T0, T;
  sim_blocks_gripper(b, &st, &T0);
  T = T0;
  int n = (int)lround(dur_s / dt);
  for (int k = 1; k <= n; k++) {
    double u = (1 - cos(M_PI * k / n)) / 2;
    for (int j = 0; j < 3; j++) T.p[j] = T0.p[j] + u * (p[j] - T0.p[j]);
    sim_blocks_palm(b, &T);
    sim_blocks_step(b, dt);
    if (watch) watch(b, user);
  }
}

/* Closes or opens and steps until the fingers are at rest (at most 5 s); returns the state. */
static sim_gripper_state_t grip(sim_blocks_t *b, bool close)
{
  sim_gripper_state_t st;
  sim_blocks_grip(b, close);
  for (int n = 0; n < (int)lround(5 / dt); n++) {
    sim_blocks_step(b, dt);
    sim_blocks_gripper(b, &st, NULL);
    if (close ? st.closed : n * dt > 0.05 && st.width_mm > 79.99) break;
  }
  run(b, 0.2);
  sim_blocks_gripper(b, &st, NULL);
  return st;
}

static sim_tf_t palm_at(double x, double y, double z)
{
  sim_tf_t T;
  sim_tf_identity(&T);
  sim_v3_set(T.p, x, y, z);
  return T;
}

/* The block's origin in the palm frame G. */
static void block_in_palm(sim_blocks_t *b, int i, double p_G[3])
{
  sim_gripper_state_t st;
  sim_tf_t G, B;
  sim_blocks_gripper(b, &st, &G);
  sim_blocks_pose(b, i, &B, NULL, NULL);
  double d[3], Rt[9];
  sim_v3_sub(B.p, G.p, d);
  for (int r = 0; r < 3; r++)
    for (int c = 0; c < 3; c++) Rt[3 * r + c] = G.R[3 * c + r];
  sim_m3_mulv(Rt, d, p_G);
}

typedef struct {
  double p0_G[3];   /* the block in G at the grasp */
  double worst_mm;
  int lost;         /* steps the gripper reported holding no block */
} follow_t;

static void watch_follow(sim_blocks_t *b, void *user)
{
  follow_t *f = user;
  double p[3], d[3];
  sim_gripper_state_t st;
  block_in_palm(b, 0, p);
  sim_v3_sub(p, f->p0_G, d);
  f->worst_mm = fmax(f->worst_mm, sim_v3_norm(d));
  sim_blocks_gripper(b, &st, NULL);
  if (st.holding != 0) f->lost++;
}

/* Where the block lies relative to the open gripper: centred and square, turned, off-centre. */
static const struct {
  double dx, dy, yaw_deg;
} placement[] = {{0, 0, 0}, {0, 0, 20}, {8, 0, 0}, {0, -12, 5}, {5, 0, -10}};

/* The palm down over block 0 (fingertips 10 mm above the table), then closed on it. */
static sim_gripper_state_t grasp_block0(sim_blocks_t *b, const double at[2])
{
  run(b, 0.5);
  double down[3] = {at[0], at[1], TABLE_Z + 10};
  palm_move(b, down, 1.5, NULL, NULL);
  sim_gripper_state_t st = grip(b, true);
  ck_assert_msg(st.closed && st.holding == 0, "closed %d holding %d", st.closed, st.holding);
  ck_assert_msg(fabs(st.width_mm - CUBE) < 0.5, "width %.3f mm on a %.0f mm block", st.width_mm, CUBE);
  return st;
}

START_TEST(test_blocks__grasp_holds_while_the_palm_moves)
{
  sim_blocks_scene_t s;
  scene_init(&s);
  scene_add(&s, "a", 350 + placement[_i].dx, placement[_i].dy, TABLE_Z);
  s.block[0].yaw_deg = placement[_i].yaw_deg;
  sim_gripper_params_t g;
  sim_gripper_defaults(&g);
  sim_tf_t G0 = palm_at(350, 0, TABLE_Z + 80);
  sim_blocks_t *b = sim_blocks_create(world, &s, &g, &G0);
  ck_assert_ptr_nonnull(b);
  sim_gripper_state_t st = grasp_block0(b, (double[2]){350, 0});
  follow_t f = {.worst_mm = 0};
  block_in_palm(b, 0, f.p0_G);
  double up[3] = {350, 0, TABLE_Z + 110}, side[3] = {250, 0, TABLE_Z + 110};
  palm_move(b, up, 2.0, watch_follow, &f);
  palm_move(b, side, 2.0, watch_follow, &f);
  run(b, 0.5);
  watch_follow(b, &f);
  sim_tf_t R = pose(b, 0);
  printf("grasp %d: width %.3f mm, the block followed the palm within %.4f mm over the lift and move\n",
         _i, st.width_mm, f.worst_mm);
  ck_assert_msg(f.worst_mm < 2, "the block slipped %.3f mm in the fingers", f.worst_mm);
  ck_assert_int_eq(f.lost, 0);
  ck_assert_msg(R.p[2] > TABLE_Z + 99 && R.p[0] < 262, "not carried: at (%.1f, %.1f, %.1f)", R.p[0],
                R.p[1], R.p[2]);
  /* open: it falls 100 mm and settles on the table under where it was let go (a block held a
   * little off its centre hangs a little tilted in the pads and may skid as it lands) */
  st = grip(b, false);
  ck_assert_int_eq(st.holding, -1);
  run(b, 2.0);
  sim_tf_t T = pose(b, 0);
  double v = speed(b, 0), c_up[3] = {0, 0, CUBE / 2}, c[3];
  sim_tf_apply(&T, c_up, c);
  printf("released %d: centre %.4f mm above the table, %.3f mm beside where it was let go, speed %.5f mm/s\n",
         _i, c[2] - TABLE_Z, hypot(c[0] - R.p[0], c[1] - R.p[1]), v);
  ck_assert_msg(hypot(c[0] - R.p[0], c[1] - R.p[1]) < 5, "landed (%.1f, %.1f), let go at (%.1f, %.1f)",
                c[0], c[1], R.p[0], R.p[1]);
  /* resting on one of its faces: its centre half a cube above the table */
  ck_assert_msg(fabs(c[2] - TABLE_Z - CUBE / 2) < 0.1 && v < 0.1, "not at rest: centre z %.3f, %.4f mm/s",
                c[2], v);
  done(b);
}
END_TEST

START_TEST(test_blocks__gripper_stacks_a_block)
{
  sim_blocks_scene_t s;
  scene_init(&s);
  scene_add(&s, "a", 350, 0, TABLE_Z);
  scene_add(&s, "base", 350, -100, TABLE_Z);
  sim_gripper_params_t g;
  sim_gripper_defaults(&g);
  sim_tf_t G0 = palm_at(350, 0, TABLE_Z + 80);
  sim_blocks_t *b = sim_blocks_create(world, &s, &g, &G0);
  ck_assert_ptr_nonnull(b);
  grasp_block0(b, (double[2]){350, 0});
  double up[3] = {350, 0, TABLE_Z + 100}, over[3] = {350, -100, TABLE_Z + 100};
  double onto[3] = {350, -100, TABLE_Z + CUBE + 10 + 2};   /* the held block 2 mm above the base */
  palm_move(b, up, 1.5, NULL, NULL);
  palm_move(b, over, 1.5, NULL, NULL);
  palm_move(b, onto, 1.5, NULL, NULL);
  run(b, 0.3);
  sim_tf_t R = pose(b, 0);
  sim_gripper_state_t st = grip(b, false);
  ck_assert_int_eq(st.holding, -1);
  double away[3] = {350, -100, TABLE_Z + 150};
  palm_move(b, away, 1.0, NULL, NULL);
  run(b, 1.0);
  sim_tf_t T = pose(b, 0), B = pose(b, 1);
  double dxy = hypot(T.p[0] - R.p[0], T.p[1] - R.p[1]);
  printf("stacked: %.4f mm beside where it was let go, bottom %.4f mm above the base's top, tilt %.4f deg\n",
         dxy, T.p[2] - (B.p[2] + CUBE), tilt_deg(b, 0));
  ck_assert_msg(dxy < 1 && fabs(T.p[2] - (B.p[2] + CUBE)) < 0.1, "moved %.3f mm, dz %.3f mm", dxy,
                T.p[2] - (B.p[2] + CUBE));
  ck_assert_msg(tilt_deg(b, 0) < 1 && speed(b, 0) < 0.1 && speed(b, 1) < 0.1, "the stack is not at rest");
  done(b);
}
END_TEST

START_TEST(test_blocks__closing_on_nothing_holds_nothing)
{
  sim_blocks_scene_t s;
  scene_init(&s);
  scene_add(&s, "a", 390, 0, TABLE_Z);   /* 10 mm in front of the fingers, not between them */
  sim_gripper_params_t g;
  sim_gripper_defaults(&g);
  sim_tf_t G0 = palm_at(350, 0, TABLE_Z + 10);
  sim_blocks_t *b = sim_blocks_create(world, &s, &g, &G0);
  ck_assert_ptr_nonnull(b);
  run(b, 0.5);
  sim_tf_t B0 = pose(b, 0);
  sim_gripper_state_t st = grip(b, true);
  ck_assert_msg(st.closed && st.width_mm < 0.1, "closed %d at %.3f mm", st.closed, st.width_mm);
  ck_assert_int_eq(st.holding, -1);
  double up[3] = {350, 0, TABLE_Z + 60};
  palm_move(b, up, 1.0, NULL, NULL);
  sim_blocks_gripper(b, &st, NULL);
  ck_assert_int_eq(st.holding, -1);
  sim_tf_t B1 = pose(b, 0);
  double d[3];
  sim_v3_sub(B1.p, B0.p, d);
  ck_assert_msg(sim_v3_norm(d) < 0.01, "the block moved %.4f mm", sim_v3_norm(d));
  done(b);
}
END_TEST

/* ---------------- the scene file ---------------- */

static int load_text(const char *text, char *path, size_t pathlen, sim_blocks_scene_t *s, char *err,
                     size_t errlen)
{
  snprintf(path, pathlen, "/tmp/test_blocks_%d.ini", (int)getpid());
  FILE *f = fopen(path, "w");
  ck_assert_ptr_nonnull(f);
  fputs(text, f);
  fclose(f);
  int rc = sim_blocks_load(s, path, err, errlen);
  unlink(path);
  return rc;
}

START_TEST(test_blocks__bad_scene_refused)
{
  static const struct {
    const char *text, *key;   /* a file, and the key its error must name */
  } bad[] = {
      {"[block.a]\nsize_mm = 40, -40, 40\nmass_kg = 0.05\norigin_mm = 0, 0, 0\n", "size_mm"},
      {"[block.a]\nsize_mm = 40, 40, 40\nmass_kg = 0\norigin_mm = 0, 0, 0\n", "mass_kg"},
      {"[block.a]\nsize_mm = 40, 40, 40\nmass_kg = 0.05\ncolour = red\norigin_mm = 0, 0, 0\n", "colour"},
      {"[block.a]\nsize_mm = 40, 40, 40\norigin_mm = 0, 0, 0\n", "mass_kg"},
      {"[block.a]\nsize_mm = 40, 40\nmass_kg = 0.05\norigin_mm = 0, 0, 0\n", "size_mm"},
      {"[table]\nheight_mm = 40\nshine = 1\n", "shine"},
  };
  char path[128], err[512];
  sim_blocks_scene_t s;
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    ck_assert_msg(load_text(bad[i].text, path, sizeof path, &s, err, sizeof err) != 0, "accepted: %s",
                  bad[i].text);
    const char *section = strstr(bad[i].text, "[table]") ? "[table]" : "[block.a]";
    ck_assert_msg(strstr(err, path) && strstr(err, section) && strstr(err, bad[i].key),
                  "error does not name file, section and %s: %s", bad[i].key, err);
  }
  /* an unknown section is refused; the scene's own sections are left to the scene loader */
  ck_assert_int_ne(load_text("[blok.a]\nmass_kg = 1\n", path, sizeof path, &s, err, sizeof err), 0);
  ck_assert_msg(strstr(err, "blok.a") != NULL, "%s", err);
  ck_assert_int_eq(load_text("[scene]\nbackground = 40\n[object.p]\nwidth_mm = 3\n[block.a]\n"
                             "size_mm = 40, 30, 20\nmass_kg = 0.05\norigin_mm = 1, 2, 3\nyaw_deg = 30\n",
                             path, sizeof path, &s, err, sizeof err), 0);
  ck_assert_int_eq(s.nblocks, 1);
  ck_assert(s.block[0].size_mm[1] == 30 && s.block[0].yaw_deg == 30 && s.block[0].mu == 0.5);
}
END_TEST

START_TEST(test_blocks__tower_scene_rests_on_the_table)
{
  sim_blocks_scene_t s;
  char err[512];
  ck_assert_msg(sim_blocks_load(&s, "config/scenes/tower.ini", err, sizeof err) == 0, "%s", err);
  ck_assert_int_eq(s.nblocks, 3);
  sim_blocks_t *b = sim_blocks_create(world, &s, NULL, NULL);
  ck_assert_ptr_nonnull(b);
  run(b, 1.0);
  for (int i = 0; i < s.nblocks; i++) {
    sim_tf_t T = pose(b, i);
    double d[3];
    sim_v3_sub(T.p, s.block[i].origin_mm, d);
    ck_assert_msg(fabs(T.p[2] - s.table_z_mm) < 0.1 && sim_v3_norm(d) < 0.1 && speed(b, i) < 0.1,
                  "%s not at rest where the scene puts it", s.block[i].name);
  }
  done(b);
}
END_TEST

/* The blocks and the gripper in the arm's world, stepped around the arm's dWorldStep, the palm
 * on the arm's true tool pose: the blocks rest, the arm moves as alone, the palm follows it. */
START_TEST(test_blocks__share_the_arms_world)
{
  sim_config_t c;
  sim_blocks_scene_t s;
  sim_gripper_params_t g;
  char err[512];
  ck_assert_msg(sim_config_load(&c, "config/plant.ini", NULL, 0, err, sizeof err) == 0, "%s", err);
  ck_assert_msg(sim_blocks_load(&s, "config/scenes/tower.ini", err, sizeof err) == 0, "%s", err);
  sim_gripper_defaults(&g);
  dt = 1.0 / c.physics_hz;
  sim_arm_t *arm = sim_arm_create(&c.arm);
  ck_assert_ptr_nonnull(arm);
  dSetMessageHandler(count_message);
  sim_tf_t T, G;
  sim_arm_true_tool(arm, &T, NULL, NULL);
  sim_blocks_t *b = sim_blocks_create(sim_arm_world(arm), &s, &g, &T);
  ck_assert_ptr_nonnull(b);
  double qd[SIM_NJ] = {0.2}, worst = 0;
  sim_arm_command(arm, qd);
  for (int n = 0; n < (int)lround(1.0 / dt); n++) {
    sim_arm_true_tool(arm, &T, NULL, NULL);
    sim_blocks_palm(b, &T);
    sim_blocks_prepare(b, dt);
    sim_arm_step(arm, dt);
    sim_blocks_finish(b);
    sim_gripper_state_t st;
    sim_blocks_gripper(b, &st, &G);
    double d[3];
    sim_v3_sub(G.p, T.p, d);   /* the palm is where the tool was at the start of the step */
    ck_assert_msg(sim_v3_norm(d) < 1e-9 && he_so3_angle(G.R, T.R) < 1e-9, "palm off the tool");
    sim_arm_true_tool(arm, &T, NULL, NULL);
    sim_v3_sub(G.p, T.p, d);
    worst = fmax(worst, sim_v3_norm(d));
  }
  double q[SIM_NJ];
  sim_arm_link_q(arm, q, NULL);
  printf("shared world: J1 turned %.4f rad in 1 s at 0.2 rad/s, the palm one step (at most %.4f mm) behind the tool\n",
         q[0] - c.arm.home_rad[0], worst);
  ck_assert_msg(fabs(q[0] - c.arm.home_rad[0] - 0.2) < 0.01, "J1 turned %.4f rad", q[0] - c.arm.home_rad[0]);
  ck_assert_msg(worst < 0.5, "palm %.4f mm behind the tool", worst);
  for (int i = 0; i < s.nblocks; i++) {
    sim_tf_t B = pose(b, i);
    double d[3];
    sim_v3_sub(B.p, s.block[i].origin_mm, d);
    ck_assert_msg(sim_v3_norm(d) < 0.1 && speed(b, i) < 0.1, "%s moved %.3f mm", s.block[i].name, sim_v3_norm(d));
  }
  done(b);
  sim_arm_destroy(arm);
}
END_TEST

static const he_check_opts_t world_opts = {world_setup, world_teardown, 0};
#define W (&world_opts)
static const he_check_opts_t world_loop_opts = {world_setup, world_teardown, HE_NCASES(placement)};
#define WL (&world_loop_opts)

void he_check_suites(SRunner *sr)
{
  const he_check_case_t cases[] = {
      {"blocks", "dropped_block_settles_on_table", test_blocks__dropped_block_settles_on_table, 60, W},
      {"blocks", "aligned_block_settles_where_released", test_blocks__aligned_block_settles_where_released, 60, W},
      {"blocks", "block_past_the_edge_topples", test_blocks__block_past_the_edge_topples, 60, W},
      {"blocks", "grasp_holds_while_the_palm_moves", test_blocks__grasp_holds_while_the_palm_moves, 60, WL},
      {"blocks", "gripper_stacks_a_block", test_blocks__gripper_stacks_a_block, 60, W},
      {"blocks", "closing_on_nothing_holds_nothing", test_blocks__closing_on_nothing_holds_nothing, 60, W},
      {"blocks", "bad_scene_refused", test_blocks__bad_scene_refused, 60, NULL},
      {"blocks", "tower_scene_rests_on_the_table", test_blocks__tower_scene_rests_on_the_table, 60, W},
      {"blocks", "share_the_arms_world", test_blocks__share_the_arms_world, 60, NULL},
  };
  he_check_add(sr, cases, HE_NCASES(cases));
}
