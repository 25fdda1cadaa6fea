/* bench_plant — plant_sim's figures (BENCH lines, see the common brief):
 *   real-time factor headless (physics + control, no rendering), stereo render time, the
 *   publish of a stereo frame (udpm, port 7739, no receiver), CPU use of the real process at
 *   20 Hz rendering, tracking error of a 5 cm/s twist, dead-man stop time. The stereo render
 *   time is also given for a scene of blocks with the gripper on the tool: argv[1], by default
 *   config/scenes/tower.ini.
 * Run from the repository root (config/plant.ini). */
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "bench_baseline.h"
#include "he/log.h"
#include "he/time.h"
#include "sim_frame.h"
#include "sim_world.h"

/* The default world with the noise override, and with a scene (NULL: the default) and the
 * parallel gripper. */
static sim_world_t *world_in(const char *noise, const char *scene)
{
  char err[512], sc[4096];
  snprintf(sc, sizeof sc, "sim.scene=%s", scene ? scene : "");
  const char *ov[3] = {noise, sc, "sim.gripper=parallel"};
  sim_world_t *w = sim_world_create("config/plant.ini", ov, scene ? 3 : 1, err, sizeof err);
  if (!w) {
    fprintf(stderr, "bench_plant: %s\n", err);
    exit(1);
  }
  return w;
}

static sim_world_t *world(const char *noise) { return world_in(noise, NULL); }

static handeye_twist_t dyn(double vy)
{
  handeye_twist_t t;
  memset(&t, 0, sizeof t);
  t.mode = HANDEYE_TWIST_T_MODE_DYNAMIC;
  t.v_mmps[1] = vy;
  return t;
}

static int cmp_d(const void *a, const void *b)
{
  double x = *(const double *)a, y = *(const double *)b;
  return x < y ? -1 : x > y;
}

/* 1. real-time factor, headless: 20 s simulated, twists at 10 Hz, back and forth */
static void bench_realtime(void)
{
  char why[256];
  sim_world_t *w = world("camera.noise_sigma=0");
  int64_t t0 = he_mono_us();
  for (int k = 0; k < 200; k++) {
    handeye_twist_t t = dyn((k / 20) % 2 ? -50 : 50);
    sim_world_twist(w, &t, why, sizeof why);
    for (int j = 0; j < 10; j++) sim_world_advance(w);
  }
  double wall = (he_mono_us() - t0) / 1e6;
  printf("BENCH plant.realtime_factor_headless %.1f x\n", 20.0 / wall);
  sim_world_destroy(w);
}

/* 2. render time of one stereo pair (default noise 2, noise 0, and noise 2 in the blocks' scene
 * with the gripper) */
static void bench_render(const char *blocks_scene)
{
  if (bench_baseline_memcpy_640x480(2) < 0) exit(1);
  static const char *const suffix[3] = {"", "_no_noise", "_blocks_gripper"};
  for (int pass = 0; pass < 3; pass++) {
    sim_world_t *w = world_in(pass == 1 ? "camera.noise_sigma=0" : "camera.noise_sigma=2",
                              pass == 2 ? blocks_scene : NULL);
    uint8_t *img = malloc(640 * 480);
    double ms[60];
    for (int k = 0; k < 60; k++) {
      int64_t t0 = he_mono_us();
      sim_world_render(w, 0, img);
      sim_world_render(w, 1, img);
      ms[k] = (he_mono_us() - t0) / 1e3;
    }
    qsort(ms, 60, sizeof ms[0], cmp_d);
    printf("BENCH plant.render_stereo_ms_median%s %.2f ms baseline=" BENCH_BASE_MEMCPY_STEREO "\n",
           suffix[pass], ms[30]);
    free(img);
    sim_world_destroy(w);
  }
}

/* 2b. the publish of one rendered stereo frame as HANDEYE_IMAGES, as the plant sends it (the
 * message the frame was rendered into, stamped), over udpm on a port of its own (the kernel's
 * copy of the datagrams included) */
static void bench_publish(void)
{
  lcm_t *lcm = lcm_create("udpm://239.255.76.67:7739?ttl=0");
  if (!lcm) {
    fprintf(stderr, "bench_plant: cannot join udpm port 7739: no publish figure\n");
    return;
  }
  sim_world_t *w = world("camera.noise_sigma=2");
  sim_frame_t f;
  char err[256];
  const int width[2] = {sim_world_camera(w, 0)->cfg.width, sim_world_camera(w, 1)->cfg.width};
  const int height[2] = {sim_world_camera(w, 0)->cfg.height, sim_world_camera(w, 1)->cfg.height};
  if (sim_frame_init(&f, sim_world_config(w)->source, width, height, err, sizeof err) != 0) {
    fprintf(stderr, "bench_plant: %s\n", err);
    exit(1);
  }
  for (int i = 0; i < 2; i++) sim_world_render(w, i, f.img[i]);
  enum { N = 200 };
  static double us[N];
  for (int k = 0; k < N; k++) {
    int64_t t0 = he_mono_us();
    sim_frame_stamp(&f, sim_world_utime(w), k);
    sim_frame_publish(&f, lcm, "HANDEYE_IMAGES");
    us[k] = (double)(he_mono_us() - t0);
  }
  qsort(us, N, sizeof us[0], cmp_d);
  printf("BENCH plant.publish_stereo_us_median %.1f us baseline=" BENCH_BASE_MEMCPY_STEREO "\n",
         us[N / 2]);
  sim_frame_fini(&f);
  sim_world_destroy(w);
  lcm_destroy(lcm);
}

/* 3. CPU use of the process itself at 20 Hz rendering, real time, 5 s; argv0: this bench, the
 * plant is ../bin/handeye-plant beside it */
static void bench_cpu(const char *argv0)
{
  char exe[4096];
  snprintf(exe, sizeof exe, "%s", argv0);
  char *slash = strrchr(exe, '/');
  if (slash) strcpy(slash, "/../bin/handeye-plant");
  else snprintf(exe, sizeof exe, "build/bin/handeye-plant");
  pid_t pid = fork();
  if (pid == 0) {
    int devnull = open("/dev/null", 1);
    if (devnull >= 0) dup2(devnull, 2);
    execl(exe, exe, "--lcm-url", "udpm://239.255.76.67:7738?ttl=0", (char *)NULL);
    _exit(127);
  }
  sleep(5);
  kill(pid, SIGTERM);
  int st;
  struct rusage ru;
  wait4(pid, &st, 0, &ru);
  double cpu = ru.ru_utime.tv_sec + ru.ru_utime.tv_usec / 1e6 + ru.ru_stime.tv_sec + ru.ru_stime.tv_usec / 1e6;
  if (WIFEXITED(st) && WEXITSTATUS(st) == 0)
    printf("BENCH plant.cpu_percent_at_20hz_rendering %.1f %%\n", cpu / 5.0 * 100);
  else
    fprintf(stderr, "bench_plant: %s did not run (status %d)\n", exe, st);
}

/* 4. tracking of a 5 cm/s twist: position error against the ideal line after the ramp */
static void bench_track(sim_world_t *w)
{
  char why[256];
  handeye_twist_t t = dyn(-50);
  sim_tf_t A, T;
  double max_e = 0, sum2 = 0;
  int n = 0;
  for (int k = 0; k < 20; k++) {
    sim_world_twist(w, &t, why, sizeof why);
    for (int j = 0; j < 10; j++) {
      sim_world_advance(w);
      if (k == 5 && j == 0) sim_world_tool_true(w, &A);
      if (k > 5 || (k == 5 && j > 0)) {
        sim_world_tool_true(w, &T);
        double dt = (double)(k - 5) * 0.1 + j * 0.01;
        double ideal[3] = {A.p[0], A.p[1] - 50 * dt, A.p[2]}, d[3];
        sim_v3_sub(T.p, ideal, d);
        double e = sim_v3_norm(d);
        max_e = e > max_e ? e : max_e;
        sum2 += e * e;
        n++;
      }
    }
  }
  sim_world_tool_true(w, &T);
  double vy = (T.p[1] - A.p[1]) / 1.49;   /* 149 control periods */
  printf("BENCH plant.track_5cmps_pos_err_max %.4f mm\n", max_e);
  printf("BENCH plant.track_5cmps_pos_err_rms %.4f mm\n", sqrt(sum2 / n));
  printf("BENCH plant.track_5cmps_vel_err %.3f %%\n", fabs(vy + 50) / 50 * 100);
}

/* 5. dead-man: stop sending (after bench_track on w) */
static void bench_deadman(sim_world_t *w)
{
  sim_tf_t T;
  int64_t last = sim_world_ctrl(w)->last_twist_us, trip = -1, rest = -1;
  while (sim_world_time_us(w) < last + 1000000) {
    int64_t now = sim_world_time_us(w);
    sim_world_advance(w);
    double v[3], om[3];
    sim_arm_true_tool(sim_world_arm(w), &T, v, om);
    if (trip < 0 && sim_world_ctrl(w)->state == HANDEYE_ARM_STATE_T_STATE_DEADMAN) trip = now;
    if (trip >= 0 && rest < 0 && sim_v3_norm(v) < 0.5) rest = sim_world_time_us(w);
  }
  printf("BENCH plant.deadman_trip_ms %.1f ms\n", (trip - last) / 1e3);
  printf("BENCH plant.deadman_stop_ms %.1f ms\n", (rest - last) / 1e3);
}

int main(int argc, char **argv)
{
  he_log_init("bench_plant", HE_LOG_ERROR);
  bench_realtime();
  bench_render(argc > 1 ? argv[1] : "config/scenes/tower.ini");
  bench_publish();
  bench_cpu(argv[0]);
  sim_world_t *w = world("camera.noise_sigma=0");
  bench_track(w);
  bench_deadman(w);
  sim_world_destroy(w);
  return 0;
}
