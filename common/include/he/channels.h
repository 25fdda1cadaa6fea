/* he/channels.h — LCM channel names (DESIGN.md §2), in one place.
 *
 * A config may set a prefix so two systems share one network: the channel used is
 * prefix + base name, e.g. "LAB2_" + "HANDEYE_TWIST". */
#ifndef HE_CHANNELS_H
#define HE_CHANNELS_H
#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HE_CHANNEL_IMAGES          "HANDEYE_IMAGES"          /* handeye_stereo_image_t */
#define HE_CHANNEL_FEATURES        "HANDEYE_FEATURES"        /* handeye_features_t */
#define HE_CHANNEL_TWIST           "HANDEYE_TWIST"           /* handeye_twist_t */
#define HE_CHANNEL_ARM_STATE       "HANDEYE_ARM_STATE"       /* handeye_arm_state_t */
#define HE_CHANNEL_SKILL           "HANDEYE_SKILL"           /* handeye_skill_request_t */
#define HE_CHANNEL_STATUS          "HANDEYE_STATUS"          /* handeye_status_t */
#define HE_CHANNEL_HEARTBEAT       "HANDEYE_HEARTBEAT"       /* handeye_heartbeat_t */
#define HE_CHANNEL_SIM_TRUTH       "HANDEYE_SIM_TRUTH"       /* handeye_sim_truth_t */
#define HE_CHANNEL_SIM_CONTROL     "HANDEYE_SIM_CONTROL"     /* handeye_sim_control_t */
#define HE_CHANNEL_TRACKER_COMMAND "HANDEYE_TRACKER_COMMAND" /* handeye_tracker_command_t */
#define HE_CHANNEL_ACK             "HANDEYE_ACK"             /* handeye_ack_t */

#define HE_CHANNEL_PREFIX_MAX 32
#define HE_CHANNEL_NAME_MAX   64

/* Writes prefix + base into out (size n). prefix may be NULL or "". A prefix must be at most
 * HE_CHANNEL_PREFIX_MAX chars of [A-Za-z0-9_]. Returns 0, or -1 if the prefix is invalid or
 * the result does not fit. */
int he_channel_name(char *out, size_t n, const char *prefix, const char *base);

#ifdef __cplusplus
}
#endif
#endif
