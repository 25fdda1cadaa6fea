/* recv_validate — an LCM receiver for integration tests: subscribes to every handeye channel
 * on URL, decodes and validates each message with he_decode_<type>, prints one line per message
 * ("RECV <channel> ok" / "RECV <channel> rejected: <why>" / "RECV <channel> unexpected"), and
 * exits 0 once every channel delivered one valid message and at least MIN_S seconds passed
 * (default 0: at once), 1 on a rejection, an unexpected channel or after TIMEOUT_S seconds.
 * usage: recv_validate URL TIMEOUT_S [MIN_S] */
#include <lcm/lcm.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "he/channels.h"
#include "he/proc.h"
#include "he/time.h"
#include "he/validate.h"

#define DECODER(nm, type)                                                            \
  static int dec_##nm(const void *b, size_t n, char *why, size_t wl)                 \
  {                                                                                  \
    handeye_##type m;                                                                \
    int rc = he_decode_##nm(b, n, &m, why, wl);                                      \
    if (rc == 0) handeye_##type##_decode_cleanup(&m);                                \
    return rc;                                                                       \
  }
DECODER(stereo_image, stereo_image_t)
DECODER(features, features_t)
DECODER(twist, twist_t)
DECODER(arm_state, arm_state_t)
DECODER(skill_request, skill_request_t)
DECODER(status, status_t)
DECODER(heartbeat, heartbeat_t)
DECODER(sim_truth, sim_truth_t)
DECODER(sim_control, sim_control_t)
DECODER(tracker_command, tracker_command_t)
DECODER(ack, ack_t)
DECODER(gripper_command, gripper_command_t)
DECODER(calibration, calibration_t)

static struct {
  const char *channel;
  int (*decode)(const void *, size_t, char *, size_t);
  int ok;
} chans[] = {
    {HE_CHANNEL_IMAGES, dec_stereo_image, 0},     {HE_CHANNEL_FEATURES, dec_features, 0},
    {HE_CHANNEL_TWIST, dec_twist, 0},             {HE_CHANNEL_ARM_STATE, dec_arm_state, 0},
    {HE_CHANNEL_SKILL, dec_skill_request, 0},     {HE_CHANNEL_STATUS, dec_status, 0},
    {HE_CHANNEL_HEARTBEAT, dec_heartbeat, 0},     {HE_CHANNEL_SIM_TRUTH, dec_sim_truth, 0},
    {HE_CHANNEL_SIM_CONTROL, dec_sim_control, 0}, {HE_CHANNEL_TRACKER_COMMAND, dec_tracker_command, 0},
    {HE_CHANNEL_ACK, dec_ack, 0},                 {HE_CHANNEL_GRIPPER_COMMAND, dec_gripper_command, 0},
    {HE_CHANNEL_CALIBRATION, dec_calibration, 0},
};
#define NCH ((int)(sizeof chans / sizeof chans[0]))
static int g_bad;

static void on_msg(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
  (void)user;
  for (int i = 0; i < NCH; i++) {
    if (strcmp(channel, chans[i].channel) != 0) continue;
    char why[256] = "";
    if (chans[i].decode(rbuf->data, rbuf->data_size, why, sizeof why) == 0) {
      if (!chans[i].ok) printf("RECV %s ok\n", channel);
      chans[i].ok = 1;
    } else {
      printf("RECV %s rejected: %s\n", channel, why);
      g_bad = 1;
    }
    fflush(stdout);
    return;
  }
  printf("RECV %s unexpected\n", channel);
  fflush(stdout);
  g_bad = 1;
}

int main(int argc, char **argv)
{
  if (argc != 3 && argc != 4) {
    fprintf(stderr, "usage: recv_validate URL TIMEOUT_S [MIN_S]\n");
    return 2;
  }
  double timeout_s = atof(argv[2]);
  double min_s = argc == 4 ? atof(argv[3]) : 0;
  lcm_t *lcm = lcm_create(argv[1]);
  if (!lcm) {
    fprintf(stderr, "recv_validate: cannot start LCM on %s\n", argv[1]);
    return 1;
  }
  lcm_subscribe(lcm, ".*", on_msg, NULL);
  printf("RECV ready\n");
  fflush(stdout);
  int64_t start = he_mono_us();
  int64_t end = start + (int64_t)(timeout_s * 1e6);
  int done = 0;
  while (!g_bad && !done && he_mono_us() < end) {
    he_lcm_handle_timeout(lcm, -1, 100);
    done = 1;
    for (int i = 0; i < NCH; i++) done &= chans[i].ok;
    if (he_mono_us() - start < (int64_t)(min_s * 1e6)) done = 0;
  }
  lcm_destroy(lcm);
  if (done && !g_bad) {
    printf("RECV all %d channels valid\n", NCH);
    return 0;
  }
  if (!done) printf("RECV timeout after %.1f s\n", timeout_s);
  return 1;
}
