/* sim_frame.h — a stereo frame held as the HANDEYE_IMAGES message it is sent as: one buffer with
 * the LCM encoding of a handeye_stereo_image_t (lcmtypes/stereo_image_t.lcm: the 8-byte
 * fingerprint, big-endian fields, each image's pixels at its data offset), whose images the
 * renderer draws into in place. Publishing a frame is then one lcm_publish() of the buffer: no
 * encode, no allocation and no copy of the pixels per frame.
 *
 * The layout is fixed at sim_frame_init (the source string and both image sizes); a frame then
 * changes only its pixels and its stamps (utime, seq).
 * Ownership: sim_frame_init allocates the buffer, sim_frame_fini frees it. */
#ifndef SIM_FRAME_H
#define SIM_FRAME_H
#include <lcm/lcm.h>
#include <stddef.h>
#include <stdint.h>

typedef struct {
  uint8_t *buf;                /* the encoded message, len bytes */
  size_t len;
  uint8_t *img[2];             /* camera i's GRAY8 pixels inside buf: width[i] x height[i] bytes,
                                * stride = width[i], row 0 at the top */
} sim_frame_t;

/* Builds the message of camera 0 and 1 images of width[i] x height[i] px (GRAY8, stride = width,
 * camera = i), from source (<= 63 chars; NULL = ""), pixels 0 and stamps 0, encoded by the lcm-gen encoder
 * and read back in place by he_view_stereo_image() (which checks it). Returns 0, or -1 with the
 * reason in err (a size outside 1..HE_IMAGE_MAX_DIM, a source
 * he_validate_stereo_image refuses, out of memory); on failure *f owns nothing. */
int sim_frame_init(sim_frame_t *f, const char *source, const int width[2], const int height[2],
                   char *err, size_t errlen);
/* Frees the buffer; f zeroed: a second call, or one on a zeroed frame, does nothing. */
void sim_frame_fini(sim_frame_t *f);
/* Writes the capture time (us since the epoch) and the sequence number into the message. */
void sim_frame_stamp(sim_frame_t *f, int64_t utime, int64_t seq);
/* Publishes the message on channel: lcm_publish's return code (0 or -1). */
int sim_frame_publish(const sim_frame_t *f, lcm_t *lcm, const char *channel);
#endif
