#include "sim_config.h"

#include <stdio.h>
#include <string.h>

#include "he/config.h"

#define O(f) offsetof(sim_config_t, f)
#define OC(f) (offsetof(sim_config_t, ctrl) + offsetof(sim_ctrl_params_t, f))
#define OG(f) (offsetof(sim_config_t, grip) + offsetof(sim_gripper_params_t, f))
#define OR(f) (offsetof(sim_config_t, render) + offsetof(sim_render_params_t, f))

/* Default arm: a Zebra-Zero-sized 6R arm (shoulder 250 mm up, 280 mm upper arm, 280 mm
 * forearm, spherical wrist, 100 mm to the fingertips). At q = 0 it is stretched along +x with
 * the hand pointing down. */
static const he_cfg_entry_t table[] = {
    {"sim", "headless", HE_CFG_BOOL, 0, 0, "false", O(headless), 0, NULL,
     "no rendering, run at headless_speed"},
    {"sim", "publish_truth", HE_CFG_BOOL, 0, 0, "true", O(publish_truth), 0, NULL,
     "publish HANDEYE_SIM_TRUTH (ground truth, for scoring only)"},
    {"sim", "speed", HE_CFG_DOUBLE, 0.01, 100, "1", O(speed), 0, NULL,
     "real-time factor when rendering"},
    {"sim", "headless_speed", HE_CFG_DOUBLE, 0, 1000, "0", O(headless_speed), 0, NULL,
     "real-time factor when headless, 0 = as fast as possible"},
    {"sim", "physics_hz", HE_CFG_INT, 500, 10000, "1000", O(physics_hz), 0, NULL,
     "ODE step rate, Hz"},
    {"sim", "image_hz", HE_CFG_INT, 1, 100, "20", O(image_hz), 0, NULL,
     "HANDEYE_IMAGES rate, Hz"},
    {"sim", "state_hz", HE_CFG_INT, 1, 200, "20", O(state_hz), 0, NULL,
     "HANDEYE_ARM_STATE rate, Hz"},
    {"sim", "truth_hz", HE_CFG_INT, 1, 200, "20", O(truth_hz), 0, NULL,
     "HANDEYE_SIM_TRUTH rate, Hz"},
    {"sim", "channel_prefix", HE_CFG_STRING, 0, 0, "", O(channel_prefix), 33, NULL,
     "LCM channel prefix"},
    {"sim", "cameras", HE_CFG_STRING, 0, 0, "config/cameras.ini", O(cameras_path), 256, NULL,
     "camera file ([true.cameraN] used)"},
    {"sim", "scene", HE_CFG_STRING, 0, 0, "config/scene.ini", O(scene_path), 256, NULL,
     "scene file"},
    {"sim", "source", HE_CFG_STRING, 0, 0, "plant_sim", O(source), 64, NULL,
     "stereo_image_t.source"},
    {"sim", "images_lcm_url", HE_CFG_STRING, 0, 0, "", O(images_lcm_url), 256, NULL,
     "LCM URL HANDEYE_IMAGES are published on (\"\" = the bus of --lcm-url)"},
    {"sim", "seed", HE_CFG_INT, 0, 2147483647, "1", O(seed), 0, NULL,
     "image noise seed"},
    {"sim", "gripper", HE_CFG_ENUM, 0, 0, "none", O(gripper), 0, "none|parallel",
     "the tool's gripper: none, or parallel ([gripper], blocks in the scene can be grasped)"},

    {"gripper", "finger_mm", HE_CFG_VEC, 0.1, 500, "20, 8, 50", OG(finger_mm), 3, NULL,
     "each finger box: across, thickness (the closing direction), length (tip to palm), mm"},
    {"gripper", "finger_mass_kg", HE_CFG_DOUBLE, 0.001, 10, "0.02", OG(finger_mass_kg), 0, NULL,
     "mass of each finger, kg"},
    {"gripper", "finger_mu", HE_CFG_DOUBLE, 0, 10, "1", OG(finger_mu), 0, NULL,
     "Coulomb friction coefficient of the finger pads"},
    {"gripper", "max_width_mm", HE_CFG_DOUBLE, 1, 500, "80", OG(max_width_mm), 0, NULL,
     "gap between the fingers' inner faces when fully open, mm"},
    {"gripper", "speed_mmps", HE_CFG_DOUBLE, 0.1, 1000, "25", OG(speed_mmps), 0, NULL,
     "each finger's drive speed, mm/s (the gap changes at twice this)"},
    {"gripper", "force_n", HE_CFG_DOUBLE, 0.01, 1000, "10", OG(force_n), 0, NULL,
     "each finger's drive force limit, N (the squeeze on a held block)"},

    {"arm", "axes", HE_CFG_VEC, -1, 1, "0,0,1, 0,1,0, 0,1,0, 1,0,0, 0,1,0, 0,0,1", O(axis), 18, NULL,
     "joint axes at q = 0, W (6 x 3)"},
    {"arm", "points_mm", HE_CFG_VEC, -5000, 5000, "0,0,0, 0,0,250, 280,0,250, 560,0,250, 560,0,250, 560,0,250", O(point_mm), 18, NULL,
     "a point on each joint axis at q = 0, W, mm (6 x 3)"},
    {"arm", "tool0_mm", HE_CFG_VEC, -5000, 5000, "560,0,150", O(tool0_mm), 3, NULL,
     "tool origin (TCP) at q = 0, W, mm; tool axes = W axes there"},
    {"arm", "mass_kg", HE_CFG_VEC, 0.01, 100, "3, 2, 1.5, 0.5, 0.4, 0.5", O(mass_kg), 6, NULL,
     "link masses, kg (the last with gripper and held object)"},
    {"arm", "fmax_nm", HE_CFG_VEC, 0.01, 1000, "30, 50, 25, 6, 6, 3", O(fmax_nm), 6, NULL,
     "motor torque limits, N m"},
    {"arm", "vmax_dps", HE_CFG_VEC, 0.1, 1000, "90, 90, 90, 180, 180, 180", O(vmax_dps), 6, NULL,
     "joint velocity limits, deg/s"},
    {"arm", "amax_dps2", HE_CFG_VEC, 1, 100000, "600, 600, 600, 1200, 1200, 1200", O(amax_dps2), 6, NULL,
     "joint acceleration limits, deg/s^2"},
    {"arm", "qmin_deg", HE_CFG_VEC, -360, 360, "-150, -120, -30, -170, -120, -170", O(qmin_deg), 6, NULL,
     "lower joint limits, deg"},
    {"arm", "qmax_deg", HE_CFG_VEC, -360, 360, "150, 30, 160, 170, 120, 170", O(qmax_deg), 6, NULL,
     "upper joint limits, deg"},
    {"arm", "home_deg", HE_CFG_VEC, -360, 360, "0, -60, 100, 0, -40, 0", O(home_deg), 6, NULL,
     "start configuration, deg"},
    {"arm", "gravity_mmps2", HE_CFG_DOUBLE, 0, 20000, "9810", O(gravity_mmps2), 0, NULL,
     "gravity along -z, mm/s^2"},
    {"arm", "backlash_deg", HE_CFG_DOUBLE, 0, 10, "0", O(backlash_deg), 0, NULL,
     "joint backlash band at start, deg"},

    {"control", "rate_hz", HE_CFG_DOUBLE, 100, 1000, "100", OC(rate_hz), 0, NULL,
     "resolved-rate control rate, Hz (physics_hz must be a multiple)"},
    {"control", "deadman_ms", HE_CFG_DOUBLE, 10, 10000, "250", O(deadman_ms), 0, NULL,
     "dead-man bound on valid twists (dynamic mode), ms"},
    {"control", "lambda_m", HE_CFG_DOUBLE, 0, 1, "0.001", OC(lambda_m), 0, NULL,
     "DLS damping, m"},
    {"control", "kp_per_s", HE_CFG_DOUBLE, 0, 100, "20", OC(kp_per_s), 0, NULL,
     "pose feedback gain, 1/s"},
    {"control", "max_v_mmps", HE_CFG_DOUBLE, 1, 2000, "250", OC(max_v_mmps), 0, NULL,
     "TCP speed clamp, mm/s"},
    {"control", "max_w_radps", HE_CFG_DOUBLE, 0.01, 10, "1.5", OC(max_w_radps), 0, NULL,
     "rotation rate clamp, rad/s"},
    {"control", "acc_v_mmps2", HE_CFG_DOUBLE, 1, 100000, "1000", OC(acc_v_mmps2), 0, NULL,
     "Cartesian acceleration limit of the command, mm/s^2"},
    {"control", "acc_w_radps2", HE_CFG_DOUBLE, 0.01, 1000, "10", OC(acc_w_radps2), 0, NULL,
     "angular acceleration limit of the command, rad/s^2"},
    {"control", "stop_acc_v_mmps2", HE_CFG_DOUBLE, 1, 100000, "3000", OC(stop_acc_v_mmps2), 0, NULL,
     "Cartesian deceleration when stopping (STOP twist, dead-man, rejected twist), mm/s^2"},
    {"control", "stop_acc_w_radps2", HE_CFG_DOUBLE, 0.01, 1000, "30", OC(stop_acc_w_radps2), 0, NULL,
     "angular deceleration when stopping, rad/s^2"},
    {"control", "static_max_v_mmps", HE_CFG_DOUBLE, 1, 2000, "100", OC(static_max_v_mmps), 0, NULL,
     "peak TCP speed of a static move, mm/s"},
    {"control", "static_max_w_radps", HE_CFG_DOUBLE, 0.01, 10, "1", OC(static_max_w_radps), 0, NULL,
     "peak rotation rate of a static move, rad/s"},
    {"control", "max_granularity_s", HE_CFG_DOUBLE, 0.01, 60, "5", OC(max_granularity_s), 0, NULL,
     "twists with a larger granularity are rejected, s"},
    {"control", "done_tol_mm", HE_CFG_DOUBLE, 0.001, 10, "0.05", OC(done_tol_mm), 0, NULL,
     "static move done: position error below, mm"},
    {"control", "done_tol_deg", HE_CFG_DOUBLE, 0.0001, 10, "0.02", O(done_tol_deg), 0, NULL,
     "static move done: rotation error below, deg"},
    {"control", "settle_timeout_s", HE_CFG_DOUBLE, 0.01, 60, "2", OC(settle_timeout_s), 0, NULL,
     "a static move is reported done at the latest this long after its profile, s"},
    {"control", "err_clamp_mm", HE_CFG_DOUBLE, 0.1, 1000, "5", OC(err_clamp_mm), 0, NULL,
     "the reference never leads the arm by more than this, mm"},
    {"control", "err_clamp_deg", HE_CFG_DOUBLE, 0.01, 90, "3", O(err_clamp_deg), 0, NULL,
     "... nor by more than this rotation, deg"},

    {"camera", "noise_sigma", HE_CFG_DOUBLE, 0, 100, "2", OR(noise_sigma), 0, NULL,
     "image noise, grey levels"},
    {"camera", "blur_sigma_px", HE_CFG_DOUBLE, 0, 20, "0", OR(blur_sigma_px), 0, NULL,
     "Gaussian blur, px"},
    {"camera", "contrast", HE_CFG_DOUBLE, 0, 2, "1", OR(contrast), 0, NULL,
     "object grey = background + contrast * (grey - background)"},
    {"camera", "subdiv", HE_CFG_INT, 1, 64, "16", OR(subdiv), 0, NULL,
     "edge subdivisions under lens distortion"},
    {"camera", "frame_delay", HE_CFG_INT, 0, SIM_MAX_DELAY_FRAMES, "0", O(frame_delay), 0, NULL,
     "extra image delay, frames"},
};
#undef O

int sim_config_load(sim_config_t *c, const char *path, const char *const *overrides,
                    int noverrides, char *err, size_t errlen)
{
  memset(c, 0, sizeof *c);
  /* plant.ini, the camera file's true cameras (sim_camera_load), the scene (sim_scene_load) */
  he_cfg_file_ov_t ov[3] = {{.sections = "sim gripper arm control camera"},
                            {.sections = "true.camera0 true.camera1"},
                            {.sections = "scene object.*"}};
  if (he_cfg_overrides_split(overrides, noverrides, ov, 3, err, errlen) != 0) return -1;
  if (he_cfg_load(table, sizeof table / sizeof table[0], c, path, ov[0].ov, ov[0].n, NULL, NULL,
                  err, errlen) != 0)
    return -1;
  const double d2r = M_PI / 180;
  if (c->physics_hz % (int)c->ctrl.rate_hz != 0 || c->ctrl.rate_hz != (int)c->ctrl.rate_hz) {
    snprintf(err, errlen, "%s: [control] rate_hz %g must be an integer dividing [sim] physics_hz %d",
             path ? path : "(defaults)", c->ctrl.rate_hz, c->physics_hz);
    return -1;
  }
  sim_arm_params_t *a = &c->arm;
  for (int i = 0; i < SIM_NJ; i++) {
    for (int k = 0; k < 3; k++) {
      a->axis[i][k] = c->axis[3 * i + k];
      a->point_mm[i][k] = c->point_mm[3 * i + k];
    }
    a->mass_kg[i] = c->mass_kg[i];
    a->fmax_nm[i] = c->fmax_nm[i];
    a->vmax_radps[i] = c->vmax_dps[i] * d2r;
    a->amax_radps2[i] = c->amax_dps2[i] * d2r;
    a->qmin_rad[i] = c->qmin_deg[i] * d2r;
    a->qmax_rad[i] = c->qmax_deg[i] * d2r;
    a->home_rad[i] = c->home_deg[i] * d2r;
    if (!(c->qmin_deg[i] < c->qmax_deg[i]) || c->home_deg[i] < c->qmin_deg[i] || c->home_deg[i] > c->qmax_deg[i]) {
      snprintf(err, errlen, "%s: [arm] joint %d: need qmin_deg < qmax_deg and home_deg between them",
               path ? path : "(defaults)", i + 1);
      return -1;
    }
    if (sim_v3_norm(a->axis[i]) < 1e-6) {
      snprintf(err, errlen, "%s: [arm] axes: joint %d axis is zero", path ? path : "(defaults)", i + 1);
      return -1;
    }
  }
  memcpy(a->tool0_mm, c->tool0_mm, sizeof a->tool0_mm);
  a->gravity_mmps2 = c->gravity_mmps2;
  c->ctrl.deadman_s = c->deadman_ms / 1e3;
  c->ctrl.err_clamp_rad = c->err_clamp_deg * d2r;
  c->ctrl.done_tol_rad = c->done_tol_deg * d2r;
  return 0;
}

void sim_config_print(void) { he_cfg_print(table, sizeof table / sizeof table[0]); }
