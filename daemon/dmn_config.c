#include "dmn_config.h"

#include <stdio.h>
#include <string.h>

#include "he/config.h"

#define T dmn_config_t
static const he_cfg_entry_t table[] = {
    HE_CFG_ROW_STRING(T, "daemon", channel_prefix, "",
        "prefix of every channel name ([A-Za-z0-9_], may be empty)"),
    HE_CFG_ROW_STRING(T, "daemon", cameras, "cameras.ini",
        "camera file with [nominal.camera0/1], relative to this file's folder"),
    HE_CFG_ROW_DOUBLE(T, "control", rate_hz, 1, 100, "10",
        "control rate, Hz (at most feature_rate_hz)"),
    HE_CFG_ROW_DOUBLE(T, "control", feature_rate_hz, 1, 100, "20",
        "tracker frame rate, Hz (sets the frame period of the staleness bound)"),
    HE_CFG_ROW_ENUM(T, "control", trigger, "frame|timer", "frame",
        "what starts a cycle: a fresh frame (at most at rate_hz) or the rate_hz timer"),
    HE_CFG_ROW_ENUM(T, "control", mode, "dynamic|static", "dynamic",
        "motion mode: dynamic velocities or static offset moves"),
    HE_CFG_ROW_DOUBLE(T, "control", granularity_s, 0.01, 5, "0.3",
        "static mode: offset = velocity x this time granularity, s"),
    HE_CFG_ROW_DOUBLE(T, "control", k1, 0.01, 10, "1.0",
        "default proportional gain, 1/s (report: < 2)"),
    HE_CFG_ROW_DOUBLE(T, "control", k2, 0, 10, "0",
        "default integral gain, 1/s^2 (report: < 0.05)"),
    HE_CFG_ROW_DOUBLE(T, "control", kd, 0, 10, "0",
        "default derivative gain"),
    HE_CFG_ROW_VEC(T, "control", k1_adaptive, 0, 100, "0, 0, 0",
        "adaptive proportional gain L0, LINF, SLOPE: k1 = (L0 - LINF) exp(-SLOPE x / |L0 - LINF|) + LINF of the error norm x in px (L0 at the goal, LINF far from it, 1/s; SLOPE 1/s per px); SLOPE 0 = the fixed k1"),
    HE_CFG_ROW_DOUBLE(T, "control", secondary_orientation_gain, 0, 10, "0",
        "hold the tool's orientation (ARM_STATE) in the skill's free directions with this gain, 1/s (0 = off)"),
    HE_CFG_ROW_DOUBLE(T, "control", k3, 0.01, 1, "1.0",
        "point estimator gain of eq. 17 (1 = deadbeat)"),
    HE_CFG_ROW_DOUBLE(T, "control", k4, 0.01, 1, "1.0",
        "line estimator gain of eq. 21 (1 = deadbeat)"),
    HE_CFG_ROW_DOUBLE(T, "control", tolerance_px, 0.001, 100, "0.5",
        "default convergence tolerance, px of the nominal camera"),
    HE_CFG_ROW_DOUBLE(T, "control", dwell_s, 0, 600, "0.5",
        "default time the error must stay within tolerance, s"),
    HE_CFG_ROW_DOUBLE(T, "control", timeout_s, 0.1, 3600, "60",
        "default skill timeout, s"),
    HE_CFG_ROW_DOUBLE(T, "control", z_max, 0, 1e3, "1.0",
        "integrator anti-windup bound per component, unit focal x s"),
    HE_CFG_ROW_DOUBLE(T, "control", lost_gain, 0.01, 1, "0.5",
        "gain scale while a skill runs on part of its rows (a feature lost in one camera)"),
    HE_CFG_ROW_ENUM(T, "control", delay_compensation, "off|on", "off",
        "dynamic mode: the proportional term acts on the error predicted at the moment the twist takes effect (capture -> now -> + actuation_delay_ms), e + J dq with dq the twists commanded since capture"),
    HE_CFG_ROW_DOUBLE(T, "control", actuation_delay_ms, 0, 1000, "10",
        "time from publishing a twist to the arm moving by it, ms (the simulated plant: its next 100 Hz resolved-rate update and acceleration ramp)"),
    HE_CFG_ROW_DOUBLE(T, "limits", v_max_mmps, 0.1, 500, "50",
        "translational speed clamp, mm/s (report: 5 cm/s)"),
    HE_CFG_ROW_DOUBLE(T, "limits", w_max_radps, 0.001, 5, "0.35",
        "rotational speed clamp, rad/s"),
    HE_CFG_ROW_DOUBLE(T, "limits", a_max_mmps2, 0.1, 1e5, "500",
        "translational acceleration clamp, mm/s^2"),
    HE_CFG_ROW_DOUBLE(T, "limits", alpha_max_radps2, 0.001, 1e3, "3.5",
        "rotational acceleration clamp, rad/s^2"),
    HE_CFG_ROW_VEC(T, "limits", workspace_min_mm, -1e4, 1e4, "0, -500, -100",
        "lower corner of the box the tool must stay in, W, mm"),
    HE_CFG_ROW_VEC(T, "limits", workspace_max_mm, -1e4, 1e4, "800, 500, 700",
        "upper corner of the box the tool must stay in, W, mm"),
    HE_CFG_ROW_DOUBLE(T, "limits", move_max_mm, 0, 1000, "200",
        "longest open-loop move (CMD_MOVE, task 'move'), mm"),
    HE_CFG_ROW_DOUBLE(T, "limits", move_max_deg, 0, 180, "45",
        "largest open-loop rotation (CMD_MOVE, task 'rotate'), degrees"),
    HE_CFG_ROW_INT(T, "safety", feature_stale_frames, 1, 100, "3",
        "features older than this many frame periods are stale"),
    HE_CFG_ROW_DOUBLE(T, "safety", feature_stale_min_ms, 0, 10000, "0",
        "the feature bound is at least this, ms (0 = the frames alone; keeps a bound in time at high frame rates)"),
    HE_CFG_ROW_DOUBLE(T, "safety", arm_stale_ms, 1, 10000, "250",
        "arm state older than this is stale, ms"),
    HE_CFG_ROW_DOUBLE(T, "safety", stale_hold_ms, 0, 10000, "0",
        "stale features or arm state: zero twist at the bound, then wait this long for fresh inputs before the fault latches, ms (0 = latch at the bound)"),
    HE_CFG_ROW_DOUBLE(T, "safety", hold_resume_ms, 0, 10000, "0",
        "a stale hold resumes the skill once its inputs have been fresh this long, ms (0 = on the first fresh cycle): time for a command sent into an outage, a STOP, to land first"),
    HE_CFG_ROW_DOUBLE(T, "safety", feature_lost_wait_s, 0, 600, "3",
        "a feature the skill needs lost in every camera that could serve: zero twist, and wait this long for the tracker to re-acquire it before FAULT_LOST_FEATURE, s"),
    HE_CFG_ROW_DOUBLE(T, "safety", setpoint_ack_s, 0.1, 60, "2",
        "a step's setpoint command must show in FEATURES (applied by the tracker) within this, resent every cycle until then, s"),
    HE_CFG_ROW_BOOL(T, "safety", require_arm, true,
        "skills need a fresh ARM_STATE (workspace check, static move_done)"),
    HE_CFG_ROW_DOUBLE(T, "safety", cond_max, 1, 1e12, "1e6",
        "cond(J) above this is FAULT_ILL_CONDITIONED"),
    HE_CFG_ROW_DOUBLE(T, "safety", sigma_min, 0, 1, "1e-9",
        "smallest singular value of J below this is FAULT_SINGULAR"),
    HE_CFG_ROW_DOUBLE(T, "safety", static_wait_s, 0.1, 60, "5",
        "static mode: longest wait for ARM_STATE move_done, s"),
    HE_CFG_ROW_DOUBLE(T, "safety", request_max_k1, 0.01, 100, "2.5",
        "requests with k1 above this are refused, 1/s"),
    HE_CFG_ROW_DOUBLE(T, "safety", request_max_k2, 0, 100, "0.5",
        "requests with k2 above this are refused, 1/s^2"),
    HE_CFG_ROW_DOUBLE(T, "safety", margin_slow, 0, 1, "0.5",
        "live stability margin below this scales the twist by margin/margin_slow (0 = never)"),
    HE_CFG_ROW_DOUBLE(T, "safety", margin_stop, -10, 1, "0",
        "live stability margin at or below this stops the arm: FAULT_UNSTABLE_CALIBRATION"),
    HE_CFG_ROW_INT(T, "safety", margin_samples, 1, 32, "4",
        "motion samples the live margin needs before it scales or stops"),
    HE_CFG_ROW_INT(T, "safety", margin_window, 1, 32, "8",
        "motion samples (control cycles) in the live margin's window"),
    DMN_ONLINE_CFG_ROWS(T),
};
#undef T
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
  if (c->k1_adaptive[2] > 0 && !(c->k1_adaptive[0] >= 0.01 && c->k1_adaptive[1] >= 0.01)) {
    snprintf(err, errlen, "%s: [control] k1_adaptive: L0 and LINF must be at least 0.01 when "
             "SLOPE is above 0", where);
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

int64_t dmn_feature_bound_us(const dmn_config_t *c)
{
  double us = c->feature_stale_frames * 1e6 / c->feature_rate_hz;
  if (c->feature_stale_min_ms * 1e3 > us) us = c->feature_stale_min_ms * 1e3;
  return (int64_t)us;
}
