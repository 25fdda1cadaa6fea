/* bench_daemon — handeyed's figures: compute time per control cycle (in-process, position and
 * pose), latency image capture -> twist reception over loopback udpm with the real process at
 * 10 Hz, and that process's CPU use. Prints BENCH lines. */
#include <errno.h>
#include <math.h>
#include <time.h>
#include <lcm/lcm.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "bench_baseline.h"
#include "dmn_config.h"
#include "dmn_ctl.h"
#include "dmn_scene.h"
#include "he/geom.h"
#include "he/log.h"
#include "he/proc.h"
#include "he/time.h"
#include "vs_calib.h"
#include "vs_calib_online.h"

static int cmp(const void *a, const void *b)
{
  double x = *(const double *)a, y = *(const double *)b;
  return x < y ? -1 : x > y;
}

static double pct(double *v, int n, double p)
{
  qsort(v, (size_t)n, sizeof *v, cmp);
  int i = (int)(p * (n - 1) + 0.5);
  return v[i];
}

static dmn_ctl_t ctl;
static dmn_settings_t set;
static sc_scene_t sc;
static double samples[20000];

static int bench_cycles(const char *name, bool pose)
{
  char err[768];
  const char *ov[] = {"control.rate_hz=20", "control.feature_rate_hz=20",
                      "control.timeout_s=3600"};
  if (dmn_settings_load(&set, "config/handeyed.ini", ov, 3, err, sizeof err) != 0 ||
      dmn_ctl_init(&ctl, &set, "handeyed:bench", err, sizeof err) != 0) {
    fprintf(stderr, "bench_daemon: %s\n", err);
    return -1;
  }
  memset(&sc, 0, sizeof sc);
  if (sc_rig_load(&sc.rig, "config/cameras.ini", 0, 0) != 0) return -1;
  double r[3] = {0.05, -0.04, 0.06}, t[3] = {4, -6, 5};
  const double A[3] = {350, -20, 160};   /* sc_pose_lab's tool corner before the move */
  if (sc_pose_lab(&sc, r, t, "tool.c") != 0) return -1;
  handeye_skill_request_t q;
  memset(&q, 0, sizeof q);
  q.id = 1;
  q.command = HANDEYE_SKILL_REQUEST_T_CMD_SKILL;
  q.skill = pose ? HANDEYE_SKILL_REQUEST_T_SKILL_POSE : HANDEYE_SKILL_REQUEST_T_SKILL_POSITION;
  q.p = "target.p";
  q.s = pose ? "target.s" : "tool.c";
  q.t = pose ? "target.t" : "";
  q.l = pose ? "tool.l" : "";
  q.m = pose ? "tool.m" : "";
  q.x = q.task_text = "";
  q.sender = "bench";
  q.seq = 1;
  q.tolerance_px = 1e-9;   /* never converges: every cycle runs the whole skill */
  int64_t T = 1000000, U0 = he_utime_now();
  handeye_features_t m;
  handeye_arm_state_t a;
  dmn_ctl_out_t out;
  sc_features(&sc, &m, U0 + T, 0);
  dmn_ctl_on_features(&ctl, &m, T, U0 + T);
  sc_arm_state(&sc, &a, U0 + T, 0, true, 0);
  dmn_ctl_on_arm(&ctl, &a, T);
  if (dmn_ctl_on_request(&ctl, &q, T) != 0) {
    fprintf(stderr, "bench_daemon: %s\n", ctl.s.message);
    return -1;
  }
  int n = 20000;
  for (int i = 0; i < n; i++) {
    sc_features(&sc, &m, U0 + T, i);
    dmn_ctl_on_features(&ctl, &m, T, U0 + T);
    sc_arm_state(&sc, &a, U0 + T, i, true, 0);
    dmn_ctl_on_arm(&ctl, &a, T);
    dmn_tick_t tk = {.mono_us = T, .utime = U0 + T, .credit_us = 0};
    dmn_ctl_cycle(&ctl, &tk, &out);
    samples[i] = out.status.compute_us;
    if (out.status.state != HANDEYE_STATUS_T_STATE_RUNNING) {
      fprintf(stderr, "bench_daemon: %s\n", ctl.s.message);
      return -1;
    }
    /* a small tremor so that the estimators have work to do */
    double dv[3] = {(i % 7) - 3.0, (i % 5) - 2.0, (i % 3) - 1.0}, w0[3] = {0, 0, 0};
    sc_robot_step(&sc, dv, w0, A, 0.001);
    T += 50000;
  }
  printf("BENCH daemon.cycle_%s_us_median %.2f us baseline=" BENCH_BASE_QR16X6 "\n",
         name, pct(samples, n, 0.5));
  printf("BENCH daemon.cycle_%s_us_p99 %.2f us baseline=" BENCH_BASE_QR16X6 "\n",
         name, pct(samples, n, 0.99));
  dmn_ctl_fini(&ctl);
  return 0;
}

static double lat[2000];
static int nlat;
static void on_twist(const lcm_recv_buf_t *rb, const char *ch, const handeye_twist_t *m, void *u)
{
  (void)rb; (void)ch; (void)u;
  if (m->mode == HANDEYE_TWIST_T_MODE_DYNAMIC && m->image_utime > 0 && nlat < 2000) lat[nlat++] = (he_utime_now() - m->image_utime) / 1e3;
}

static long proc_cpu_ticks(pid_t pid)
{
  char path[64], buf[1024];
  snprintf(path, sizeof path, "/proc/%d/stat", (int)pid);
  FILE *f = fopen(path, "r");
  if (!f) return -1;
  size_t n = fread(buf, 1, sizeof buf - 1, f);
  fclose(f);
  buf[n] = '\0';
  char *p = strrchr(buf, ')');
  if (!p) return -1;
  long ut = 0, st = 0;
  /* fields after the command: state(3) ... utime(14) stime(15) */
  if (sscanf(p + 2, "%*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %ld %ld", &ut, &st) != 2)
    return -1;
  return ut + st;
}

static int bench_process(void)
{
  const char *url = "udpm://239.255.76.67:7779?ttl=0";
  lcm_t *lcm = lcm_create(url);
  if (!lcm) return -1;
  handeye_twist_t_subscription_t *sub = handeye_twist_t_subscribe(lcm, "HANDEYE_TWIST", on_twist, NULL);
  /* handeyed of the same build tree: <build>/bench/bench_daemon -> <build>/bin/handeyed */
  char self[400] = "", exe[512];
  ssize_t len = readlink("/proc/self/exe", self, sizeof self - 1);
  if (len > 0) self[len] = '\0';
  char *slash = strrchr(self, '/');
  if (slash) *slash = '\0';
  snprintf(exe, sizeof exe, "%s/../bin/handeyed", len > 0 ? self : "build/bench");
  pid_t pid = fork();
  if (pid == 0) {
    execl(exe, exe, "--config", "config/handeyed.ini", "--lcm-url", url, "--set",
          "control.timeout_s=3600", "--set", "safety.feature_stale_frames=10", (char *)NULL);
    _exit(127);
  }
  he_sleep_us(300000);
  /* the tool point 20 mm from the target, held there by the scene (no robot): the skill runs
   * every cycle for the whole measurement */
  memset(&sc, 0, sizeof sc);
  sc_rig_load(&sc.rig, "config/cameras.ini", 0, 0);
  sc.ntool = sc.ntarget = 1;
  sc.tool[0][0] = 350; sc.tool[0][1] = 20; sc.tool[0][2] = 160;
  sc.target[0][0] = 350; sc.target[0][1] = 0; sc.target[0][2] = 150;
  sc_add_point(&sc, "tool.bl", true, 0);
  sc_add_point(&sc, "target.tr", false, 0);
  handeye_skill_request_t q;
  memset(&q, 0, sizeof q);
  q.id = 1;
  q.command = HANDEYE_SKILL_REQUEST_T_CMD_SKILL;
  q.skill = HANDEYE_SKILL_REQUEST_T_SKILL_POSITION;
  q.p = "target.tr";
  q.s = "tool.bl";
  q.t = q.l = q.m = q.x = q.task_text = "";
  q.sender = "bench";
  q.seq = 1;
  long cpu0 = -1;
  int64_t t0 = 0;
  double secs = 10.0;
  int frames = (int)(secs * 20) + 10;
  for (int i = 0; i < frames; i++) {
    handeye_features_t m;
    handeye_arm_state_t a;
    int64_t now = he_utime_now();
    sc_features(&sc, &m, now, i);
    handeye_features_t_publish(lcm, "HANDEYE_FEATURES", &m);
    sc_arm_state(&sc, &a, now, i, true, 0);
    handeye_arm_state_t_publish(lcm, "HANDEYE_ARM_STATE", &a);
    if (i == 2) handeye_skill_request_t_publish(lcm, "HANDEYE_SKILL", &q);
    if (i == 10) {       /* measure from here on */
      nlat = 0;
      cpu0 = proc_cpu_ticks(pid);
      t0 = he_mono_us();
    }
    int64_t end = he_mono_us() + 50000;
    while (he_mono_us() < end) he_lcm_handle_timeout(lcm, -1, 10);
  }
  long cpu1 = proc_cpu_ticks(pid);
  double wall = (he_mono_us() - t0) / 1e6;
  kill(pid, SIGTERM);
  waitpid(pid, NULL, 0);
  handeye_twist_t_unsubscribe(lcm, sub);
  lcm_destroy(lcm);
  if (nlat < 10 || cpu0 < 0 || cpu1 < 0) {
    fprintf(stderr, "bench_daemon: no twists from %s\n", exe);
    return -1;
  }
  int n = nlat;
  printf("BENCH daemon.latency_image_to_twist_ms_median %.2f ms\n", pct(lat, n, 0.5));
  printf("BENCH daemon.latency_image_to_twist_ms_p99 %.2f ms\n", pct(lat, n, 0.99));
  printf("BENCH daemon.moving_twists_per_s %.2f Hz\n", n / wall);
  printf("BENCH daemon.cpu_at_10hz_percent %.3f %%\n",
         100.0 * (double)(cpu1 - cpu0) / (double)sysconf(_SC_CLK_TCK) / wall);
  return 0;
}

/* The online calibration's solve (dmn_online.h): one camera's full window (40 frames of the 4
 * tool corners over a loop of +-40 mm and a few degrees) from a camera 5 mm and 0.5 deg off,
 * the shipped [online] options; the time of one vs_calib_online_solve. */
static vs_calib_online_obs_t win[160];

static int bench_online(void)
{
  if (sc_rig_load(&sc.rig, "config/cameras.ini", 0, 0) != 0) return -1;
  const vs_camera_t *truth = &sc.rig.cam[1];
  vs_camera_t start = *truth;
  double w[3] = {0, 0.5 * M_PI / 180, 0};
  he_camera_turn(start.R, truth->R, w);
  start.c[1] += 5;
  const double X[4][3] = {{1.5, -45, -94}, {1.5, 45, -94}, {1.5, 45, 0}, {1.5, -45, 0}};
  for (int k = 0; k < 40; k++) {
    double ph = 2 * M_PI * k / 40, rv[3] = {0.05 * sin(ph), 0.04 * cos(ph), 0}, R[9];
    vs_calib_pose_t pose = {{348.5, 120 + 40 * sin(ph), 278 + 40 * cos(ph)}, {1, 0, 0, 0}};
    he_so3_exp(R, rv);
    he_R_to_quat(pose.q, R);
    for (int j = 0; j < 4; j++) {
      vs_calib_online_obs_t *o = &win[4 * k + j];
      double r[2];
      for (int a = 0; a < 3; a++)
        o->P_W_mm[a] = pose.p_mm[a] + R[3 * a] * X[j][0] + R[3 * a + 1] * X[j][1] + R[3 * a + 2] * X[j][2];
      if (vs_calib_residual(r, NULL, NULL, NULL, NULL, truth, &pose, X[j], 0, 0) != 0) return -1;
      o->u_px = r[0];
      o->v_px = r[1];
    }
  }
  vs_calib_online_options_t opt = {.huber_px = 2, .max_iter = 15};
  int n = 2000;
  for (int i = 0; i < n; i++) {
    struct timespec a, b;
    vs_calib_online_result_t res;
    clock_gettime(CLOCK_MONOTONIC, &a);
    int rc = vs_calib_online_solve(&res, &start, win, 160, &opt);
    clock_gettime(CLOCK_MONOTONIC, &b);
    if (rc != 0 || res.rms_px > 1e-3) return -1;
    samples[i] = (double)(b.tv_sec - a.tv_sec) * 1e6 + (double)(b.tv_nsec - a.tv_nsec) / 1e3;
  }
  printf("BENCH daemon.online_solve_160obs_us_median %.2f us baseline=" BENCH_BASE_QR16X6 "\n",
         pct(samples, n, 0.5));
  printf("BENCH daemon.online_solve_160obs_us_p99 %.2f us baseline=" BENCH_BASE_QR16X6 "\n",
         pct(samples, n, 0.99));
  return 0;
}

int main(void)
{
  he_log_init("bench_daemon", HE_LOG_WARN);
  bench_baseline_qr16x6();
  if (bench_cycles("position", false) != 0) return 1;
  if (bench_cycles("pose", true) != 0) return 1;
  if (bench_online() != 0) return 1;
  if (bench_process() != 0) return 1;
  return 0;
}
