/* dmn_config.h — handeyed's configuration: the key table, loading (file, then --set overrides)
 * and the nominal camera calibration it refers to.
 *
 * Keys are documented in config/handeyed.ini and docs/daemon.md; `handeyed --help-config`
 * prints the table. Units: mm, rad, s inside; degrees appear only in keys named *_deg. */
#ifndef DMN_CONFIG_H
#define DMN_CONFIG_H
#include <stdbool.h>
#include <stdint.h>
#include <stddef.h>

#include "dmn_online.h"
#include "he/camera_cfg.h"

#define DMN_PATH_MAX 512

typedef enum { DMN_MODE_DYNAMIC = 0, DMN_MODE_STATIC = 1 } dmn_mode_t;
/* What starts a control cycle: a fresh FEATURES frame (the timer as the watchdog) or the timer. */
typedef enum { DMN_TRIGGER_FRAME = 0, DMN_TRIGGER_TIMER = 1 } dmn_trigger_t;

typedef struct {
  /* [daemon] */
  char channel_prefix[33];     /* "" = none */
  char cameras[DMN_PATH_MAX];  /* camera file, relative to the config file's folder */
  /* [control] */
  double rate_hz;              /* control rate, Hz */
  int trigger;                 /* dmn_trigger_t */
  double feature_rate_hz;      /* expected tracker frame rate, Hz (bounds rate_hz) */
  int mode;                    /* dmn_mode_t */
  double granularity_s;        /* static mode: offset = velocity x granularity */
  double k1, k2, kd;           /* default gains: 1/s, 1/s^2, dimensionless */
  double k1_adaptive[3];       /* default gain schedule L0, LINF (1/s), SLOPE (1/s per px);
                                  SLOPE 0 = the fixed k1 (dmn_skill_set_schedule) */
  double secondary_orientation_gain; /* orientation hold in the free directions, 1/s; 0 off */
  double k3, k4;               /* estimator gains of eq. 17 and eq. 21/22 */
  double tolerance_px;         /* default convergence tolerance, px */
  double dwell_s;              /* default dwell, s */
  double timeout_s;            /* default skill timeout, s */
  double z_max;                /* integrator anti-windup bound, unit focal x s */
  double lost_gain;            /* gain scale while rows are missing (vs_skill_params_t) */
  int delay_compensation;      /* 0 off, 1 on: the skill's proportional term acts on the error
                                * predicted at the moment its twist takes effect (dmn_ctl.h) */
  double actuation_delay_ms;   /* twist publish -> the arm moving by it, ms */
  /* [limits] */
  double v_max_mmps;           /* |u| clamp, mm/s */
  double w_max_radps;          /* |omega| clamp, rad/s */
  double a_max_mmps2;          /* |du/dt| clamp, mm/s^2 */
  double alpha_max_radps2;     /* |domega/dt| clamp, rad/s^2 */
  double workspace_min_mm[3];  /* box in W the tool must stay in, mm */
  double workspace_max_mm[3];
  double move_max_mm;          /* open-loop move bounds, mm and degrees */
  double move_max_deg;
  /* [safety] */
  int feature_stale_frames;    /* features older than this many frame periods are stale */
  double feature_stale_min_ms; /* ... and older than this, ms (0: the frames alone) */
  double arm_stale_ms;         /* arm state older than this is stale, ms */
  double stale_hold_ms;        /* stale inputs: zero twist at the bound, FAULT only after
                                * this much longer without fresh ones, ms (0 = at once) */
  double hold_resume_ms;       /* a hold ends after its inputs are fresh this long, ms */
  double feature_lost_wait_s;  /* lost in every camera that could serve: wait this long, s */
  double setpoint_ack_s;       /* the tracker must apply a setpoint within this, s */
  bool require_arm;            /* a skill needs a fresh ARM_STATE to run */
  double cond_max;             /* cond(J) above this is a fault */
  double sigma_min;            /* smallest singular value of J below this is singular */
  double static_wait_s;        /* static mode: longest wait for move_done, s */
  double request_max_k1;       /* requested k1 above this is refused */
  double request_max_k2;       /* requested k2 above this is refused */
  double margin_slow;          /* stability margin below this scales the twist by
                                * margin / margin_slow (dmn_margin.h) */
  double margin_stop;          /* margin at or below this: FAULT_UNSTABLE_CALIBRATION */
  int margin_samples;          /* samples the margin needs before it acts */
  int margin_window;           /* samples in the estimator's window */
  /* [online] */
  dmn_online_cfg_t online;     /* online calibration (dmn_online.h) */
} dmn_config_t;

typedef struct {
  dmn_config_t c;
  he_camera_cfg_t cam[2];      /* [nominal.camera0/1]: the daemon's belief */
  char cameras_path[DMN_PATH_MAX];
} dmn_settings_t;

/* Loads path (NULL = defaults only) and overrides ("section.key=value"; those for
 * nominal.cameraN go to the camera file), then the nominal cameras from the file named by
 * [daemon] cameras. Checks cross-key constraints (rate_hz <= feature_rate_hz, workspace
 * min < max). Returns 0, or -1 with a message naming file, line and key in err. */
int dmn_settings_load(dmn_settings_t *out, const char *path, const char *const *overrides,
                      int noverrides, char *err, size_t errlen);

/* Prints the key table (key, type, range, default, help) to stdout. */
void dmn_config_print(void);
/* The features' staleness bound: feature_stale_frames frame periods, at least
 * feature_stale_min_ms, us. */
int64_t dmn_feature_bound_us(const dmn_config_t *c);

#endif
