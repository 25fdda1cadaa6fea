/* test_common — the shared process scaffolding: config tables, channel names, command line;
 * and the geometry core (suite geom, test_geom.c). */
#include "check_main.h"
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "he/camera_cfg.h"
#include "he/channels.h"
#include "he/config.h"
#include "he/proc.h"
#include "test_geom.h"

typedef struct {
  int rate;
  double gain;
  bool on;
  char name[8];
  double c[3];
  int mode;
} cfg_t;

static const he_cfg_entry_t table[] = {
    {"control", "rate_hz", HE_CFG_INT, 1, 20, "10", offsetof(cfg_t, rate), 0, NULL, "Hz"},
    {"control", "k1", HE_CFG_DOUBLE, 0, 10, NULL, offsetof(cfg_t, gain), 0, NULL, "1/s"},
    {"control", "enabled", HE_CFG_BOOL, 0, 0, "true", offsetof(cfg_t, on), 0, NULL, ""},
    {"control", "mode", HE_CFG_ENUM, 0, 0, "dynamic", offsetof(cfg_t, mode), 0, "dynamic|static", ""},
    {"camera0", "name", HE_CFG_STRING, 0, 0, "cam", offsetof(cfg_t, name), 8, NULL, ""},
    {"camera0", "c_mm", HE_CFG_VEC, -5000, 5000, "0,0,0", offsetof(cfg_t, c), 3, NULL, "mm"},
};
#define NT (sizeof table / sizeof table[0])

static char path[64];

static void write_file(const char *text)
{
  snprintf(path, sizeof path, "/tmp/he_cfg_%d.ini", (int)getpid());
  FILE *f = fopen(path, "w");
  ck_assert_ptr_nonnull(f);
  fputs(text, f);
  fclose(f);
}

START_TEST(test_config__loads_values_and_defaults)
{
  write_file("# comment\n[control]\nk1 = 1.5   # inline\nmode = static\n[camera0]\nc_mm = 1, 2.5 -3\n");
  cfg_t c;
  char err[256];
  ck_assert_int_eq(he_cfg_load(table, NT, &c, path, NULL, 0, NULL, NULL, err, sizeof err), 0);
  ck_assert_int_eq(c.rate, 10);
  ck_assert_double_eq(c.gain, 1.5);
  ck_assert(c.on);
  ck_assert_int_eq(c.mode, 1);
  ck_assert_str_eq(c.name, "cam");
  ck_assert_double_eq(c.c[2], -3.0);
  unlink(path);
}
END_TEST

START_TEST(test_config__errors_name_file_line_and_key)
{
  struct { const char *text, *needle; } cases[] = {
      {"[control]\nk1 = 1\nrate_hz = 400\n", ":3: [control] rate_hz: 400 is above the maximum 20"},
      {"[control]\nk1 = abc\n", ":2: [control] k1: 'abc' is not a finite number"},
      {"[control]\nk1 = nan\n", ":2: [control] k1"},
      {"[control]\nk1 = 1\nbogus = 2\n", ":3: [control] bogus: unknown key"},
      {"[nope]\nx = 1\n", ":2: [nope] x: unknown section"},
      {"[control]\nk1 = 1\nk1 = 2\n", ":3: [control] k1: given twice"},
      {"[control]\nk1 = 1\n[camera0]\nc_mm = 1,2\n", ":4: [camera0] c_mm"},
      {"[control]\nk1 = 1\nmode = fast\n", "'fast' is not one of dynamic|static"},
      {"[control]\nrate_hz = 5\n", "[control] k1: required key is missing"},
      {"k1 = 1\n", ":1: key 'k1' before any [section]"},
      {"[control\n", ":1: malformed section header"},
      {"[control]\nk1 = 1\n[camera0]\nname = much-too-long\n", "longer than 7 characters"},
  };
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
    write_file(cases[i].text);
    cfg_t c;
    char err[256] = "";
    ck_assert_int_eq(he_cfg_load(table, NT, &c, path, NULL, 0, NULL, NULL, err, sizeof err), -1);
    ck_assert_msg(strstr(err, cases[i].needle) != NULL, "case %zu: '%s' lacks '%s'", i, err,
                  cases[i].needle);
    ck_assert_msg(strstr(err, path) != NULL || strstr(cases[i].needle, "missing"), "case %zu: %s", i, err);
    unlink(path);
  }
  cfg_t c;
  char err[256];
  ck_assert_int_eq(he_cfg_load(table, NT, &c, "/nonexistent/x.ini", NULL, 0, NULL, NULL, err, sizeof err), -1);
  ck_assert_ptr_nonnull(strstr(err, "cannot open"));
}
END_TEST

START_TEST(test_config__overrides_win_and_are_checked)
{
  write_file("[control]\nk1 = 1\n");
  cfg_t c;
  char err[256];
  const char *ok[] = {"control.k1=2.5", "camera0.c_mm=9,8,7"};
  ck_assert_int_eq(he_cfg_load(table, NT, &c, path, ok, 2, NULL, NULL, err, sizeof err), 0);
  ck_assert_double_eq(c.gain, 2.5);
  ck_assert_double_eq(c.c[0], 9.0);
  const char *bad[] = {"control.rate_hz=0"};
  ck_assert_int_eq(he_cfg_load(table, NT, &c, path, bad, 1, NULL, NULL, err, sizeof err), -1);
  ck_assert_ptr_nonnull(strstr(err, "rate_hz: 0 is below the minimum 1"));
  const char *unknown[] = {"control.nope=1"};
  ck_assert_int_eq(he_cfg_load(table, NT, &c, path, unknown, 1, NULL, NULL, err, sizeof err), -1);
  ck_assert_ptr_nonnull(strstr(err, "unknown key"));
  unlink(path);
}
END_TEST

START_TEST(test_channels__prefix_is_checked)
{
  char out[HE_CHANNEL_NAME_MAX];
  ck_assert_int_eq(he_channel_name(out, sizeof out, NULL, HE_CHANNEL_TWIST), 0);
  ck_assert_str_eq(out, "HANDEYE_TWIST");
  ck_assert_int_eq(he_channel_name(out, sizeof out, "LAB2_", HE_CHANNEL_TWIST), 0);
  ck_assert_str_eq(out, "LAB2_HANDEYE_TWIST");
  ck_assert_int_eq(he_channel_name(out, sizeof out, "bad prefix", HE_CHANNEL_TWIST), -1);
  ck_assert_int_eq(he_channel_name(out, 8, "", HE_CHANNEL_TWIST), -1);
}
END_TEST

START_TEST(test_args__common_options)
{
  he_args_t a;
  char *ok[] = {"p", "--config", "x.ini", "--lcm-url=memq://", "--set", "a.b=1", NULL};
  ck_assert_int_eq(he_args_parse(&a, 6, ok, "p", NULL, "usage\n", NULL, NULL), 0);
  ck_assert_str_eq(a.config_path, "x.ini");
  ck_assert_str_eq(a.lcm_url, "memq://");
  ck_assert_int_eq(a.noverrides, 1);
  char *bad[] = {"p", "--frobnicate", NULL};
  ck_assert_int_eq(he_args_parse(&a, 2, bad, "p", NULL, "usage\n", NULL, NULL), -1);
  char *missing[] = {"p", "--config", NULL};
  ck_assert_int_eq(he_args_parse(&a, 2, missing, "p", NULL, "usage\n", NULL, NULL), -1);
  char *badset[] = {"p", "--set", "novalue", NULL};
  ck_assert_int_eq(he_args_parse(&a, 3, badset, "p", NULL, "usage\n", NULL, NULL), -1);
  char *ver[] = {"p", "--version", NULL};
  ck_assert_int_eq(he_args_parse(&a, 2, ver, "p", NULL, "usage\n", NULL, NULL), 1);
}
END_TEST

START_TEST(test_camera_cfg__default_file_loads_and_poses)
{
  he_camera_cfg_t nom, tru;
  char err[256];
  ck_assert_msg(he_camera_cfg_load(&nom, "config/cameras.ini", "nominal", 1, NULL, 0, err, sizeof err) == 0, "%s", err);
  ck_assert_msg(he_camera_cfg_load(&tru, "config/cameras.ini", "true", 1, NULL, 0, err, sizeof err) == 0, "%s", err);
  double c0[3], R0[9], c1[3], R1[9];
  ck_assert_int_eq(he_camera_cfg_pose(&nom, c0, R0), 0);
  ck_assert_int_eq(he_camera_cfg_pose(&tru, c1, R1), 0);
  /* R is orthonormal and its z row points from c at look_at */
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      double d = 0;
      for (int k = 0; k < 3; k++) d += R0[i * 3 + k] * R0[j * 3 + k];
      ck_assert_double_eq_tol(d, i == j, 1e-12);
    }
  double a[3], na = 0;
  for (int i = 0; i < 3; i++) { a[i] = nom.look_at_mm[i] - nom.c_mm[i]; na += a[i] * a[i]; }
  for (int i = 0; i < 3; i++) ck_assert_double_eq_tol(R0[6 + i], a[i] / sqrt(na), 1e-12);
  /* image down (y row) points against world up */
  ck_assert(R0[5] < 0);
  /* the bump: shift 21.2 mm, rotation 2.5 deg between the nominal and the true z axis */
  double dc = 0, cz = 0;
  for (int i = 0; i < 3; i++) { dc += (c1[i] - c0[i]) * (c1[i] - c0[i]); }
  for (int i = 0; i < 3; i++) cz += R0[6 + i] * R1[6 + i];
  ck_assert_double_eq_tol(sqrt(dc), sqrt(10 * 10 + 18 * 18 + 5 * 5), 1e-9);
  ck_assert(acos(cz) * 180 / M_PI > 1.0 && acos(cz) * 180 / M_PI <= 2.5 + 1e-9);
  /* nominal sections refuse bump keys, and a bad value names the key */
  const char *bad[] = {"true.camera1.fx_px=-3"};
  ck_assert_int_eq(he_camera_cfg_load(&tru, "config/cameras.ini", "true", 1, bad, 1, err, sizeof err), -1);
  ck_assert_ptr_nonnull(strstr(err, "fx_px"));
  ck_assert_int_eq(he_camera_cfg_load(&tru, "config/cameras.ini", "bogus", 1, NULL, 0, err, sizeof err), -1);
}
END_TEST

/* --set ownership: each override goes to the file that names its section, the rest to the
 * catch-all; without a catch-all an unknown section is an error that lists the known ones */
START_TEST(test_config__overrides_go_to_their_file)
{
  char err[256];
  const char *ov[] = {"sim.headless=true", "true.camera1.bump_mm=1,2,3", "object.plate.width_mm=9",
                      "scene.background=50", " camera . noise_sigma = 1", "true.camera0.k1=0.1"};
  he_cfg_file_ov_t plant[3] = {{.sections = "sim arm control camera"},
                               {.sections = "true.camera0 true.camera1"},
                               {.sections = "scene object.*"}};
  ck_assert_int_eq(he_cfg_overrides_split(ov, 6, plant, 3, err, sizeof err), 0);
  ck_assert_int_eq(plant[0].n, 2);
  ck_assert_ptr_eq(plant[0].ov[0], ov[0]);
  ck_assert_ptr_eq(plant[0].ov[1], ov[4]);
  ck_assert_int_eq(plant[1].n, 2);
  ck_assert_ptr_eq(plant[1].ov[0], ov[1]);
  ck_assert_ptr_eq(plant[1].ov[1], ov[5]);
  ck_assert_int_eq(plant[2].n, 2);
  ck_assert_ptr_eq(plant[2].ov[0], ov[2]);

  const char *unknown[] = {"sim.headless=true", "true.camera2.fx_px=500"};
  ck_assert_int_eq(he_cfg_overrides_split(unknown, 2, plant, 3, err, sizeof err), -1);
  ck_assert_str_eq(err, "--set true.camera2.fx_px=500: unknown section (known: sim arm control "
                        "camera, true.camera0 true.camera1, scene object.*)");
  const char *bare[] = {"object.width_mm=3"};   /* "object.*" needs a name after the dot */
  ck_assert_int_eq(he_cfg_overrides_split(bare, 1, plant, 3, err, sizeof err), -1);
  ck_assert_ptr_nonnull(strstr(err, "unknown section"));
  const char *malformed[] = {"headless=true"};
  ck_assert_int_eq(he_cfg_overrides_split(malformed, 1, plant, 3, err, sizeof err), -1);
  ck_assert_str_eq(err, "--set headless=true: expected SECTION.KEY=VALUE");

  /* the daemon's split: the camera file's nominal cameras, everything else handeyed.ini's */
  const char *dov[] = {"safety.arm_stale_ms=350", "nominal.camera1.fx_px=800", "nominal.camera7.x=1"};
  he_cfg_file_ov_t dmn[2] = {{.sections = NULL}, {.sections = "nominal.camera0 nominal.camera1"}};
  ck_assert_int_eq(he_cfg_overrides_split(dov, 3, dmn, 2, err, sizeof err), 0);
  ck_assert_int_eq(dmn[0].n, 2);
  ck_assert_ptr_eq(dmn[0].ov[1], dov[2]);  /* and he_cfg_load then names its unknown section */
  ck_assert_int_eq(dmn[1].n, 1);
  ck_assert_ptr_eq(dmn[1].ov[0], dov[1]);

  /* more than HE_CFG_MAX_OVERRIDES for one file */
  const char *many[HE_CFG_MAX_OVERRIDES + 1];
  for (int i = 0; i <= HE_CFG_MAX_OVERRIDES; i++) many[i] = "sim.headless=true";
  ck_assert_int_eq(he_cfg_overrides_split(many, HE_CFG_MAX_OVERRIDES, plant, 3, err, sizeof err), 0);
  ck_assert_int_eq(he_cfg_overrides_split(many, HE_CFG_MAX_OVERRIDES + 1, plant, 3, err, sizeof err), -1);
}
END_TEST

START_TEST(test_config__overrides_pick_by_section)
{
  const char *ov[] = {"scene.background=50", "object.plate.width_mm=9", "scenery.x=1",
                      "object.tool.height_mm=4", "true.camera1.k1=0", "true.camera10.k1=0"};
  const char *out[4];
  ck_assert_int_eq(he_cfg_overrides_pick(ov, 6, "scene", out, 4), 1);
  ck_assert_ptr_eq(out[0], ov[0]);
  ck_assert_int_eq(he_cfg_overrides_pick(ov, 6, "object.*", out, 4), 2);
  ck_assert_ptr_eq(out[1], ov[3]);
  ck_assert_int_eq(he_cfg_overrides_pick(ov, 6, "true.camera1", out, 4), 1);
  ck_assert_ptr_eq(out[0], ov[4]);
  ck_assert_int_eq(he_cfg_overrides_pick(ov, 6, "nominal.camera0", out, 4), 0);
  ck_assert_int_eq(he_cfg_overrides_pick(ov, 6, "scene object.* true.camera1", out, 3), -1);
}
END_TEST

/* the generated list: every channel once, each HE_CHANNEL_<NAME> the list's channel */
START_TEST(test_channels__list_names_every_channel)
{
  int n = 0;
#define CHECK(nm, ch, type)                                  \
  ck_assert_str_eq(HE_CHANNEL_##nm, ch);                     \
  ck_assert_str_eq(ch, "HANDEYE_" #nm);                      \
  n++;
  HE_CHANNEL_LIST(CHECK)
#undef CHECK
  ck_assert_int_eq(n, 13);
}
END_TEST

void he_check_suites(SRunner *sr)
{
  const he_check_case_t cases[] = {
      {"common", "config", test_config__loads_values_and_defaults, 0, NULL},
      {"common", "config", test_config__errors_name_file_line_and_key, 0, NULL},
      {"common", "config", test_config__overrides_win_and_are_checked, 0, NULL},
      {"common", "config", test_config__overrides_go_to_their_file, 0, NULL},
      {"common", "config", test_config__overrides_pick_by_section, 0, NULL},
      {"common", "channels", test_channels__prefix_is_checked, 0, NULL},
      {"common", "channels", test_channels__list_names_every_channel, 0, NULL},
      {"common", "camera_cfg", test_camera_cfg__default_file_loads_and_poses, 0, NULL},
      {"common", "args", test_args__common_options, 0, NULL},
  };
  he_check_add(sr, cases, HE_NCASES(cases));
  geom_cases_add(sr);
}
