/* test_sim_frame — sim_frame, the stereo frame the plant renders into and publishes as it is:
 * its buffer is, byte for byte, what lcm-gen's encoder makes of the same frame, for several
 * image sizes and sources; lcm-gen's decoder and he_view_stereo_image read every field and
 * pixel back, the view in place; restamping changes the stamps only; stamping and publishing
 * allocate nothing (malloc is wrapped with -Wl,--wrap=malloc, which sees the calls of the
 * project's own code: LCM's shared library allocates through its own binding, outside the
 * count); a published frame arrives in an LCM log exactly as built; bad sizes and sources are
 * refused with a reason. */
#include "check_main.h"
#include <lcm/lcm.h>
#include <lcm/eventlog.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "he/validate.h"
#include "lcmtypes/handeye_stereo_image_t.h"
#include "sim_frame.h"

/* malloc wrapped: calls so far; pixels: a 64-bit LCG, the same sequence on every run */
void *__real_malloc(size_t n);
void *__wrap_malloc(size_t n);
static long g_mallocs;
void *__wrap_malloc(size_t n) { return g_mallocs++, __real_malloc(n); }
static uint64_t g_lcg = 777;
static uint8_t rnd_byte(void)
{
  g_lcg = g_lcg * 6364136223846793005ull + 1442695040888963407ull;
  return (uint8_t)(g_lcg >> 56);
}

typedef struct {
  int width[2], height[2];
  const char *source;
} frame_case_t;

static const frame_case_t cases[] = {
    {{640, 640}, {480, 480}, "handeye-plant"},
    {{1, 1}, {1, 1}, ""},
    {{3, 17}, {2, 5}, "a"},
    {{4096, 1}, {1, 4096}, "s23456789012345678901234567890123456789012345678901234567890123"},
    {{33, 64}, {64, 33}, "camera_driver"},
};
enum { NCASES = sizeof cases / sizeof cases[0] };

/* The frame as the plant published it before: the struct, its own pixels, lcm-gen's encoder. */
static uint8_t *reference_encode(const frame_case_t *c, int64_t utime, int64_t seq,
                                 uint8_t *const px[2], size_t *len)
{
  handeye_stereo_image_t m;
  memset(&m, 0, sizeof m);
  m.utime = utime;
  m.seq = seq;
  m.source = (char *)c->source;
  for (int i = 0; i < 2; i++) {
    handeye_camera_image_t *im = &m.images[i];
    im->camera = (int8_t)i;
    im->width = im->stride = c->width[i];
    im->height = c->height[i];
    im->pixelformat = HANDEYE_CAMERA_IMAGE_T_FORMAT_GRAY8;
    im->size = c->width[i] * c->height[i];
    im->data = px[i];
  }
  int n = handeye_stereo_image_t_encoded_size(&m);
  uint8_t *b = malloc((size_t)n);
  ck_assert_ptr_nonnull(b);
  ck_assert_int_eq(handeye_stereo_image_t_encode(b, 0, n, &m), n);
  *len = (size_t)n;
  return b;
}

/* Fills both images of f with random pixels, copied to px[i] (malloc'd, the caller frees). */
static void fill_random(sim_frame_t *f, const frame_case_t *c, uint8_t *px[2])
{
  for (int i = 0; i < 2; i++) {
    size_t n = (size_t)c->width[i] * (size_t)c->height[i];
    px[i] = malloc(n);
    ck_assert_ptr_nonnull(px[i]);
    for (size_t k = 0; k < n; k++) px[i][k] = rnd_byte();
    memcpy(f->img[i], px[i], n);
  }
}

/* m holds exactly c's frame with these stamps and pixels. */
static void assert_frame(const handeye_stereo_image_t *m, const frame_case_t *c, int64_t utime,
                         int64_t seq, uint8_t *const px[2])
{
  ck_assert_int_eq(m->utime, utime);
  ck_assert_int_eq(m->seq, seq);
  ck_assert_str_eq(m->source, c->source);
  for (int i = 0; i < 2; i++) {
    const handeye_camera_image_t *im = &m->images[i];
    ck_assert_int_eq(im->camera, i);
    ck_assert_int_eq(im->width, c->width[i]);
    ck_assert_int_eq(im->height, c->height[i]);
    ck_assert_int_eq(im->stride, c->width[i]);
    ck_assert_int_eq(im->pixelformat, HANDEYE_CAMERA_IMAGE_T_FORMAT_GRAY8);
    ck_assert_int_eq(im->size, c->width[i] * c->height[i]);
    ck_assert_msg(memcmp(im->data, px[i], (size_t)im->size) == 0, "camera %d pixels differ", i);
  }
}

START_TEST(test_sim_frame__is_the_lcm_encoding_of_the_frame)
{
  for (int k = 0; k < NCASES; k++) {
    const frame_case_t *c = &cases[k];
    sim_frame_t f;
    char err[256];
    ck_assert_msg(sim_frame_init(&f, c->source, c->width, c->height, err, sizeof err) == 0,
                  "case %d: %s", k, err);
    uint8_t *px[2];
    fill_random(&f, c, px);
    int64_t utime = k == 3 ? INT64_MAX : 1766000000123456LL + k, seq = k == 4 ? INT64_MAX : 41 + k;
    sim_frame_stamp(&f, utime, seq);
    size_t n;
    uint8_t *ref = reference_encode(c, utime, seq, px, &n);
    ck_assert_uint_eq(f.len, n);
    ck_assert_msg(memcmp(f.buf, ref, n) == 0, "case %d: the buffer is not lcm-gen's encoding", k);
    free(ref);

    handeye_stereo_image_t d;
    ck_assert_int_eq(handeye_stereo_image_t_decode(f.buf, 0, (int)f.len, &d), (int)f.len);
    assert_frame(&d, c, utime, seq, px);
    handeye_stereo_image_t_decode_cleanup(&d);

    handeye_stereo_image_t v;
    ck_assert_msg(he_view_stereo_image(f.buf, f.len, &v, err, sizeof err) == 0, "case %d: %s", k, err);
    assert_frame(&v, c, utime, seq, px);
    ck_assert_ptr_eq(v.images[0].data, f.img[0]);
    ck_assert_ptr_eq(v.images[1].data, f.img[1]);
    free(px[0]);
    free(px[1]);
    sim_frame_fini(&f);
    ck_assert_ptr_null(f.buf);
    sim_frame_fini(&f);   /* twice: nothing */
  }
}
END_TEST

START_TEST(test_sim_frame__restamp_changes_the_stamps_only)
{
  const frame_case_t *c = &cases[2];
  sim_frame_t f;
  char err[256];
  ck_assert_int_eq(sim_frame_init(&f, c->source, c->width, c->height, err, sizeof err), 0);
  uint8_t *px[2];
  fill_random(&f, c, px);
  sim_frame_stamp(&f, 5, 6);
  sim_frame_stamp(&f, 1766000000000000LL, 0);
  handeye_stereo_image_t d;
  ck_assert_int_eq(handeye_stereo_image_t_decode(f.buf, 0, (int)f.len, &d), (int)f.len);
  assert_frame(&d, c, 1766000000000000LL, 0, px);
  handeye_stereo_image_t_decode_cleanup(&d);
  free(px[0]);
  free(px[1]);
  sim_frame_fini(&f);
}
END_TEST

/* 20 frames stamped and published into an LCM log (the file provider, so no network): no
 * allocation by the plant's code, and each event of the log is its frame, byte for byte. */
START_TEST(test_sim_frame__publish_allocates_nothing_and_arrives_whole)
{
  const frame_case_t *c = &cases[0];
  char path[] = "/tmp/test_sim_frame_XXXXXX", url[64];
  int fd = mkstemp(path);
  ck_assert_int_ge(fd, 0);
  close(fd);
  snprintf(url, sizeof url, "file://%s?mode=w", path);
  lcm_t *lcm = lcm_create(url);
  ck_assert_ptr_nonnull(lcm);
  sim_frame_t f;
  char err[256];
  ck_assert_int_eq(sim_frame_init(&f, c->source, c->width, c->height, err, sizeof err), 0);
  uint8_t *px[2];
  fill_random(&f, c, px);
  enum { N = 20 };
  const size_t last = (size_t)c->width[1] * (size_t)c->height[1] - 1;
  long mallocs = 0;
  for (int k = 0; k < N; k++) {
    f.img[0][0] = (uint8_t)k;   /* frame k rendered into the message: two pixels of its own */
    f.img[1][last] = (uint8_t)(255 - k);
    long m0 = g_mallocs;
    sim_frame_stamp(&f, 1766000000000000LL + 50000 * k, k);
    int rc = sim_frame_publish(&f, lcm, "HANDEYE_IMAGES");
    mallocs += g_mallocs - m0;
    ck_assert_int_eq(rc, 0);
  }
  ck_assert_int_eq(mallocs, 0);
  lcm_destroy(lcm);

  lcm_eventlog_t *log = lcm_eventlog_create(path, "r");
  ck_assert_ptr_nonnull(log);
  int n = 0;
  for (lcm_eventlog_event_t *e; (e = lcm_eventlog_read_next_event(log)); n++) {
    ck_assert_str_eq(e->channel, "HANDEYE_IMAGES");
    ck_assert_uint_eq((size_t)e->datalen, f.len);
    handeye_stereo_image_t v;
    ck_assert_msg(he_view_stereo_image(e->data, (size_t)e->datalen, &v, err, sizeof err) == 0, "%s", err);
    ck_assert_int_eq(v.seq, n);
    ck_assert_int_eq(v.utime, 1766000000000000LL + 50000 * n);
    ck_assert_str_eq(v.source, c->source);
    /* frame n's pixels: its own two, the others as filled */
    ck_assert_int_eq(v.images[0].data[0], n);
    ck_assert_int_eq(v.images[1].data[last], 255 - n);
    ck_assert(memcmp(v.images[0].data + 1, px[0] + 1, (size_t)v.images[0].size - 1) == 0);
    ck_assert(memcmp(v.images[1].data, px[1], last) == 0);
    lcm_eventlog_free_event(e);
  }
  lcm_eventlog_destroy(log);
  unlink(path);
  ck_assert_int_eq(n, N);
  free(px[0]);
  free(px[1]);
  sim_frame_fini(&f);
}
END_TEST

START_TEST(test_sim_frame__refuses_bad_sizes_and_sources)
{
  sim_frame_t f;
  char err[256];
  const int ok[2] = {8, 8}, zero[2] = {8, 0}, big[2] = {4097, 8};
  ck_assert_int_eq(sim_frame_init(&f, "x", zero, ok, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "camera 1") != NULL, "%s", err);
  ck_assert_ptr_null(f.buf);
  ck_assert_int_eq(sim_frame_init(&f, "x", big, ok, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "camera 0") && strstr(err, "4097"), "%s", err);
  ck_assert_int_eq(sim_frame_init(&f, "two words", ok, ok, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "source") != NULL, "%s", err);
  ck_assert_ptr_null(f.buf);
  char longsrc[80];
  memset(longsrc, 'a', 64);
  longsrc[64] = 0;
  ck_assert_int_eq(sim_frame_init(&f, longsrc, ok, ok, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "source") != NULL, "%s", err);
}
END_TEST

void he_check_suites(SRunner *sr)
{
  const he_check_case_t tcs[] = {
      {"sim_frame", "is_the_lcm_encoding_of_the_frame", test_sim_frame__is_the_lcm_encoding_of_the_frame, 60, NULL},
      {"sim_frame", "restamp_changes_the_stamps_only", test_sim_frame__restamp_changes_the_stamps_only, 60, NULL},
      {"sim_frame", "publish_allocates_nothing_and_arrives_whole",
       test_sim_frame__publish_allocates_nothing_and_arrives_whole, 60, NULL},
      {"sim_frame", "refuses_bad_sizes_and_sources", test_sim_frame__refuses_bad_sizes_and_sources, 60, NULL},
  };
  he_check_add(sr, tcs, HE_NCASES(tcs));
}
