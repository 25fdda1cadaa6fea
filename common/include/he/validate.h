/* he/validate.h — checks every decoded message before use (DESIGN.md §5: no process crashes on
 * a malformed message; it counts it, reports it and goes on).
 *
 * Each he_validate_<type>() checks array counts against the type's bounds, that every number is
 * finite, that enum-like fields are in range and that strings are bounded. It returns 0 when the
 * message may be used, or a negative HE_EINVAL and writes a one-line reason naming the field
 * into why (size whylen; may be NULL).
 *
 * he_decode_<type>() decodes a raw payload (as received on a channel) into *out and validates
 * it: 0, or HE_EDECODE (truncated, wrong fingerprint, huge length field: the decoder refused it)
 * or HE_EINVAL (decoded but invalid). On success the caller owns *out and must call
 * handeye_<type>_decode_cleanup(out); on failure nothing is left to free. */
/* How he_decode_<type>() decides (the LCM 1.3.1 C decoder trusts its input: a huge count makes
 * it malloc gigabytes, a negative string length crashes it, a cut payload leaks), so each payload
 * is first walked field by field before that decoder ever sees it:
 *   HE_EDECODE  payload shorter than its fields, fingerprint of another type, a count or string
 *               length that is negative or larger than the bytes left, a string without its
 *               terminating NUL or with an embedded NUL, bytes left over after the message;
 *   HE_EINVAL   a count above the type's MAX_* or a string above its bound (found before any
 *               allocation), then everything he_validate_<type>() checks.
 * Nothing is allocated for a payload that fails the walk; the decoder allocates only what the
 * payload really holds. Cost: one pass over the fields, and for a stereo_image_t mostly the
 * decoder's copy of the pixels, which he_view_stereo_image() avoids; bench_common's
 * common.decode_validate_* figures (`make bench`, build/bench.json) time it.
 * The reason names the field as "<type>.<field>[index]", e.g. "twist_t.v_mmps[1] is nan",
 * "features_t.features[3].name is longer than 63 chars". Validation also checks: utime, seq and
 * counters >= 0; quaternions and line directions unit within 1e-3; names (HE_NAME_MAX fields)
 * printable ASCII without spaces, and non-empty and unique within their array; positions within +-HE_COORD_MAX_MM; twist: MODE_STOP has zero v and w,
 * |v| <= HE_TWIST_MAX_V_MMPS, |w| <= HE_TWIST_MAX_W_RADPS, MODE_STATIC has granularity_s in
 * (0, 10]; images: camera == index, 1 <= width, height <= HE_IMAGE_MAX_DIM, stride >= width,
 * size == stride * height, FORMAT_GRAY8; ids > 0 where the .lcm says so; commands
 * (skill_request_t, tracker_command_t, sim_control_t, gripper_command_t) and ack_t: a non-empty sender (a name) and
 * seq > 0. All functions are
 * reentrant; he_validate_<type>() allocates nothing. */
#ifndef HE_VALIDATE_H
#define HE_VALIDATE_H
#include <stddef.h>

#include "lcmtypes/handeye_ack_t.h"
#include "lcmtypes/handeye_arm_state_t.h"
#include "lcmtypes/handeye_calibration_t.h"
#include "lcmtypes/handeye_features_t.h"
#include "lcmtypes/handeye_gripper_command_t.h"
#include "lcmtypes/handeye_heartbeat_t.h"
#include "lcmtypes/handeye_sim_control_t.h"
#include "lcmtypes/handeye_sim_truth_t.h"
#include "lcmtypes/handeye_skill_request_t.h"
#include "lcmtypes/handeye_status_t.h"
#include "lcmtypes/handeye_stereo_image_t.h"
#include "lcmtypes/handeye_tracker_command_t.h"
#include "lcmtypes/handeye_twist_t.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { HE_OK = 0, HE_EDECODE = -1, HE_EINVAL = -2 };

#define HE_NAME_MAX     63      /* feature, point, line and process names */
#define HE_TEXT_MAX     255     /* detail, message, step names */
#define HE_TASK_MAX     65535   /* skill_request_t.task_text */
#define HE_IMAGE_MAX_DIM 4096
#define HE_TWIST_MAX_V_MMPS  2000.0   /* absurd-magnitude bounds on a twist */
#define HE_TWIST_MAX_W_RADPS 10.0
#define HE_COORD_MAX_MM      1.0e6    /* any position beyond 1 km is absurd */

int he_validate_stereo_image(const handeye_stereo_image_t *m, char *why, size_t whylen);
int he_validate_features(const handeye_features_t *m, char *why, size_t whylen);
int he_validate_twist(const handeye_twist_t *m, char *why, size_t whylen);
int he_validate_arm_state(const handeye_arm_state_t *m, char *why, size_t whylen);
int he_validate_skill_request(const handeye_skill_request_t *m, char *why, size_t whylen);
int he_validate_status(const handeye_status_t *m, char *why, size_t whylen);
int he_validate_heartbeat(const handeye_heartbeat_t *m, char *why, size_t whylen);
int he_validate_sim_truth(const handeye_sim_truth_t *m, char *why, size_t whylen);
int he_validate_sim_control(const handeye_sim_control_t *m, char *why, size_t whylen);
int he_validate_tracker_command(const handeye_tracker_command_t *m, char *why, size_t whylen);
int he_validate_gripper_command(const handeye_gripper_command_t *m, char *why, size_t whylen);
int he_validate_ack(const handeye_ack_t *m, char *why, size_t whylen);
int he_validate_calibration(const handeye_calibration_t *m, char *why, size_t whylen);

int he_decode_stereo_image(const void *buf, size_t len, handeye_stereo_image_t *out, char *why, size_t whylen);
int he_decode_features(const void *buf, size_t len, handeye_features_t *out, char *why, size_t whylen);
int he_decode_twist(const void *buf, size_t len, handeye_twist_t *out, char *why, size_t whylen);
int he_decode_arm_state(const void *buf, size_t len, handeye_arm_state_t *out, char *why, size_t whylen);
int he_decode_skill_request(const void *buf, size_t len, handeye_skill_request_t *out, char *why, size_t whylen);
int he_decode_status(const void *buf, size_t len, handeye_status_t *out, char *why, size_t whylen);
int he_decode_heartbeat(const void *buf, size_t len, handeye_heartbeat_t *out, char *why, size_t whylen);
int he_decode_sim_truth(const void *buf, size_t len, handeye_sim_truth_t *out, char *why, size_t whylen);
int he_decode_sim_control(const void *buf, size_t len, handeye_sim_control_t *out, char *why, size_t whylen);
int he_decode_tracker_command(const void *buf, size_t len, handeye_tracker_command_t *out, char *why, size_t whylen);
int he_decode_gripper_command(const void *buf, size_t len, handeye_gripper_command_t *out, char *why,
                              size_t whylen);
int he_decode_ack(const void *buf, size_t len, handeye_ack_t *out, char *why, size_t whylen);
int he_decode_calibration(const void *buf, size_t len, handeye_calibration_t *out, char *why,
                          size_t whylen);

/* Decodes a stereo_image_t payload in place, without copying the pixels: the walk of
 * he_decode_stereo_image() (fingerprint, every length against the len bytes of buf, no trailing
 * bytes), then he_validate_stereo_image(), with the same codes and reasons. On success
 * out->source and out->images[i].data point into buf (the source's NUL included); nothing is
 * allocated, *out is valid as long as buf is, and it must never be passed to
 * handeye_stereo_image_t_decode_cleanup(). The pointers are not const only because the LCM
 * struct's are: nothing may write through them. On failure *out is zeroed. */
int he_view_stereo_image(const void *buf, size_t len, handeye_stereo_image_t *out, char *why, size_t whylen);

#ifdef __cplusplus
}
#endif
#endif
