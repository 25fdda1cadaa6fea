/* sim_frame.c — see sim_frame.h. The header of the message is written once, by the generated
 * encoder (so the layout is lcm-gen's, not a copy of it), and the in-place decoder of
 * common/validate.c finds the pixels inside it; a frame's stamps are its first two fields, at
 * fixed offsets after the fingerprint. */
#include "sim_frame.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "he/validate.h"
#include "lcmtypes/handeye_stereo_image_t.h"

/* utime and seq: the int64s right after the 8-byte fingerprint */
#define SIM_FRAME_UTIME_AT 8
#define SIM_FRAME_SEQ_AT 16

/* The message of the frame, pixels not set. Returns 0, or -1 with the reason in err. */
static int frame_message(handeye_stereo_image_t *m, const char *source, const int width[2],
                         const int height[2], char *err, size_t errlen)
{
  memset(m, 0, sizeof *m);
  m->source = (char *)(source ? source : "");
  for (int i = 0; i < 2; i++) {
    handeye_camera_image_t *im = &m->images[i];
    if (width[i] < 1 || width[i] > HE_IMAGE_MAX_DIM || height[i] < 1 || height[i] > HE_IMAGE_MAX_DIM) {
      snprintf(err, errlen, "camera %d image %d x %d px is outside 1..%d", i, width[i], height[i],
               HE_IMAGE_MAX_DIM);
      return -1;
    }
    im->camera = (int8_t)i;
    im->width = im->stride = width[i];
    im->height = height[i];
    im->pixelformat = HANDEYE_CAMERA_IMAGE_T_FORMAT_GRAY8;
    im->size = width[i] * height[i];
  }
  return 0;
}

int sim_frame_init(sim_frame_t *f, const char *source, const int width[2], const int height[2],
                   char *err, size_t errlen)
{
  memset(f, 0, sizeof *f);
  handeye_stereo_image_t m;
  if (frame_message(&m, source, width, height, err, errlen) != 0) return -1;
  /* zero pixels to encode from, this once */
  int most = m.images[0].size > m.images[1].size ? m.images[0].size : m.images[1].size;
  uint8_t *zero = calloc((size_t)most, 1);
  int n = handeye_stereo_image_t_encoded_size(&m);
  f->buf = malloc((size_t)n);
  if (!zero || !f->buf) {
    free(zero);
    sim_frame_fini(f);
    snprintf(err, errlen, "out of memory for a %d-byte stereo image message", n);
    return -1;
  }
  m.images[0].data = m.images[1].data = zero;
  f->len = (size_t)handeye_stereo_image_t_encode(f->buf, 0, n, &m);
  free(zero);
  handeye_stereo_image_t v;
  char why[256];
  if (he_view_stereo_image(f->buf, f->len, &v, why, sizeof why) != 0) {
    sim_frame_fini(f);
    snprintf(err, errlen, "stereo image message: %s", why);
    return -1;
  }
  f->img[0] = v.images[0].data;
  f->img[1] = v.images[1].data;
  return 0;
}

void sim_frame_fini(sim_frame_t *f)
{
  free(f->buf);
  memset(f, 0, sizeof *f);
}

void sim_frame_stamp(sim_frame_t *f, int64_t utime, int64_t seq)
{
  __int64_t_encode_array(f->buf, SIM_FRAME_UTIME_AT, 8, &utime, 1);
  __int64_t_encode_array(f->buf, SIM_FRAME_SEQ_AT, 8, &seq, 1);
}

int sim_frame_publish(const sim_frame_t *f, lcm_t *lcm, const char *channel)
{
  return lcm_publish(lcm, channel, f->buf, (unsigned int)f->len);
}
