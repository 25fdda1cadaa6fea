#include "dmn_config.h"

#include <stdio.h>
#include <string.h>

#include "he/config.h"

#define O(f) offsetof(dmn_config_t, f)
static const he_cfg_entry_t table[] = {
    {"daemon", "channel_prefix", HE_CFG_STRING, 0, 0, "", O(channel_prefix), 33, NULL,
     "prefix of every channel name ([A-Za-z0-9_], may be empty)"},
    {"daemon", "cameras", HE_CFG_STRING, 0, 0, "cameras.ini", O(cameras), DMN_PATH_MAX, NULL,
     "camera file with [nominal.camera0/1], relative to this file's folder"},
    {"control", "rate_hz", HE_CFG_DOUBLE, 1, 100, "10", O(rate_hz), 0, NULL,
     "control rate, Hz (at most feature_rate_hz)"},
    {"control", "feature_rate_hz", HE_CFG_DOUBLE, 1, 100, "20", O(feature_rate_hz), 0, NULL,
     "tracker frame rate, Hz (sets the frame period of the staleness bound)"},
    {"control", "mode", HE_CFG_ENUM, 0, 0, "dynamic", O(mode), 0, "dynamic|static",
     "motion mode: dynamic velocities or static offset moves"},
    {"control", "granularity_s", HE_CFG_DOUBLE, 0.01, 5, "0.3", O(granularity_s), 0, NULL,
     "static mode: offset = velocity x this time granularity, s"},
    {"control", "k1", HE_CFG_DOUBLE, 0.01, 10, "1.0", O(k1), 0, NULL,
     "default proportional gain, 1/s (report: < 2)"},
    {"control", "k2", HE_CFG_DOUBLE, 0, 10, "0", O(k2), 0, NULL,
     "default integral gain, 1/s^2 (report: < 0.05)"},
    {"control", "kd", HE_CFG_DOUBLE, 0, 10, "0", O(kd), 0, NULL, "default derivative gain"},
    {"control", "k3", HE_CFG_DOUBLE, 0.01, 1, "1.0", O(k3), 0, NULL,
     "point estimator gain of eq. 17 (1 = deadbeat)"},
    {"control", "k4", HE_CFG_DOUBLE, 0.01, 1, "1.0", O(k4), 0, NULL,
     "line estimator gain of eq. 21 (1 = deadbeat)"},
    {"control", "tolerance_px", HE_CFG_DOUBLE, 0.001, 100, "0.5", O(tolerance_px), 0, NULL,
     "default convergence tolerance, px of the nominal camera"},
    {"control", "dwell_s", HE_CFG_DOUBLE, 0, 600, "0.5", O(dwell_s), 0, NULL,
     "default time the error must stay within tolerance, s"},
    {"control", "timeout_s", HE_CFG_DOUBLE, 0.1, 3600, "60", O(timeout_s), 0, NULL,
     "default skill timeout, s"},
    {"control", "z_max", HE_CFG_DOUBLE, 0, 1e3, "1.0", O(z_max), 0, NULL,
     "integrator anti-windup bound per component, unit focal x s"},
    {"control", "lost_gain", HE_CFG_DOUBLE, 0.01, 1, "0.5", O(lost_gain), 0, NULL,
     "gain scale while a skill runs on part of its rows (a feature lost in one camera)"},
    {"limits", "v_max_mmps", HE_CFG_DOUBLE, 0.1, 500, "50", O(v_max_mmps), 0, NULL,
     "translational speed clamp, mm/s (report: 5 cm/s)"},
    {"limits", "w_max_radps", HE_CFG_DOUBLE, 0.001, 5, "0.35", O(w_max_radps), 0, NULL,
     "rotational speed clamp, rad/s"},
    {"limits", "a_max_mmps2", HE_CFG_DOUBLE, 0.1, 1e5, "500", O(a_max_mmps2), 0, NULL,
     "translational acceleration clamp, mm/s^2"},
    {"limits", "alpha_max_radps2", HE_CFG_DOUBLE, 0.001, 1e3, "3.5", O(alpha_max_radps2), 0, NULL,
     "rotational acceleration clamp, rad/s^2"},
    {"limits", "workspace_min_mm", HE_CFG_VEC, -1e4, 1e4, "0, -500, -100", O(workspace_min_mm), 3,
     NULL, "lower corner of the box the tool must stay in, W, mm"},
    {"limits", "workspace_max_mm", HE_CFG_VEC, -1e4, 1e4, "800, 500, 700", O(workspace_max_mm), 3,
     NULL, "upper corner of the box the tool must stay in, W, mm"},
    {"limits", "move_max_mm", HE_CFG_DOUBLE, 0, 1000, "200", O(move_max_mm), 0, NULL,
     "longest open-loop move (CMD_MOVE, task 'move'), mm"},
    {"limits", "move_max_deg", HE_CFG_DOUBLE, 0, 180, "45", O(move_max_deg), 0, NULL,
     "largest open-loop rotation (CMD_MOVE, task 'rotate'), degrees"},
    {"safety", "feature_stale_frames", HE_CFG_INT, 1, 100, "3", O(feature_stale_frames), 0, NULL,
     "features older than this many frame periods are stale"},
    {"safety", "arm_stale_ms", HE_CFG_DOUBLE, 1, 10000, "250", O(arm_stale_ms), 0, NULL,
     "arm state older than this is stale, ms"},
    {"safety", "stale_hold_ms", HE_CFG_DOUBLE, 0, 10000, "0", O(stale_hold_ms), 0, NULL,
     "stale features or arm state: zero twist at the bound, then wait this long for fresh "
     "inputs before the fault latches, ms (0 = latch at the bound)"},
    {"safety", "feature_lost_wait_s", HE_CFG_DOUBLE, 0, 600, "3", O(feature_lost_wait_s), 0, NULL,
     "a feature the skill needs lost in every camera that could serve: zero twist, and wait "
     "this long for the tracker to re-acquire it before FAULT_LOST_FEATURE, s"},
    {"safety", "setpoint_ack_s", HE_CFG_DOUBLE, 0.1, 60, "2", O(setpoint_ack_s), 0, NULL,
     "a step's setpoint command must show in FEATURES (applied by the tracker) within this, "
     "resent every cycle until then, s"},
    {"safety", "require_arm", HE_CFG_BOOL, 0, 0, "true", O(require_arm), 0, NULL,
     "skills need a fresh ARM_STATE (workspace check, static move_done)"},
    {"safety", "cond_max", HE_CFG_DOUBLE, 1, 1e12, "1e6", O(cond_max), 0, NULL,
     "cond(J) above this is FAULT_ILL_CONDITIONED"},
    {"safety", "sigma_min", HE_CFG_DOUBLE, 0, 1, "1e-9", O(sigma_min), 0, NULL,
     "smallest singular value of J below this is FAULT_SINGULAR"},
    {"safety", "static_wait_s", HE_CFG_DOUBLE, 0.1, 60, "5", O(static_wait_s), 0, NULL,
     "static mode: longest wait for ARM_STATE move_done, s"},
    {"safety", "request_max_k1", HE_CFG_DOUBLE, 0.01, 100, "2.5", O(request_max_k1), 0, NULL,
     "requests with k1 above this are refused, 1/s"},
    {"safety", "request_max_k2", HE_CFG_DOUBLE, 0, 100, "0.5", O(request_max_k2), 0, NULL,
     "requests with k2 above this are refused, 1/s^2"},
};
#undef O
#define NTABLE (sizeof table / sizeof table[0])

void dmn_config_print(void) { he_cfg_print(table, NTABLE); }

static bool prefix_char_ok(char ch)
{
  return (ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') || ch == '_';
}

/* What the table's ranges cannot say: relations between keys, the prefix's characters. */
static int config_check(const dmn_config_t *c, const char *where, char *err, size_t errlen)
{
  if (c->rate_hz > c->feature_rate_hz) {
    snprintf(err, errlen, "%s: [control] rate_hz: %g is above feature_rate_hz %g", where,
             c->rate_hz, c->feature_rate_hz);
    return -1;
  }
  for (int k = 0; k < 3; k++)
    if (c->workspace_min_mm[k] >= c->workspace_max_mm[k]) {
      snprintf(err, errlen, "%s: [limits] workspace_min_mm: component %d is not below "
               "workspace_max_mm", where, k);
      return -1;
    }
  for (const char *p = c->channel_prefix; *p; p++)
    if (!prefix_char_ok(*p)) {
      snprintf(err, errlen, "%s: [daemon] channel_prefix: '%s' has characters outside "
               "[A-Za-z0-9_]", where, c->channel_prefix);
      return -1;
    }
  return 0;
}

/* The camera file is named relative to the config file's folder. */
static int cameras_path(dmn_settings_t *out, const char *path, const char *where, char *err,
                        size_t errlen)
{
  const dmn_config_t *c = &out->c;
  if (c->cameras[0] == '/' || !path || !strchr(path, '/')) {
    snprintf(out->cameras_path, sizeof out->cameras_path, "%s", c->cameras);
    return 0;
  }
  int dirlen = (int)(strrchr(path, '/') - path);
  if (snprintf(out->cameras_path, sizeof out->cameras_path, "%.*s/%s", dirlen, path,
               c->cameras) >= (int)sizeof out->cameras_path) {
    snprintf(err, errlen, "%s: [daemon] cameras: path too long", where);
    return -1;
  }
  return 0;
}

static int cameras_load(dmn_settings_t *out, const he_cfg_file_ov_t *o, const char *where,
                        char *err, size_t errlen)
{
  for (int i = 0; i < 2; i++) {
    char cerr[512];
    if (he_camera_cfg_load(&out->cam[i], out->cameras_path, "nominal", i, o->ov, o->n, cerr,
                           sizeof cerr) != 0) {
      snprintf(err, errlen, "%s (camera file named by %s [daemon] cameras)", cerr, where);
      return -1;
    }
    double cc[3], R[9];
    if (he_camera_cfg_pose(&out->cam[i], cc, R) != 0) {
      snprintf(err, errlen, "%s: [nominal.camera%d]: degenerate pose (look_at = c_mm or axis "
               "parallel to up)", out->cameras_path, i);
      return -1;
    }
  }
  return 0;
}

int dmn_settings_load(dmn_settings_t *out, const char *path, const char *const *overrides,
                      int noverrides, char *err, size_t errlen)
{
  /* handeyed.ini, and the camera file's nominal cameras */
  he_cfg_file_ov_t ov[2] = {{.sections = NULL}, {.sections = "nominal.camera0 nominal.camera1"}};
  memset(out, 0, sizeof *out);
  if (he_cfg_overrides_split(overrides, noverrides, ov, 2, err, errlen) != 0) return -1;
  if (he_cfg_load(table, NTABLE, &out->c, path, ov[0].ov, ov[0].n, NULL, NULL, err, errlen) != 0)
    return -1;
  const char *where = path ? path : "(defaults)";
  if (config_check(&out->c, where, err, errlen) != 0) return -1;
  if (cameras_path(out, path, where, err, errlen) != 0) return -1;
  return cameras_load(out, &ov[1], where, err, errlen);
}
