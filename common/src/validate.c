/* validate.c — decode + validate every handeye message type (see he/validate.h).
 *
 * Why a wire pre-scan: the LCM 1.3.1 C decoder trusts the payload. A count field of 0x7fffffff
 * makes it malloc gigabytes, a negative one wraps to a huge size_t, a negative string length is
 * passed to malloc and memcpy, a string without its NUL is left unterminated, and a payload cut
 * short leaks whatever was allocated before the cut (it returns without cleanup, and its cleanup
 * cannot be run on a half-filled struct). So each payload is first walked field by field,
 * mirroring the .lcm layout, checking the fingerprint, every length against the bytes that
 * remain, every count against its MAX_* and every string's terminator. Only a payload that passed
 * is handed to handeye_<type>_decode(), which then cannot fail, and the decoded struct is then
 * validated (finite numbers, enums, strings, structure). A stereo_image_t's walk also reads its
 * fields, so he_view_stereo_image() stops there: the struct points into the payload and the
 * decoder's copy of 600 KB of pixels per pair is never made. */
#include "he/validate.h"

#include <inttypes.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

/* ---- reasons ---------------------------------------------------------------------------- */

typedef struct {
  char *why;
  size_t whylen;
} why_t;

__attribute__((format(printf, 3, 4))) static int fail(why_t *w, int code, const char *fmt, ...)
{
  if (w->why && w->whylen) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(w->why, w->whylen, fmt, ap);
    va_end(ap);
  }
  return code;
}

static const char *nonfinite_word(double v)
{
  if (isnan(v)) return "nan";
  return v > 0 ? "inf" : "-inf";
}

/* ---- semantic checks on a decoded (or locally built) struct ------------------------------- */

/* Each returns 0 or HE_EINVAL with the reason written; `f` is the field's full name. */
static int chk_finite(why_t *w, const char *f, double v)
{
  if (!isfinite(v)) return fail(w, HE_EINVAL, "%s is %s", f, nonfinite_word(v));
  return 0;
}

static int chk_finite_arr(why_t *w, const char *f, const double *a, int n)
{
  for (int i = 0; i < n; i++)
    if (!isfinite(a[i])) return fail(w, HE_EINVAL, "%s[%d] is %s", f, i, nonfinite_word(a[i]));
  return 0;
}

/* Row i of a 2-D array (double **) or of a fixed [n][m] array. */
static int chk_finite_row(why_t *w, const char *f, int i, const double *a, int m)
{
  for (int j = 0; j < m; j++)
    if (!isfinite(a[j])) return fail(w, HE_EINVAL, "%s[%d][%d] is %s", f, i, j, nonfinite_word(a[j]));
  return 0;
}

static int chk_abs_max(why_t *w, const char *f, const double *a, int n, double max, const char *unit)
{
  for (int i = 0; i < n; i++)
    if (fabs(a[i]) > max)
      return fail(w, HE_EINVAL, "%s[%d] = %g exceeds +-%g %s", f, i, a[i], max, unit);
  return 0;
}

static int chk_abs_max_row(why_t *w, const char *f, int i, const double *a, int m, double max, const char *unit)
{
  for (int j = 0; j < m; j++)
    if (fabs(a[j]) > max)
      return fail(w, HE_EINVAL, "%s[%d][%d] = %g exceeds +-%g %s", f, i, j, a[j], max, unit);
  return 0;
}

static int chk_range(why_t *w, const char *f, long long v, long long lo, long long hi)
{
  if (v < lo || v > hi) return fail(w, HE_EINVAL, "%s = %lld is out of range [%lld, %lld]", f, v, lo, hi);
  return 0;
}

static int chk_nonneg(why_t *w, const char *f, long long v)
{
  if (v < 0) return fail(w, HE_EINVAL, "%s = %lld is negative", f, v);
  return 0;
}

static int chk_nonneg_d(why_t *w, const char *f, double v)
{
  if (v < 0) return fail(w, HE_EINVAL, "%s = %g is negative", f, v);
  return 0;
}

static int chk_bool(why_t *w, const char *f, int8_t v)
{
  if (v != 0 && v != 1) return fail(w, HE_EINVAL, "%s = %d is not a boolean (0 or 1)", f, v);
  return 0;
}

/* Names (feature, point, line, process, source, role) end up in log lines and lookups: printable
 * ASCII without spaces. Returns the index of the first bad char, or -1. */
static int name_bad_char(const char *s, size_t n)
{
  for (size_t i = 0; i < n; i++)
    if (s[i] <= ' ' || s[i] > '~') return (int)i;
  return -1;
}

static int chk_str(why_t *w, const char *f, const char *s, size_t max, bool nonempty)
{
  if (!s) return fail(w, HE_EINVAL, "%s is NULL", f);
  size_t n = strnlen(s, max + 1);
  if (n > max) return fail(w, HE_EINVAL, "%s is longer than %zu chars", f, max);
  if (nonempty && n == 0) return fail(w, HE_EINVAL, "%s is empty", f);
  int bad = max == HE_NAME_MAX ? name_bad_char(s, n) : -1;
  if (bad >= 0)
    return fail(w, HE_EINVAL, "%s has a space or non-printable char (0x%02x) at %d", f, (unsigned char)s[bad], bad);
  return 0;
}

static int chk_count(why_t *w, const char *f, int32_t n, int32_t max, const void *arr)
{
  if (n < 0) return fail(w, HE_EINVAL, "%s = %d is negative", f, (int)n);
  if (n > max) return fail(w, HE_EINVAL, "%s = %d exceeds its maximum %d", f, (int)n, (int)max);
  if (n > 0 && !arr) return fail(w, HE_EINVAL, "%s = %d but its array is NULL", f, (int)n);
  return 0;
}

/* One count for several arrays (LCM arrays sharing a length field). */
static int chk_counts(why_t *w, const char *f, int32_t n, int32_t max, const void *const *arrs, int narrs)
{
  for (int k = 0; k < narrs; k++) {
    int rc = chk_count(w, f, n, max, arrs[k]);
    if (rc) return rc;
  }
  return 0;
}

/* n rows of 3 coordinates, mm: finite and within +-HE_COORD_MAX_MM. */
static int chk_coord_rows(why_t *w, const char *f, double *const *rows, int n)
{
  for (int i = 0; i < n; i++) {
    int rc = chk_finite_row(w, f, i, rows[i], 3);
    if (!rc) rc = chk_abs_max_row(w, f, i, rows[i], 3, HE_COORD_MAX_MM, "mm");
    if (rc) return rc;
  }
  return 0;
}

/* utime and seq of a message type that has both. */
static int chk_stamp(why_t *w, const char *type, long long utime, long long seq)
{
  if (utime < 0) return fail(w, HE_EINVAL, "%s.utime = %lld is negative", type, utime);
  if (seq < 0) return fail(w, HE_EINVAL, "%s.seq = %lld is negative", type, seq);
  return 0;
}

static int chk_unit_quat(why_t *w, const char *f, const double q[4])
{
  double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (fabs(n - 1.0) > 1e-3) return fail(w, HE_EINVAL, "%s is not a unit quaternion (|q| = %g)", f, n);
  return 0;
}

/* Row i of an array of unit vectors (m = 3) or unit quaternions (m = 4). */
static int chk_unit_row(why_t *w, const char *f, int i, const double *v, int m)
{
  double s = 0;
  for (int j = 0; j < m; j++) s += v[j] * v[j];
  double n = sqrt(s);
  if (fabs(n - 1.0) > 1e-3)
    return fail(w, HE_EINVAL, "%s[%d] is not a unit %s (|%s| = %g)", f, i, m == 4 ? "quaternion" : "vector",
                m == 4 ? "q" : "v", n);
  return 0;
}

/* Names of one array must be non-empty, bounded and unique. */
static int chk_names(why_t *w, const char *f, char *const *names, int n)
{
  for (int i = 0; i < n; i++) {
    if (!names[i]) return fail(w, HE_EINVAL, "%s[%d] is NULL", f, i);
    size_t len = strnlen(names[i], HE_NAME_MAX + 1);
    if (len > HE_NAME_MAX) return fail(w, HE_EINVAL, "%s[%d] is longer than %d chars", f, i, HE_NAME_MAX);
    if (len == 0) return fail(w, HE_EINVAL, "%s[%d] is empty", f, i);
    int bad = name_bad_char(names[i], len);
    if (bad >= 0)
      return fail(w, HE_EINVAL, "%s[%d] has a space or non-printable char (0x%02x) at %d", f, i,
                  (unsigned char)names[i][bad], bad);
    for (int j = 0; j < i; j++)
      if (strcmp(names[i], names[j]) == 0)
        return fail(w, HE_EINVAL, "%s[%d] \"%s\" repeats %s[%d]", f, i, names[i], f, j);
  }
  return 0;
}

/* Command delivery (ack_t.lcm): a non-empty sender id and a positive sequence number. */
static int chk_sender_seq(why_t *w, const char *type, const char *sender, int64_t seq)
{
  char f[64];
  snprintf(f, sizeof f, "%s.sender", type);
  int rc = chk_str(w, f, sender, HE_NAME_MAX, true);
  if (rc) return rc;
  if (seq <= 0) return fail(w, HE_EINVAL, "%s.seq = %lld must be > 0", type, (long long)seq);
  return 0;
}

#define TRY(expr)        \
  do {                   \
    int rc_ = (expr);    \
    if (rc_) return rc_; \
  } while (0)

static int chk_null(why_t *w, const char *type, const void *m)
{
  if (!m) return fail(w, HE_EINVAL, "%s is NULL", type);
  return 0;
}

/* The opening checks of a validator: `m` is not NULL and, for a stamped type, utime and seq are
 * not negative; for a command, utime is not negative and sender and seq identify it. Declares
 * the reason buffer `w` from the validator's why/whylen. */
#define OPEN_STAMPED(type)      \
  why_t w = {why, whylen};      \
  TRY(chk_null(&w, type, m));   \
  TRY(chk_stamp(&w, type, m->utime, m->seq))

#define OPEN_COMMAND(type)                        \
  why_t w = {why, whylen};                        \
  TRY(chk_null(&w, type, m));                     \
  TRY(chk_nonneg(&w, type ".utime", m->utime));   \
  TRY(chk_sender_seq(&w, type, m->sender, m->seq))

/* ---- per type --------------------------------------------------------------------------- */

int he_validate_stereo_image(const handeye_stereo_image_t *m, char *why, size_t whylen)
{
  OPEN_STAMPED("stereo_image_t");
  TRY(chk_str(&w, "stereo_image_t.source", m->source, HE_NAME_MAX, false));
  for (int i = 0; i < 2; i++) {
    const handeye_camera_image_t *im = &m->images[i];
    if (im->camera != i)
      return fail(&w, HE_EINVAL, "stereo_image_t.images[%d].camera = %d, must be %d", i, im->camera, i);
    if (im->width < 1 || im->width > HE_IMAGE_MAX_DIM)
      return fail(&w, HE_EINVAL, "stereo_image_t.images[%d].width = %d is out of range [1, %d]", i,
                  (int)im->width, HE_IMAGE_MAX_DIM);
    if (im->height < 1 || im->height > HE_IMAGE_MAX_DIM)
      return fail(&w, HE_EINVAL, "stereo_image_t.images[%d].height = %d is out of range [1, %d]", i,
                  (int)im->height, HE_IMAGE_MAX_DIM);
    if (im->stride < im->width)
      return fail(&w, HE_EINVAL, "stereo_image_t.images[%d].stride = %d is less than width %d", i,
                  (int)im->stride, (int)im->width);
    if (im->pixelformat != HANDEYE_CAMERA_IMAGE_T_FORMAT_GRAY8)
      return fail(&w, HE_EINVAL, "stereo_image_t.images[%d].pixelformat = %d is unknown", i, im->pixelformat);
    int64_t want = (int64_t)im->stride * im->height;
    if ((int64_t)im->size != want)
      return fail(&w, HE_EINVAL, "stereo_image_t.images[%d].size = %d, must be stride*height = %" PRId64, i,
                  (int)im->size, want);
    if (!im->data) return fail(&w, HE_EINVAL, "stereo_image_t.images[%d].data is NULL", i);
  }
  return 0;
}

/* Per feature: formats a field name only when failing (this runs at 20 Hz on 64 features). */
static int chk_feature_name(why_t *w, const handeye_features_t *m, int i)
{
  const handeye_feature_t *ft = &m->features[i];
  if (!ft->name) return fail(w, HE_EINVAL, "features_t.features[%d].name is NULL", i);
  size_t len = strnlen(ft->name, HE_NAME_MAX + 1);
  if (len > HE_NAME_MAX)
    return fail(w, HE_EINVAL, "features_t.features[%d].name is longer than %d chars", i, HE_NAME_MAX);
  if (len == 0) return fail(w, HE_EINVAL, "features_t.features[%d].name is empty", i);
  int bad = name_bad_char(ft->name, len);
  if (bad >= 0)
    return fail(w, HE_EINVAL, "features_t.features[%d].name has a space or non-printable char (0x%02x) at %d", i,
                (unsigned char)ft->name[bad], bad);
  for (int j = 0; j < i; j++)
    if (strcmp(ft->name, m->features[j].name) == 0)
      return fail(w, HE_EINVAL, "features_t.features[%d].name \"%s\" repeats features[%d]", i, ft->name, j);
  return 0;
}

static int chk_feature_enums(why_t *w, const handeye_feature_t *ft, int i)
{
  if (ft->kind < HANDEYE_FEATURE_T_KIND_POINT || ft->kind > HANDEYE_FEATURE_T_KIND_LINE)
    return fail(w, HE_EINVAL, "features_t.features[%d].kind = %d is out of range [%d, %d]", i, ft->kind,
                HANDEYE_FEATURE_T_KIND_POINT, HANDEYE_FEATURE_T_KIND_LINE);
  for (int c = 0; c < 2; c++)
    if (ft->status[c] < HANDEYE_FEATURE_T_STATUS_OK || ft->status[c] > HANDEYE_FEATURE_T_STATUS_LOST)
      return fail(w, HE_EINVAL, "features_t.features[%d].status[%d] = %d is out of range [%d, %d]", i, c,
                  ft->status[c], HANDEYE_FEATURE_T_STATUS_OK, HANDEYE_FEATURE_T_STATUS_LOST);
  return 0;
}

static int chk_feature_values(why_t *w, const handeye_feature_t *ft, int i)
{
  const struct {
    const char *n;
    const double *a;
  } arrs[] = {{"u_px", ft->u_px}, {"v_px", ft->v_px}, {"nx", ft->nx},         {"ny", ft->ny},
              {"d_px", ft->d_px}, {"sigma_px", ft->sigma_px}};
  for (size_t k = 0; k < sizeof arrs / sizeof arrs[0]; k++)
    for (int c = 0; c < 2; c++)
      if (!isfinite(arrs[k].a[c]))
        return fail(w, HE_EINVAL, "features_t.features[%d].%s[%d] is %s", i, arrs[k].n, c,
                    nonfinite_word(arrs[k].a[c]));
  for (int c = 0; c < 2; c++) {
    if (ft->sigma_px[c] < 0)
      return fail(w, HE_EINVAL, "features_t.features[%d].sigma_px[%d] = %g is negative", i, c, ft->sigma_px[c]);
    if (ft->kind == HANDEYE_FEATURE_T_KIND_LINE && ft->status[c] != HANDEYE_FEATURE_T_STATUS_LOST) {
      double n = hypot(ft->nx[c], ft->ny[c]);
      if (fabs(n - 1.0) > 1e-3)
        return fail(w, HE_EINVAL, "features_t.features[%d] (line) normal (nx, ny)[%d] is not unit (|n| = %g)", i,
                    c, n);
    }
  }
  return 0;
}

static int chk_feature_cmd(why_t *w, const handeye_feature_t *ft, int i)
{
  if (!ft->cmd_sender) return fail(w, HE_EINVAL, "features_t.features[%d].cmd_sender is NULL", i);
  size_t sl = strnlen(ft->cmd_sender, HE_NAME_MAX + 1);
  if (sl > HE_NAME_MAX)
    return fail(w, HE_EINVAL, "features_t.features[%d].cmd_sender is longer than %d chars", i, HE_NAME_MAX);
  if (sl > 0 && name_bad_char(ft->cmd_sender, sl) >= 0)
    return fail(w, HE_EINVAL, "features_t.features[%d].cmd_sender has a space or non-printable char", i);
  if (ft->cmd_seq < 0 || (sl == 0) != (ft->cmd_seq == 0))
    return fail(w, HE_EINVAL, "features_t.features[%d].cmd_seq = %lld with cmd_sender \"%s\" (both or neither)",
                i, (long long)ft->cmd_seq, ft->cmd_sender);
  return 0;
}

int he_validate_features(const handeye_features_t *m, char *why, size_t whylen)
{
  OPEN_STAMPED("features_t");
  TRY(chk_nonneg(&w, "features_t.process_us", m->process_us));
  TRY(chk_count(&w, "features_t.nfeatures", m->nfeatures, HANDEYE_FEATURES_T_MAX_FEATURES, m->features));
  for (int i = 0; i < m->nfeatures; i++) {
    const handeye_feature_t *ft = &m->features[i];
    TRY(chk_feature_name(&w, m, i));
    TRY(chk_feature_enums(&w, ft, i));
    TRY(chk_feature_values(&w, ft, i));
    TRY(chk_feature_cmd(&w, ft, i));
  }
  return 0;
}

int he_validate_twist(const handeye_twist_t *m, char *why, size_t whylen)
{
  OPEN_STAMPED("twist_t");
  TRY(chk_nonneg(&w, "twist_t.image_utime", m->image_utime));
  TRY(chk_range(&w, "twist_t.mode", m->mode, HANDEYE_TWIST_T_MODE_STOP, HANDEYE_TWIST_T_MODE_STATIC));
  TRY(chk_finite_arr(&w, "twist_t.v_mmps", m->v_mmps, 3));
  TRY(chk_finite_arr(&w, "twist_t.w_radps", m->w_radps, 3));
  TRY(chk_finite_arr(&w, "twist_t.a_mm", m->a_mm, 3));
  TRY(chk_finite(&w, "twist_t.granularity_s", m->granularity_s));
  TRY(chk_abs_max(&w, "twist_t.a_mm", m->a_mm, 3, HE_COORD_MAX_MM, "mm"));
  double v = sqrt(m->v_mmps[0] * m->v_mmps[0] + m->v_mmps[1] * m->v_mmps[1] + m->v_mmps[2] * m->v_mmps[2]);
  double om = sqrt(m->w_radps[0] * m->w_radps[0] + m->w_radps[1] * m->w_radps[1] + m->w_radps[2] * m->w_radps[2]);
  if (m->mode == HANDEYE_TWIST_T_MODE_STOP && (v != 0 || om != 0))
    return fail(&w, HE_EINVAL, "twist_t: MODE_STOP with nonzero velocity (|v_mmps| = %g, |w_radps| = %g)", v, om);
  if (v > HE_TWIST_MAX_V_MMPS)
    return fail(&w, HE_EINVAL, "twist_t.v_mmps: |v| = %g exceeds %g mm/s", v, HE_TWIST_MAX_V_MMPS);
  if (om > HE_TWIST_MAX_W_RADPS)
    return fail(&w, HE_EINVAL, "twist_t.w_radps: |w| = %g exceeds %g rad/s", om, HE_TWIST_MAX_W_RADPS);
  if (m->mode == HANDEYE_TWIST_T_MODE_STATIC && !(m->granularity_s > 0 && m->granularity_s <= 10.0))
    return fail(&w, HE_EINVAL, "twist_t.granularity_s = %g must be in (0, 10] s for MODE_STATIC", m->granularity_s);
  return 0;
}

int he_validate_arm_state(const handeye_arm_state_t *m, char *why, size_t whylen)
{
  OPEN_STAMPED("arm_state_t");
  TRY(chk_counts(&w, "arm_state_t.njoints", m->njoints, HANDEYE_ARM_STATE_T_MAX_JOINTS, (const void *[]){m->q_rad, m->qd_radps}, 2));
  TRY(chk_finite_arr(&w, "arm_state_t.q_rad", m->q_rad, m->njoints));
  TRY(chk_finite_arr(&w, "arm_state_t.qd_radps", m->qd_radps, m->njoints));
  TRY(chk_finite_arr(&w, "arm_state_t.tool_p_mm", m->tool_p_mm, 3));
  TRY(chk_finite_arr(&w, "arm_state_t.tool_q", m->tool_q, 4));
  TRY(chk_finite_arr(&w, "arm_state_t.tool_v_mmps", m->tool_v_mmps, 3));
  TRY(chk_finite_arr(&w, "arm_state_t.tool_w_radps", m->tool_w_radps, 3));
  TRY(chk_abs_max(&w, "arm_state_t.tool_p_mm", m->tool_p_mm, 3, HE_COORD_MAX_MM, "mm"));
  TRY(chk_unit_quat(&w, "arm_state_t.tool_q", m->tool_q));
  TRY(chk_range(&w, "arm_state_t.mode", m->mode, HANDEYE_TWIST_T_MODE_STOP, HANDEYE_TWIST_T_MODE_STATIC));
  TRY(chk_range(&w, "arm_state_t.state", m->state, HANDEYE_ARM_STATE_T_STATE_IDLE, HANDEYE_ARM_STATE_T_STATE_FAULT));
  TRY(chk_bool(&w, "arm_state_t.move_done", m->move_done));
  TRY(chk_nonneg(&w, "arm_state_t.last_twist_utime", m->last_twist_utime));
  TRY(chk_nonneg(&w, "arm_state_t.twists_accepted", m->twists_accepted));
  TRY(chk_nonneg(&w, "arm_state_t.twists_rejected", m->twists_rejected));
  TRY(chk_bool(&w, "arm_state_t.gripper_present", m->gripper_present));
  TRY(chk_bool(&w, "arm_state_t.gripper_close_cmd", m->gripper_close_cmd));
  TRY(chk_bool(&w, "arm_state_t.gripper_closed", m->gripper_closed));
  TRY(chk_finite(&w, "arm_state_t.gripper_width_mm", m->gripper_width_mm));
  TRY(chk_nonneg_d(&w, "arm_state_t.gripper_width_mm", m->gripper_width_mm));
  TRY(chk_range(&w, "arm_state_t.gripper_holding", m->gripper_holding, -1, HANDEYE_SIM_TRUTH_T_MAX_BLOCKS - 1));
  return 0;
}

int he_validate_skill_request(const handeye_skill_request_t *m, char *why, size_t whylen)
{
  OPEN_COMMAND("skill_request_t");
  if (m->id <= 0) return fail(&w, HE_EINVAL, "skill_request_t.id = %d must be > 0", (int)m->id);
  TRY(chk_range(&w, "skill_request_t.command", m->command, HANDEYE_SKILL_REQUEST_T_CMD_SKILL,
                HANDEYE_SKILL_REQUEST_T_CMD_SET_CAMERAS));
  TRY(chk_range(&w, "skill_request_t.skill", m->skill, HANDEYE_SKILL_REQUEST_T_SKILL_NONE,
                HANDEYE_SKILL_REQUEST_T_SKILL_MOVE));
  TRY(chk_str(&w, "skill_request_t.p", m->p, HE_NAME_MAX, false));
  TRY(chk_str(&w, "skill_request_t.s", m->s, HE_NAME_MAX, false));
  TRY(chk_str(&w, "skill_request_t.t", m->t, HE_NAME_MAX, false));
  TRY(chk_str(&w, "skill_request_t.l", m->l, HE_NAME_MAX, false));
  TRY(chk_str(&w, "skill_request_t.m", m->m, HE_NAME_MAX, false));
  TRY(chk_str(&w, "skill_request_t.x", m->x, HE_NAME_MAX, false));
  const struct {
    const char *n;
    double v;
  } d[] = {{"skill_request_t.k1", m->k1},
           {"skill_request_t.k2", m->k2},
           {"skill_request_t.kd", m->kd},
           {"skill_request_t.tolerance_px", m->tolerance_px},
           {"skill_request_t.dwell_s", m->dwell_s},
           {"skill_request_t.timeout_s", m->timeout_s}};
  for (size_t i = 0; i < sizeof d / sizeof d[0]; i++) {
    TRY(chk_finite(&w, d[i].n, d[i].v));
    TRY(chk_nonneg_d(&w, d[i].n, d[i].v));
  }
  TRY(chk_bool(&w, "skill_request_t.approach", m->approach));
  TRY(chk_str(&w, "skill_request_t.task_text", m->task_text, HE_TASK_MAX, false));
  TRY(chk_finite_arr(&w, "skill_request_t.move_mm", m->move_mm, 3));
  TRY(chk_finite_arr(&w, "skill_request_t.move_rot_rad", m->move_rot_rad, 3));
  TRY(chk_abs_max(&w, "skill_request_t.move_mm", m->move_mm, 3, HE_COORD_MAX_MM, "mm"));
  TRY(chk_abs_max(&w, "skill_request_t.move_rot_rad", m->move_rot_rad, 3, 2 * M_PI, "rad"));
  return 0;
}

int he_validate_status(const handeye_status_t *m, char *why, size_t whylen)
{
  OPEN_STAMPED("status_t");
  TRY(chk_nonneg(&w, "status_t.image_utime", m->image_utime));
  TRY(chk_nonneg(&w, "status_t.request_id", m->request_id));
  TRY(chk_range(&w, "status_t.state", m->state, HANDEYE_STATUS_T_STATE_IDLE, HANDEYE_STATUS_T_STATE_FAILED));
  TRY(chk_range(&w, "status_t.fault", m->fault, HANDEYE_STATUS_T_FAULT_NONE, HANDEYE_STATUS_T_FAULT_UNSTABLE_CALIBRATION));
  TRY(chk_range(&w, "status_t.skill", m->skill, HANDEYE_SKILL_REQUEST_T_SKILL_NONE, HANDEYE_SKILL_REQUEST_T_SKILL_MOVE));
  TRY(chk_range(&w, "status_t.step", m->step, -1, INT32_MAX));
  TRY(chk_nonneg(&w, "status_t.nsteps", m->nsteps));
  TRY(chk_str(&w, "status_t.step_name", m->step_name, HE_TEXT_MAX, false));
  TRY(chk_count(&w, "status_t.nerror", m->nerror, HANDEYE_STATUS_T_MAX_ERROR, m->error));
  TRY(chk_finite_arr(&w, "status_t.error", m->error, m->nerror));
  TRY(chk_finite(&w, "status_t.error_norm", m->error_norm));
  TRY(chk_finite(&w, "status_t.error_px", m->error_px));
  TRY(chk_finite(&w, "status_t.cond_j", m->cond_j));
  TRY(chk_finite(&w, "status_t.sigma_min", m->sigma_min));
  TRY(chk_counts(&w, "status_t.npoints", m->npoints, HANDEYE_STATUS_T_MAX_POINTS, (const void *[]){m->point_names, m->points_mm}, 2));
  TRY(chk_names(&w, "status_t.point_names", m->point_names, m->npoints));
  TRY(chk_coord_rows(&w, "status_t.points_mm", m->points_mm, m->npoints));
  TRY(chk_counts(&w, "status_t.nlines", m->nlines, HANDEYE_STATUS_T_MAX_LINES, (const void *[]){m->line_names, m->line_dirs}, 2));
  TRY(chk_names(&w, "status_t.line_names", m->line_names, m->nlines));
  for (int i = 0; i < m->nlines; i++) TRY(chk_finite_row(&w, "status_t.line_dirs", i, m->line_dirs[i], 3));
  TRY(chk_finite_arr(&w, "status_t.twist_v_mmps", m->twist_v_mmps, 3));
  TRY(chk_finite_arr(&w, "status_t.twist_w_radps", m->twist_w_radps, 3));
  TRY(chk_finite(&w, "status_t.latency_ms", m->latency_ms));
  TRY(chk_finite(&w, "status_t.compute_us", m->compute_us));
  TRY(chk_nonneg(&w, "status_t.rejected_features", m->rejected_features));
  TRY(chk_nonneg(&w, "status_t.rejected_arm", m->rejected_arm));
  TRY(chk_nonneg(&w, "status_t.rejected_requests", m->rejected_requests));
  TRY(chk_str(&w, "status_t.missing", m->missing, HE_TEXT_MAX, false));
  TRY(chk_str(&w, "status_t.message", m->message, HE_TEXT_MAX, false));
  TRY(chk_finite(&w, "status_t.margin", m->margin));
  TRY(chk_range(&w, "status_t.margin_camera", m->margin_camera, -1, 1));
  return 0;
}

int he_validate_heartbeat(const handeye_heartbeat_t *m, char *why, size_t whylen)
{
  OPEN_STAMPED("heartbeat_t");
  TRY(chk_str(&w, "heartbeat_t.process", m->process, HE_NAME_MAX, true));
  if (m->pid <= 0) return fail(&w, HE_EINVAL, "heartbeat_t.pid = %d must be > 0", (int)m->pid);
  TRY(chk_range(&w, "heartbeat_t.health", m->health, HANDEYE_HEARTBEAT_T_HEALTH_OK, HANDEYE_HEARTBEAT_T_HEALTH_ERROR));
  TRY(chk_str(&w, "heartbeat_t.detail", m->detail, HE_TEXT_MAX, false));
  TRY(chk_counts(&w, "heartbeat_t.ncounters", m->ncounters, HANDEYE_HEARTBEAT_T_MAX_COUNTERS, (const void *[]){m->counter_names, m->counter_values}, 2));
  TRY(chk_names(&w, "heartbeat_t.counter_names", m->counter_names, m->ncounters));
  return 0;
}

/* The blocks and the gripper of a sim_truth_t. */
static int chk_sim_truth_blocks(why_t *w, const handeye_sim_truth_t *m)
{
  TRY(chk_counts(w, "sim_truth_t.nblocks", m->nblocks, HANDEYE_SIM_TRUTH_T_MAX_BLOCKS, (const void *[]){m->block_names, m->block_p_mm, m->block_q}, 3));
  TRY(chk_names(w, "sim_truth_t.block_names", m->block_names, m->nblocks));
  TRY(chk_coord_rows(w, "sim_truth_t.block_p_mm", m->block_p_mm, m->nblocks));
  for (int i = 0; i < m->nblocks; i++) {
    TRY(chk_finite_row(w, "sim_truth_t.block_q", i, m->block_q[i], 4));
    TRY(chk_unit_row(w, "sim_truth_t.block_q", i, m->block_q[i], 4));
  }
  TRY(chk_bool(w, "sim_truth_t.tool_jammed", m->tool_jammed));
  TRY(chk_str(w, "sim_truth_t.tool_jam_wall", m->tool_jam_wall, HE_NAME_MAX, m->tool_jammed));
  TRY(chk_finite(w, "sim_truth_t.tool_jam_depth_mm", m->tool_jam_depth_mm));
  TRY(chk_nonneg_d(w, "sim_truth_t.tool_jam_depth_mm", m->tool_jam_depth_mm));
  TRY(chk_bool(w, "sim_truth_t.gripper_present", m->gripper_present));
  TRY(chk_finite_arr(w, "sim_truth_t.gripper_p_mm", m->gripper_p_mm, 3));
  TRY(chk_finite_arr(w, "sim_truth_t.gripper_q", m->gripper_q, 4));
  TRY(chk_abs_max(w, "sim_truth_t.gripper_p_mm", m->gripper_p_mm, 3, HE_COORD_MAX_MM, "mm"));
  TRY(chk_finite(w, "sim_truth_t.gripper_width_mm", m->gripper_width_mm));
  TRY(chk_nonneg_d(w, "sim_truth_t.gripper_width_mm", m->gripper_width_mm));
  if (!m->gripper_present) return 0;   /* the rest describes a gripper */
  TRY(chk_unit_quat(w, "sim_truth_t.gripper_q", m->gripper_q));
  return chk_range(w, "sim_truth_t.gripper_holding", m->gripper_holding, -1, (long long)m->nblocks - 1);
}

int he_validate_sim_truth(const handeye_sim_truth_t *m, char *why, size_t whylen)
{
  OPEN_STAMPED("sim_truth_t");
  TRY(chk_range(&w, "sim_truth_t.image_seq", m->image_seq, -1, INT64_MAX));
  TRY(chk_finite_arr(&w, "sim_truth_t.tool_p_mm", m->tool_p_mm, 3));
  TRY(chk_finite_arr(&w, "sim_truth_t.tool_q", m->tool_q, 4));
  TRY(chk_abs_max(&w, "sim_truth_t.tool_p_mm", m->tool_p_mm, 3, HE_COORD_MAX_MM, "mm"));
  TRY(chk_unit_quat(&w, "sim_truth_t.tool_q", m->tool_q));
  TRY(chk_counts(&w, "sim_truth_t.npoints", m->npoints, HANDEYE_SIM_TRUTH_T_MAX_POINTS, (const void *[]){m->point_names, m->points_mm}, 2));
  TRY(chk_names(&w, "sim_truth_t.point_names", m->point_names, m->npoints));
  TRY(chk_coord_rows(&w, "sim_truth_t.points_mm", m->points_mm, m->npoints));
  TRY(chk_counts(&w, "sim_truth_t.nlines", m->nlines, HANDEYE_SIM_TRUTH_T_MAX_LINES, (const void *[]){m->line_names, m->line_d_mm, m->line_v}, 3));
  TRY(chk_names(&w, "sim_truth_t.line_names", m->line_names, m->nlines));
  for (int i = 0; i < m->nlines; i++) {
    TRY(chk_finite_row(&w, "sim_truth_t.line_d_mm", i, m->line_d_mm[i], 3));
    TRY(chk_finite_row(&w, "sim_truth_t.line_v", i, m->line_v[i], 3));
    TRY(chk_abs_max_row(&w, "sim_truth_t.line_d_mm", i, m->line_d_mm[i], 3, HE_COORD_MAX_MM, "mm"));
    TRY(chk_unit_row(&w, "sim_truth_t.line_v", i, m->line_v[i], 3));
  }
  for (int c = 0; c < 2; c++) {
    TRY(chk_finite_row(&w, "sim_truth_t.cam_c_mm", c, m->cam_c_mm[c], 3));
    TRY(chk_finite_row(&w, "sim_truth_t.cam_q", c, m->cam_q[c], 4));
    TRY(chk_abs_max_row(&w, "sim_truth_t.cam_c_mm", c, m->cam_c_mm[c], 3, HE_COORD_MAX_MM, "mm"));
    TRY(chk_unit_row(&w, "sim_truth_t.cam_q", c, m->cam_q[c], 4));
  }
  TRY(chk_finite_arr(&w, "sim_truth_t.cam_fx_px", m->cam_fx_px, 2));
  TRY(chk_finite_arr(&w, "sim_truth_t.cam_fy_px", m->cam_fy_px, 2));
  TRY(chk_finite_arr(&w, "sim_truth_t.cam_cx_px", m->cam_cx_px, 2));
  TRY(chk_finite_arr(&w, "sim_truth_t.cam_cy_px", m->cam_cy_px, 2));
  for (int c = 0; c < 2; c++) {
    if (!(m->cam_fx_px[c] > 0))
      return fail(&w, HE_EINVAL, "sim_truth_t.cam_fx_px[%d] = %g must be > 0", c, m->cam_fx_px[c]);
    if (!(m->cam_fy_px[c] > 0))
      return fail(&w, HE_EINVAL, "sim_truth_t.cam_fy_px[%d] = %g must be > 0", c, m->cam_fy_px[c]);
  }
  return chk_sim_truth_blocks(&w, m);
}

int he_validate_sim_control(const handeye_sim_control_t *m, char *why, size_t whylen)
{
  OPEN_COMMAND("sim_control_t");
  TRY(chk_range(&w, "sim_control_t.command", m->command, HANDEYE_SIM_CONTROL_T_CMD_MOVE_CAMERA,
                HANDEYE_SIM_CONTROL_T_CMD_SET_TRUTH));
  TRY(chk_range(&w, "sim_control_t.camera", m->camera, -1, 1));
  TRY(chk_finite_arr(&w, "sim_control_t.dp_mm", m->dp_mm, 3));
  TRY(chk_finite_arr(&w, "sim_control_t.drot_rad", m->drot_rad, 3));
  TRY(chk_finite(&w, "sim_control_t.value", m->value));
  TRY(chk_abs_max(&w, "sim_control_t.dp_mm", m->dp_mm, 3, HE_COORD_MAX_MM, "mm"));
  if (m->rect_px[2] < 0 || m->rect_px[3] < 0)
    return fail(&w, HE_EINVAL, "sim_control_t.rect_px width/height (%d, %d) is negative", (int)m->rect_px[2],
                (int)m->rect_px[3]);
  switch (m->command) {
  case HANDEYE_SIM_CONTROL_T_CMD_MOVE_CAMERA:
  case HANDEYE_SIM_CONTROL_T_CMD_OCCLUDE:
    if (m->camera < 0)
      return fail(&w, HE_EINVAL, "sim_control_t.camera = -1 (both) is not allowed for command %d", m->command);
    break;
  case HANDEYE_SIM_CONTROL_T_CMD_SET_NOISE:
  case HANDEYE_SIM_CONTROL_T_CMD_FREEZE_ARM:
  case HANDEYE_SIM_CONTROL_T_CMD_SET_BACKLASH:
    TRY(chk_nonneg_d(&w, "sim_control_t.value", m->value));
    break;
  case HANDEYE_SIM_CONTROL_T_CMD_SET_TRUTH:
    if (m->value != 0 && m->value != 1)
      return fail(&w, HE_EINVAL, "sim_control_t.value = %g must be 0 (off) or 1 (on)", m->value);
    break;
  case HANDEYE_SIM_CONTROL_T_CMD_SET_DELAY:
    if (m->value < 0 || m->value > 1000 || m->value != floor(m->value))
      return fail(&w, HE_EINVAL, "sim_control_t.value = %g must be a whole number of frames in [0, 1000]",
                  m->value);
    break;
  default:
    break;
  }
  return 0;
}

int he_validate_tracker_command(const handeye_tracker_command_t *m, char *why, size_t whylen)
{
  OPEN_COMMAND("tracker_command_t");
  TRY(chk_range(&w, "tracker_command_t.command", m->command, HANDEYE_TRACKER_COMMAND_T_CMD_INIT_CORNER,
                HANDEYE_TRACKER_COMMAND_T_CMD_REMOVE));
  TRY(chk_str(&w, "tracker_command_t.name", m->name, HE_NAME_MAX, true));
  TRY(chk_range(&w, "tracker_command_t.camera", m->camera, -1, 1));
  if (m->camera < 0 && (m->command == HANDEYE_TRACKER_COMMAND_T_CMD_INIT_CORNER ||
                        m->command == HANDEYE_TRACKER_COMMAND_T_CMD_INIT_LINE))
    return fail(&w, HE_EINVAL, "tracker_command_t.camera = -1 (both) is not allowed for command %d", m->command);
  TRY(chk_finite_arr(&w, "tracker_command_t.x_px", m->x_px, 2));
  TRY(chk_finite_arr(&w, "tracker_command_t.y_px", m->y_px, 2));
  TRY(chk_finite_arr(&w, "tracker_command_t.angle_rad", m->angle_rad, 2));
  TRY(chk_finite(&w, "tracker_command_t.d1", m->d1));
  TRY(chk_finite(&w, "tracker_command_t.d2", m->d2));
  return 0;
}

int he_validate_gripper_command(const handeye_gripper_command_t *m, char *why, size_t whylen)
{
  OPEN_COMMAND("gripper_command_t");
  return chk_range(&w, "gripper_command_t.command", m->command, HANDEYE_GRIPPER_COMMAND_T_CMD_OPEN,
                   HANDEYE_GRIPPER_COMMAND_T_CMD_CLOSE);
}

int he_validate_ack(const handeye_ack_t *m, char *why, size_t whylen)
{
  why_t w = {why, whylen};
  TRY(chk_null(&w, "ack_t", m));
  TRY(chk_nonneg(&w, "ack_t.utime", m->utime));
  TRY(chk_str(&w, "ack_t.process", m->process, HE_NAME_MAX, true));
  TRY(chk_str(&w, "ack_t.channel", m->channel, HE_NAME_MAX, true));
  TRY(chk_sender_seq(&w, "ack_t", m->sender, m->seq));
  TRY(chk_range(&w, "ack_t.result", m->result, HANDEYE_ACK_T_RESULT_APPLIED, HANDEYE_ACK_T_RESULT_REFUSED));
  TRY(chk_str(&w, "ack_t.message", m->message, HE_TEXT_MAX, false));
  return 0;
}

/* One camera i of a calibration_t (fields named field[i]). */
static int chk_calibration_camera(why_t *w, const handeye_calibration_t *m, int i)
{
  static const char *const dn[] = {"fx_px", "fy_px", "cx_px", "cy_px", "drift_mm", "drift_deg",
                                   "rms_px", "cond", "solve_us"};
  const double dv[] = {m->fx_px[i], m->fy_px[i], m->cx_px[i], m->cy_px[i], m->drift_mm[i],
                       m->drift_deg[i], m->rms_px[i], m->cond[i], m->solve_us[i]};
  char f[64];
  for (int k = 0; k < 9; k++) {
    snprintf(f, sizeof f, "calibration_t.%s[%d]", dn[k], i);
    TRY(chk_finite(w, f, dv[k]));
  }
  if (!(m->fx_px[i] > 0 && m->fy_px[i] > 0))
    return fail(w, HE_EINVAL, "calibration_t.fx_px/fy_px[%d] is not > 0", i);
  TRY(chk_range(w, "calibration_t.width", m->width[i], 1, HE_IMAGE_MAX_DIM));
  TRY(chk_range(w, "calibration_t.height", m->height[i], 1, HE_IMAGE_MAX_DIM));
  TRY(chk_finite_row(w, "calibration_t.dist", i, m->dist[i], 4));
  TRY(chk_finite_row(w, "calibration_t.c_mm", i, m->c_mm[i], 3));
  TRY(chk_abs_max_row(w, "calibration_t.c_mm", i, m->c_mm[i], 3, HE_COORD_MAX_MM, "mm"));
  TRY(chk_finite_row(w, "calibration_t.R", i, m->R[i], 9));
  TRY(chk_abs_max_row(w, "calibration_t.R", i, m->R[i], 9, 1.0 + 1e-6, "(a rotation)"));
  TRY(chk_nonneg(w, "calibration_t.window", m->window[i]));
  TRY(chk_nonneg(w, "calibration_t.updates", m->updates[i]));
  return chk_nonneg(w, "calibration_t.rollbacks", m->rollbacks[i]);
}

int he_validate_calibration(const handeye_calibration_t *m, char *why, size_t whylen)
{
  why_t w = {why, whylen};
  TRY(chk_null(&w, "calibration_t", m));
  TRY(chk_stamp(&w, "calibration_t", m->utime, m->seq));
  TRY(chk_bool(&w, "calibration_t.online", m->online));
  for (int i = 0; i < 2; i++) TRY(chk_calibration_camera(&w, m, i));
  TRY(chk_str(&w, "calibration_t.event", m->event, HE_TEXT_MAX, false));
  return 0;
}

/* ---- wire pre-scan ------------------------------------------------------------------------ */

/* A cursor over a payload; the first failure sticks (rc) and later calls do nothing. */
typedef struct {
  const uint8_t *p;
  size_t len, pos;
  int rc;
  why_t *w;
  const char *type;
} wire_t;

static bool w_ok(const wire_t *c) { return c->rc == 0; }

/* Field names may hold one %d, filled with idx only when a failure is reported. */
static const char *fld(char *buf, size_t n, const char *field, int idx)
{
  if (idx < 0) return field;
  snprintf(buf, n, field, idx);
  return buf;
}

static void w_skip_i(wire_t *c, size_t n, const char *field, int idx)
{
  if (!w_ok(c)) return;
  if (n > c->len - c->pos) {
    char b[96];
    c->rc = fail(c->w, HE_EDECODE, "%s: payload truncated at %s (offset %zu of %zu bytes)", c->type,
                 fld(b, sizeof b, field, idx), c->pos, c->len);
    return;
  }
  c->pos += n;
}

static void w_skip(wire_t *c, size_t n, const char *field) { w_skip_i(c, n, field, -1); }

/* The next n bytes (field, with its %d filled from idx), or NULL when they are not there. */
static const uint8_t *w_bytes(wire_t *c, size_t n, const char *field, int idx)
{
  size_t at = c->pos;
  w_skip_i(c, n, field, idx);
  return w_ok(c) ? c->p + at : NULL;
}

/* Big-endian integers of n bytes (n <= 8); 0 when cut short. */
static uint64_t w_uint(wire_t *c, size_t n, const char *field, int idx)
{
  const uint8_t *b = w_bytes(c, n, field, idx);
  uint64_t v = 0;
  for (size_t k = 0; b && k < n; k++) v = (v << 8) | b[k];
  return v;
}

static int8_t w_i8(wire_t *c, const char *field, int idx) { return (int8_t)w_uint(c, 1, field, idx); }
static int32_t w_i32(wire_t *c, const char *field, int idx) { return (int32_t)w_uint(c, 4, field, idx); }
static int64_t w_i64(wire_t *c, const char *field, int idx) { return (int64_t)w_uint(c, 8, field, idx); }

/* A string: int32 length including the NUL, then the bytes. Returns the string in place (NUL
 * terminated), or NULL once the walk failed. */
static const char *w_string_i(wire_t *c, const char *field, int idx, size_t max)
{
  char b[96];
  int32_t n = w_i32(c, field, idx);
  if (!w_ok(c)) return NULL;
  if (n < 1) {
    c->rc = fail(c->w, HE_EDECODE, "%s.%s: bad string length field %d", c->type, fld(b, sizeof b, field, idx), (int)n);
    return NULL;
  }
  if ((size_t)n > c->len - c->pos) {
    c->rc = fail(c->w, HE_EDECODE, "%s.%s: string length field %d exceeds the %zu bytes left", c->type,
                 fld(b, sizeof b, field, idx), (int)n, c->len - c->pos);
    return NULL;
  }
  const uint8_t *s = c->p + c->pos;
  if (s[n - 1] != 0 || memchr(s, 0, (size_t)n - 1)) {
    c->rc = fail(c->w, HE_EDECODE, "%s.%s: string is not NUL-terminated or holds a NUL", c->type,
                 fld(b, sizeof b, field, idx));
    return NULL;
  }
  if ((size_t)n - 1 > max) {
    c->rc = fail(c->w, HE_EINVAL, "%s.%s is longer than %zu chars", c->type, fld(b, sizeof b, field, idx), max);
    return NULL;
  }
  c->pos += (size_t)n;
  return (const char *)s;
}

static const char *w_string(wire_t *c, const char *field, size_t max) { return w_string_i(c, field, -1, max); }

/* n strings of an array; field holds a %d for the index. */
static void w_strings(wire_t *c, const char *field, int32_t n, size_t max)
{
  for (int32_t i = 0; i < n && w_ok(c); i++) w_string_i(c, field, (int)i, max);
}

/* A count field: nonnegative, its elements (each at least min_elem bytes on the wire) must fit
 * in what is left (else it is a huge length field: HE_EDECODE), and it must be <= max. */
static int32_t w_count(wire_t *c, const char *field, int32_t max, size_t min_elem)
{
  int32_t n = w_i32(c, field, -1);
  if (!w_ok(c)) return 0;
  if (n < 0) {
    c->rc = fail(c->w, HE_EDECODE, "%s.%s: negative length field %d", c->type, field, (int)n);
    return 0;
  }
  if ((uint64_t)n * min_elem > c->len - c->pos) {
    c->rc = fail(c->w, HE_EDECODE, "%s.%s: length field %d exceeds the %zu bytes left", c->type, field, (int)n,
                 c->len - c->pos);
    return 0;
  }
  if (n > max) {
    c->rc = fail(c->w, HE_EINVAL, "%s.%s = %d exceeds its maximum %d", c->type, field, (int)n, (int)max);
    return 0;
  }
  return n;
}

static void w_hash(wire_t *c, int64_t want)
{
  uint64_t h = w_uint(c, 8, "fingerprint", -1);
  if (w_ok(c) && (int64_t)h != want)
    c->rc = fail(c->w, HE_EDECODE, "%s: wrong fingerprint 0x%016" PRIx64 " (not a %s)", c->type, h, c->type);
}

static void w_end(wire_t *c)
{
  if (w_ok(c) && c->pos != c->len)
    c->rc = fail(c->w, HE_EDECODE, "%s: %zu trailing bytes after the message", c->type, c->len - c->pos);
}

/* Wire sizes of the fixed-size fields. */
enum { I8 = 1, I16 = 2, I32 = 4, I64 = 8, F64 = 8, STRMIN = 5 };

/* A count field, then that many names and then that many rows of row_bytes each (LCM arrays
 * sharing one length field: names[%d] and their rows). */
static void w_named_rows(wire_t *c, const char *count, int32_t max, const char *names, size_t row_bytes,
                         const char *rows)
{
  int32_t n = w_count(c, count, max, STRMIN + row_bytes);
  w_strings(c, names, n, HE_NAME_MAX);
  w_skip(c, (size_t)n * row_bytes, rows);
}

/* Reads a stereo_image_t in place: m's fields from the payload, m->source and the images' data
 * pointing into it (the pixels are not copied). On a failed walk m is partly filled. */
static void read_stereo_image(wire_t *c, handeye_stereo_image_t *m)
{
  w_hash(c, __handeye_stereo_image_t_get_hash());
  m->utime = w_i64(c, "utime", -1);
  m->seq = w_i64(c, "seq", -1);
  m->source = (char *)w_string(c, "source", HE_NAME_MAX);
  for (int i = 0; i < 2 && w_ok(c); i++) {
    handeye_camera_image_t *im = &m->images[i];
    im->camera = w_i8(c, "images[%d].camera", i);
    im->width = w_i32(c, "images[%d].width", i);
    im->height = w_i32(c, "images[%d].height", i);
    im->stride = w_i32(c, "images[%d].stride", i);
    im->pixelformat = w_i8(c, "images[%d].pixelformat", i);
    im->size = w_count(c, i ? "images[1].size" : "images[0].size", INT32_MAX, 1);
    im->data = (uint8_t *)w_bytes(c, (size_t)im->size, "images[%d].data", i);
  }
}

static void scan_stereo_image(wire_t *c)
{
  handeye_stereo_image_t m;
  read_stereo_image(c, &m);
}

static void scan_features(wire_t *c)
{
  w_hash(c, __handeye_features_t_get_hash());
  w_skip(c, 3 * I64, "utime/seq/process_us");
  const size_t fixed = I8 + 2 * I8 + 6 * 2 * F64;
  int32_t n = w_count(c, "nfeatures", HANDEYE_FEATURES_T_MAX_FEATURES, STRMIN + fixed + STRMIN + I64);
  for (int32_t i = 0; i < n && w_ok(c); i++) {
    w_string_i(c, "features[%d].name", (int)i, HE_NAME_MAX);
    w_skip_i(c, fixed, "features[%d].kind..sigma_px", (int)i);
    w_string_i(c, "features[%d].cmd_sender", (int)i, HE_NAME_MAX);
    w_skip_i(c, I64, "features[%d].cmd_seq", (int)i);
  }
}

static void scan_twist(wire_t *c)
{
  w_hash(c, __handeye_twist_t_get_hash());
  w_skip(c, 3 * I64 + I8 + 9 * F64 + F64, "twist fields");
}

static void scan_arm_state(wire_t *c)
{
  w_hash(c, __handeye_arm_state_t_get_hash());
  w_skip(c, 2 * I64, "utime/seq");
  int32_t n = w_count(c, "njoints", HANDEYE_ARM_STATE_T_MAX_JOINTS, 2 * F64);
  w_skip(c, (size_t)n * 2 * F64, "q_rad/qd_radps");
  w_skip(c, 13 * F64 + 3 * I8 + 3 * I64, "tool_p_mm..twists_rejected");
  w_skip(c, I8 + F64 + 2 * I8 + I32, "gripper_present..gripper_holding");
}

static void scan_skill_request(wire_t *c)
{
  w_hash(c, __handeye_skill_request_t_get_hash());
  w_skip(c, I64, "utime");
  w_string(c, "sender", HE_NAME_MAX);
  w_skip(c, I64 + I32 + 2 * I8, "seq/id/command/skill");
  static const char *roles[] = {"p", "s", "t", "l", "m", "x"};
  for (int i = 0; i < 6; i++) w_string(c, roles[i], HE_NAME_MAX);
  w_skip(c, 6 * F64 + I8, "k1..approach");
  w_string(c, "task_text", HE_TASK_MAX);
  w_skip(c, 6 * F64, "move_mm/move_rot_rad");
}

static void scan_status(wire_t *c)
{
  w_hash(c, __handeye_status_t_get_hash());
  w_skip(c, 3 * I64 + I32 + I8 + I16 + I8 + 2 * I32, "utime..nsteps");
  w_string(c, "step_name", HE_TEXT_MAX);
  int32_t ne = w_count(c, "nerror", HANDEYE_STATUS_T_MAX_ERROR, F64);
  w_skip(c, (size_t)ne * F64, "error");
  w_skip(c, 4 * F64, "error_norm..sigma_min");
  w_named_rows(c, "npoints", HANDEYE_STATUS_T_MAX_POINTS, "point_names[%d]", 3 * F64, "points_mm");
  w_named_rows(c, "nlines", HANDEYE_STATUS_T_MAX_LINES, "line_names[%d]", 3 * F64, "line_dirs");
  w_skip(c, 8 * F64 + 3 * I64, "twist_v_mmps..rejected_requests");
  w_string(c, "missing", HE_TEXT_MAX);
  w_string(c, "message", HE_TEXT_MAX);
  w_skip(c, F64 + I8, "margin/margin_camera");
}

static void scan_heartbeat(wire_t *c)
{
  w_hash(c, __handeye_heartbeat_t_get_hash());
  w_skip(c, 2 * I64, "utime/seq");
  w_string(c, "process", HE_NAME_MAX);
  w_skip(c, I32 + I8, "pid/health");
  w_string(c, "detail", HE_TEXT_MAX);
  w_named_rows(c, "ncounters", HANDEYE_HEARTBEAT_T_MAX_COUNTERS, "counter_names[%d]", I64, "counter_values");
}

static void scan_sim_truth(wire_t *c)
{
  w_hash(c, __handeye_sim_truth_t_get_hash());
  w_skip(c, 3 * I64 + 7 * F64, "utime..tool_q");
  w_named_rows(c, "npoints", HANDEYE_SIM_TRUTH_T_MAX_POINTS, "point_names[%d]", 3 * F64, "points_mm");
  w_named_rows(c, "nlines", HANDEYE_SIM_TRUTH_T_MAX_LINES, "line_names[%d]", 6 * F64, "line_d_mm/line_v");
  w_skip(c, (6 + 8 + 8) * F64, "cam_c_mm..cam_cy_px");
  w_named_rows(c, "nblocks", HANDEYE_SIM_TRUTH_T_MAX_BLOCKS, "block_names[%d]", 7 * F64, "block_p_mm/block_q");
  w_skip(c, I8 + 8 * F64 + I32, "gripper_present..gripper_holding");
  w_skip(c, I8, "tool_jammed");
  w_string(c, "tool_jam_wall", HE_NAME_MAX);
  w_skip(c, F64, "tool_jam_depth_mm");
}

static void scan_sim_control(wire_t *c)
{
  w_hash(c, __handeye_sim_control_t_get_hash());
  w_skip(c, I64, "utime");
  w_string(c, "sender", HE_NAME_MAX);
  w_skip(c, I64 + I32 + 2 * I8 + 6 * F64 + 4 * I32 + F64, "sim_control fields");
}

static void scan_tracker_command(wire_t *c)
{
  w_hash(c, __handeye_tracker_command_t_get_hash());
  w_skip(c, I64, "utime");
  w_string(c, "sender", HE_NAME_MAX);
  w_skip(c, I64 + I32 + I8, "seq/id/command");
  w_string(c, "name", HE_NAME_MAX);
  w_skip(c, I8 + 8 * F64, "camera..d2");
}

static void scan_gripper_command(wire_t *c)
{
  w_hash(c, __handeye_gripper_command_t_get_hash());
  w_skip(c, I64, "utime");
  w_string(c, "sender", HE_NAME_MAX);
  w_skip(c, I64 + I32 + I8, "seq/id/command");
}

static void scan_ack(wire_t *c)
{
  w_hash(c, __handeye_ack_t_get_hash());
  w_skip(c, I64, "utime");
  w_string(c, "process", HE_NAME_MAX);
  w_string(c, "channel", HE_NAME_MAX);
  w_string(c, "sender", HE_NAME_MAX);
  w_skip(c, I64 + I8, "seq/result");
  w_string(c, "message", HE_TEXT_MAX);
}

static void scan_calibration(wire_t *c)
{
  w_hash(c, __handeye_calibration_t_get_hash());
  w_skip(c, 2 * I64 + I8 + 4 * I32 + 50 * F64 + 2 * I32 + 4 * I64, "calibration fields");
  w_string(c, "event", HE_TEXT_MAX);
}

/* The opening of every decoder: an output to fill (zeroed here) and a payload that exists and
 * whose length fits the LCM decoder's int. */
static int chk_payload(why_t *w, const char *type, void *out, size_t outsz, const void *buf, size_t len)
{
  if (!out) return fail(w, HE_EINVAL, "%s: output is NULL", type);
  memset(out, 0, outsz);
  if (!buf && len) return fail(w, HE_EDECODE, "%s: payload is NULL", type);
  if (len > (size_t)INT_MAX) return fail(w, HE_EDECODE, "%s: payload of %zu bytes is too large", type, len);
  return 0;
}

/* Pre-scan, decode (which then cannot fail), validate; on any failure nothing is left to free. */
#define HE_DEFINE_DECODE(nm, type)                                                                   \
  int he_decode_##nm(const void *buf, size_t len, handeye_##type *out, char *why, size_t whylen)    \
  {                                                                                                     \
    why_t w = {why, whylen};                                                                            \
    TRY(chk_payload(&w, #type, out, sizeof *out, buf, len));                                            \
    wire_t c = {buf, len, 0, 0, &w, #type};                                                            \
    scan_##nm(&c);                                                                                   \
    w_end(&c);                                                                                          \
    if (c.rc) return c.rc;                                                                              \
    int n = handeye_##type##_decode(buf, 0, (int)len, out);                                             \
    if (n != (int)len) {                                                                                \
      /* unreachable after the pre-scan; the partial struct cannot be cleaned up safely */              \
      memset(out, 0, sizeof *out);                                                                      \
      return fail(&w, HE_EDECODE, #type ": the LCM decoder refused the payload (%d)", n);               \
    }                                                                                                   \
    int rc = he_validate_##nm(out, why, whylen);                                                     \
    if (rc) {                                                                                           \
      handeye_##type##_decode_cleanup(out);                                                             \
      memset(out, 0, sizeof *out);                                                                      \
    }                                                                                                   \
    return rc;                                                                                          \
  }

HE_DEFINE_DECODE(stereo_image, stereo_image_t)
HE_DEFINE_DECODE(features, features_t)
HE_DEFINE_DECODE(twist, twist_t)
HE_DEFINE_DECODE(arm_state, arm_state_t)
HE_DEFINE_DECODE(skill_request, skill_request_t)
HE_DEFINE_DECODE(status, status_t)
HE_DEFINE_DECODE(heartbeat, heartbeat_t)
HE_DEFINE_DECODE(sim_truth, sim_truth_t)
HE_DEFINE_DECODE(sim_control, sim_control_t)
HE_DEFINE_DECODE(tracker_command, tracker_command_t)
HE_DEFINE_DECODE(gripper_command, gripper_command_t)
HE_DEFINE_DECODE(ack, ack_t)
HE_DEFINE_DECODE(calibration, calibration_t)

int he_view_stereo_image(const void *buf, size_t len, handeye_stereo_image_t *out, char *why, size_t whylen)
{
  why_t w = {why, whylen};
  TRY(chk_payload(&w, "stereo_image_t", out, sizeof *out, buf, len));
  wire_t c = {buf, len, 0, 0, &w, "stereo_image_t"};
  read_stereo_image(&c, out);
  w_end(&c);
  int rc = c.rc ? c.rc : he_validate_stereo_image(out, why, whylen);
  if (rc) memset(out, 0, sizeof *out);
  return rc;
}
