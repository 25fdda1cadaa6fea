/* Unit tests of sim_cavity in the plant's world (in-process, sim time, no LCM): the held disk of
 * config/scenes/drive_slot.ini enters its slot's pocket when aligned within the clearances and
 * jams (the arm held, SIM_TRUTH says which wall) when it is off by more than a clearance across,
 * along, or turned; the scene file's errors; a scene without cavities reports none. */
#include "check_main.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "he/log.h"
#include "sim_world.h"

void he_check_setup(void)
{
  he_log_init("test_cavity", HE_LOG_ERROR);
}

#define CFG "config/plant.ini"
#define SCENE_FILE "config/scenes/drive_slot.ini"
#define SCENE "sim.scene=" SCENE_FILE

static sim_world_t *make_world(const char *scene)
{
  const char *ov[] = {"camera.noise_sigma=0", scene};
  char err[512];
  sim_world_t *w = sim_world_create(CFG, ov, 2, err, sizeof err);
  ck_assert_msg(w != NULL, "world: %s", err);
  return w;
}

/* A STATIC offset move: the point a_mm by d_mm, the tool turned by rot_rad about it, over T s;
 * runs until the plant says done (or 3 s past T). */
static void offset(sim_world_t *w, const double a_mm[3], const double d_mm[3], const double rot_rad[3],
                   double T)
{
  static int64_t seq;
  handeye_twist_t t;
  memset(&t, 0, sizeof t);
  t.mode = HANDEYE_TWIST_T_MODE_STATIC;
  for (int k = 0; k < 3; k++) {
    t.v_mmps[k] = d_mm[k] / T;
    t.w_radps[k] = rot_rad ? rot_rad[k] / T : 0;
    t.a_mm[k] = a_mm[k];
  }
  t.granularity_s = T;
  t.seq = ++seq;
  t.utime = sim_world_utime(w);
  char why[256];
  ck_assert_int_eq(sim_world_twist(w, &t, why, sizeof why), SIM_TWIST_ACCEPTED);
  int64_t end = sim_world_time_us(w) + (int64_t)((T + 3) * 1e6);
  sim_world_advance(w);
  while (!sim_world_ctrl(w)->move_done && sim_world_time_us(w) < end) sim_world_advance(w);
}

/* The scene's cavity: its frame C in W (mouth_mm, rpy_deg). */
static sim_tf_t cavity_frame(void)
{
  sim_cavities_scene_t cs;
  char err[512];
  ck_assert_msg(sim_cavities_load(&cs, SCENE_FILE, err, sizeof err) == 0, "%s", err);
  ck_assert_int_eq(cs.ncav, 1);
  sim_tf_t C;
  double rpy[3];
  for (int k = 0; k < 3; k++) rpy[k] = cs.cav[0].rpy_deg[k] * M_PI / 180;
  sim_rpy_to_R(rpy, C.R);
  memcpy(C.p, cs.cav[0].mouth_mm, sizeof C.p);
  return C;
}

/* The middle of the disk's bottom edge (on its front face) in C. */
static void edge_mid_C(sim_world_t *w, const sim_tf_t *C, double m_C[3])
{
  const sim_scene_t *s = sim_world_scene(w);
  int i = 0;
  while (i < s->nobj && strcmp(s->obj[i].name, "tool")) i++;
  ck_assert_int_lt(i, s->nobj);
  sim_tf_t T;
  sim_world_tool_true(w, &T);
  double c[4][3], m[3], d[3];
  sim_scene_corners(s, i, &T, c);
  for (int k = 0; k < 3; k++) m[k] = (c[SIM_BL][k] + c[SIM_BR][k]) / 2;
  sim_v3_sub(m, C->p, d);
  for (int r = 0; r < 3; r++) m_C[r] = C->R[r] * d[0] + C->R[3 + r] * d[1] + C->R[6 + r] * d[2];
}

/* C's axis k times len, in W. */
static void along(const sim_tf_t *C, int k, double len, double v[3])
{
  for (int r = 0; r < 3; r++) v[r] = C->R[3 * r + k] * len;
}

/* Brings the middle of the disk's bottom edge 50 mm, then 2 mm above the mouth (along C's z),
 * off by (dx, dy) mm from its centre (the disk's front face 1.5 mm ahead of the mouth's centre),
 * turned by yaw_deg about C's z, then moves it 12 mm down C's z (10 mm into the pocket). Returns
 * how far the edge went past the mouth, mm. */
static void edge_to(sim_world_t *w, const sim_tf_t *C, const double goal[3], double yaw_deg)
{
  double m[3], d_C[3], d[3], a[3], rot[3];
  edge_mid_C(w, C, m);
  sim_v3_sub(goal, m, d_C);
  sim_m3_mulv(C->R, d_C, d);
  sim_m3_mulv(C->R, m, a);
  for (int k = 0; k < 3; k++) a[k] += C->p[k];
  along(C, 2, yaw_deg * M_PI / 180, rot);
  offset(w, a, d, rot, 3.0);
}

static double insert(sim_world_t *w, double dx, double dy, double yaw_deg)
{
  sim_tf_t C = cavity_frame();
  double m[3], d[3], high[3] = {dx + 1.5, dy, 50}, goal[3] = {dx + 1.5, dy, 2};
  edge_to(w, &C, high, yaw_deg);   /* from home over the drive's side: clear of its walls */
  edge_to(w, &C, goal, 0);
  edge_mid_C(w, &C, m);
  ck_assert_msg(fabs(m[0] - goal[0]) < 0.2 && fabs(m[1] - dy) < 0.2 && fabs(m[2] - 2) < 0.2,
                "edge above the mouth at (%.2f, %.2f, %.2f) in C", m[0], m[1], m[2]);
  ck_assert_msg(!sim_world_jammed(w, NULL), "jammed before the descent");
  sim_tf_t T;
  sim_world_tool_true(w, &T);
  along(&C, 2, -12, d);
  offset(w, T.p, d, NULL, 2.0);
  for (int i = 0; i < 50; i++) sim_world_advance(w);   /* 0.5 s more: a held arm stays */
  edge_mid_C(w, &C, m);
  return -m[2];
}

static void check_truth(sim_world_t *w, bool jammed, const char *wall)
{
  handeye_sim_truth_t m;
  sim_world_truth(w, &m, 1, -1);
  ck_assert_int_eq(m.tool_jammed, jammed);
  ck_assert_str_eq(m.tool_jam_wall, wall);
  ck_assert(jammed ? m.tool_jam_depth_mm > SIM_CAVITY_TOL_MM && m.tool_jam_depth_mm < 0.5
                   : m.tool_jam_depth_mm == 0);
}

START_TEST(test_cavity__aligned_disk_enters)
{
  /* centred, and within the clearances (3 mm along the slot, 1 mm across it, 1 deg of yaw:
   * 90 sin 1 deg = 1.6 mm of the 2 mm left across) */
  static const double cases[][3] = {{0, 0, 0}, {0.5, 2.5, 0}, {-0.5, -2.5, 0}, {0, 0, 0.8}};
  sim_world_t *w = make_world(SCENE);
  double in = insert(w, cases[_i][0], cases[_i][1], cases[_i][2]);
  printf("aligned (%.1f mm across, %.1f mm along, %.1f deg): the disk's edge %.2f mm into the "
         "pocket\n", cases[_i][0], cases[_i][1], cases[_i][2], in);
  ck_assert_msg(fabs(in - 10) < 0.5, "the disk's edge %.2f mm into the pocket, not 10 mm", in);
  ck_assert(!sim_world_jammed(w, NULL));
  check_truth(w, false, "");
  sim_world_destroy(w);
}
END_TEST

START_TEST(test_cavity__misaligned_disk_jams)
{
  /* past a clearance: along the slot (3 mm), across it (1 mm), turned (about 1.3 deg) */
  static const struct { double dx, dy, yaw; const char *wall; } cases[] = {
      {0, 3.5, 0, "slot.right"}, {0, -3.5, 0, "slot.left"}, {1.3, 0, 0, "slot.front"},
      {-1.3, 0, 0, "slot.back"}, {0, 0, 2.0, ""}};
  sim_world_t *w = make_world(SCENE);
  double in = insert(w, cases[_i].dx, cases[_i].dy, cases[_i].yaw);
  sim_cavity_contact_t jam;
  ck_assert(sim_world_jammed(w, &jam));
  printf("off by (%.1f mm across, %.1f mm along, %.1f deg): jammed on %s, %.3f mm in; the disk's "
         "edge stopped %.3f mm below the mouth\n", cases[_i].dx, cases[_i].dy, cases[_i].yaw,
         jam.wall, jam.depth_mm, in);
  if (cases[_i].wall[0]) ck_assert_str_eq(jam.wall, cases[_i].wall);
  else ck_assert(!strcmp(jam.wall, "slot.front") || !strcmp(jam.wall, "slot.back"));
  /* stopped at the wall's top: the edge no lower than the mouth by more than the braking */
  ck_assert_msg(in < 0.5, "the disk's edge went %.2f mm past the mouth", in);
  ck_assert(sim_arm_frozen(sim_world_arm(w)));
  handeye_arm_state_t a;
  sim_world_arm_state(w, &a, 1);
  ck_assert_int_eq(a.state, HANDEYE_ARM_STATE_T_STATE_FROZEN);   /* as the arm reports it */
  check_truth(w, true, jam.wall);
  sim_world_destroy(w);
}
END_TEST

static void write_file(const char *path, const char *text)
{
  FILE *f = fopen(path, "w");
  ck_assert(f != NULL);
  fputs(text, f);
  fclose(f);
}

START_TEST(test_cavity__bad_section_refused)
{
  static const struct { const char *text, *expect; } cases[] = {
      {"[cavity.a]\nsize_mm = 5, 96, 20\n", "[cavity.a] mouth_mm: required"},
      {"[cavity.a]\nmouth_mm = 1, 2, 3\n", "[cavity.a] size_mm: required"},
      {"[cavity.a]\nmouth_mm = 1, 2, 3\nsize_mm = 5, 0, 20\n", "size_mm"},
      {"[cavity.a]\nmouth_mm = 1, 2\nsize_mm = 5, 9, 20\n", "mouth_mm"},
      {"[cavity.a]\nmouth_mm = 1, 2, 3\nsize_mm = 5, 9, 20\ncolour = 3\n", "colour"},
      {"[cavity.a]\nmouth_mm = 1, 2, 3\nmouth_mm = 1, 2, 3\nsize_mm = 5, 9, 20\n", "given twice"},
  };
  char path[] = "/tmp/test_cavity_XXXXXX";
  int fd = mkstemp(path);
  ck_assert(fd >= 0);
  close(fd);
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
    write_file(path, cases[i].text);
    sim_cavities_scene_t s;
    char err[512] = "";
    ck_assert_msg(sim_cavities_load(&s, path, err, sizeof err) != 0, "accepted: %s", cases[i].text);
    ck_assert_msg(strstr(err, cases[i].expect) != NULL, "'%s' does not name '%s'", err, cases[i].expect);
  }
  /* a cavity for a tool plate the scene does not have */
  write_file(path, "[object.tool]\nattach = tool\nwidth_mm = 9\nheight_mm = 9\norigin_mm = 0,0,0\n"
                   "[cavity.a]\nmouth_mm = 1, 2, 3\nsize_mm = 5, 9, 20\ntool = disk\n");
  char set[300], err[512];
  snprintf(set, sizeof set, "sim.scene=%s", path);
  const char *ov[] = {set};
  ck_assert(sim_world_create(CFG, ov, 1, err, sizeof err) == NULL);
  ck_assert_msg(strstr(err, "[cavity.a] tool: no plate [object.disk]") != NULL, "%s", err);
  unlink(path);
}
END_TEST

START_TEST(test_cavity__scene_without_cavities_reports_none)
{
  sim_world_t *w = make_world("sim.scene=config/scene.ini");
  double d[3] = {0, 0, -60};
  sim_tf_t T;
  sim_world_tool_true(w, &T);
  offset(w, T.p, d, NULL, 2.0);   /* the disk where a pocket would be: nothing to meet */
  ck_assert(!sim_world_jammed(w, NULL));
  check_truth(w, false, "");
  sim_world_destroy(w);
}
END_TEST

static const he_check_opts_t enter_opts = {NULL, NULL, 4};
static const he_check_opts_t jam_opts = {NULL, NULL, 5};

void he_check_suites(SRunner *sr)
{
  const he_check_case_t cases[] = {
      {"cavity", "aligned_disk_enters", test_cavity__aligned_disk_enters, 60, &enter_opts},
      {"cavity", "misaligned_disk_jams", test_cavity__misaligned_disk_jams, 60, &jam_opts},
      {"cavity", "bad_section_refused", test_cavity__bad_section_refused, 30, NULL},
      {"cavity", "scene_without_cavities_reports_none", test_cavity__scene_without_cavities_reports_none, 30, NULL},
  };
  he_check_add(sr, cases, HE_NCASES(cases));
}
