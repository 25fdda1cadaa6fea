/* test_stereo_view — he_view_stereo_image(), the in-place decoder of stereo_image_t: it agrees
 * with the LCM decoder field by field on seeded random messages, its pointers point into the
 * payload (nothing is copied, nothing allocated: malloc is wrapped with -Wl,--wrap=malloc), and
 * it refuses every truncation, a wrong fingerprint, trailing bytes, negative and huge length and
 * size fields and inconsistent image dimensions, each with a reason naming the field. Payloads
 * sit in malloc'd buffers of exactly their length, so the sanitizer build catches over-reads. */
#include "check_main.h"
#include <limits.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "he/validate.h"

/* ---- malloc wrap: calls since the last reset --------------------------------------------- */
void *__real_malloc(size_t n);
void *__wrap_malloc(size_t n);
static long g_mallocs;
void *__wrap_malloc(size_t n)
{
  g_mallocs++;
  return __real_malloc(n);
}

/* ---- messages ------------------------------------------------------------------------------ */
static uint32_t g_rng = 12345;
static uint32_t rnd(void)   /* xorshift32: the same sequence on every run */
{
  g_rng ^= g_rng << 13;
  g_rng ^= g_rng >> 17;
  g_rng ^= g_rng << 5;
  return g_rng;
}
static int rnd_in(int lo, int hi) { return lo + (int)(rnd() % (uint32_t)(hi - lo + 1)); }

enum { MAXW = 64, MAXH = 48, MAXPAD = 5 };
static uint8_t px[2][(MAXW + MAXPAD) * MAXH];
static char src[HE_NAME_MAX + 1];

/* A valid message of random dimensions (each camera its own), stamps, source and pixels. */
static void make_random(handeye_stereo_image_t *m)
{
  memset(m, 0, sizeof *m);
  m->utime = ((int64_t)rnd() << 20) | rnd();
  m->seq = rnd();
  int n = rnd_in(0, 20);
  for (int k = 0; k < n; k++) src[k] = (char)rnd_in('!', '~');
  src[n] = 0;
  m->source = src;
  for (int i = 0; i < 2; i++) {
    handeye_camera_image_t *im = &m->images[i];
    im->camera = (int8_t)i;
    im->width = rnd_in(1, MAXW);
    im->height = rnd_in(1, MAXH);
    im->stride = im->width + rnd_in(0, MAXPAD);
    im->pixelformat = HANDEYE_CAMERA_IMAGE_T_FORMAT_GRAY8;
    im->size = im->stride * im->height;
    for (int k = 0; k < im->size; k++) px[i][k] = (uint8_t)rnd();
    im->data = px[i];
  }
}

/* Encodes *m (valid or not: the LCM encoder checks nothing) into an exact-size buffer. */
static uint8_t *encode(const handeye_stereo_image_t *m, size_t *len)
{
  int n = handeye_stereo_image_t_encoded_size(m);
  uint8_t *b = malloc((size_t)n);
  ck_assert_ptr_nonnull(b);
  ck_assert_int_eq(handeye_stereo_image_t_encode(b, 0, n, m), n);
  *len = (size_t)n;
  return b;
}

/* A random valid message from seed, encoded (the caller frees the buffer). */
static uint8_t *make_encoded(uint32_t seed, handeye_stereo_image_t *m, size_t *len)
{
  g_rng = seed;
  make_random(m);
  return encode(m, len);
}

/* Wire offsets of the fields patched below. */
static size_t off_source(void) { return 24; }
static size_t off_image(const handeye_stereo_image_t *m, int i)
{
  size_t o = 28 + strlen(m->source) + 1;
  return i ? o + 18 + (size_t)m->images[0].size : o;
}
enum { O_CAMERA = 0, O_WIDTH = 1, O_HEIGHT = 5, O_STRIDE = 9, O_FORMAT = 13, O_SIZE = 14, O_DATA = 18 };

static void put_i32(uint8_t *b, size_t off, int32_t v)
{
  uint32_t u = (uint32_t)v;
  for (int k = 0; k < 4; k++) b[off + (size_t)k] = (uint8_t)(u >> (24 - 8 * k));
}

/* Views buf[0..len) from an exact-size copy; returns the code, the reason in why. *out is only
 * meaningful for a failure (zeroed): the copy is freed. */
static int view_copy(const uint8_t *buf, size_t len, handeye_stereo_image_t *out, char *why, size_t wl)
{
  uint8_t *c = malloc(len ? len : 1);
  ck_assert_ptr_nonnull(c);
  if (len) memcpy(c, buf, len);
  why[0] = 0;
  int rc = he_view_stereo_image(c, len, out, why, wl);
  free(c);
  return rc;
}

static void assert_zeroed(const handeye_stereo_image_t *m)
{
  static const handeye_stereo_image_t zero;
  ck_assert_msg(memcmp(m, &zero, sizeof zero) == 0, "a refused payload left *out filled");
}

/* Patches buf's int32 at off to v and expects code and a reason holding want. */
static void expect_patched(const uint8_t *buf, size_t len, size_t off, int32_t v, int code, const char *want)
{
  uint8_t *c = malloc(len);
  ck_assert_ptr_nonnull(c);
  memcpy(c, buf, len);
  put_i32(c, off, v);
  handeye_stereo_image_t out;
  char why[256] = "";
  int rc = he_view_stereo_image(c, len, &out, why, sizeof why);
  ck_assert_msg(rc == code, "field at %zu = %d: rc %d, want %d (%s)", off, (int)v, rc, code, why);
  ck_assert_msg(strstr(why, want) != NULL, "field at %zu = %d: reason \"%s\" lacks \"%s\"", off, (int)v, why,
                want);
  assert_zeroed(&out);
  free(c);
}

/* ---- agreement with the LCM decoder ------------------------------------------------------- */
static void assert_same_image(const handeye_camera_image_t *v, const handeye_camera_image_t *d, int i)
{
  ck_assert_msg(v->camera == d->camera, "images[%d].camera %d vs %d", i, v->camera, d->camera);
  ck_assert_int_eq(v->width, d->width);
  ck_assert_int_eq(v->height, d->height);
  ck_assert_int_eq(v->stride, d->stride);
  ck_assert_int_eq(v->pixelformat, d->pixelformat);
  ck_assert_int_eq(v->size, d->size);
  ck_assert_msg(memcmp(v->data, d->data, (size_t)d->size) == 0, "images[%d].data differs", i);
}

START_TEST(test_stereo_view__agrees_with_lcm_decoder)
{
  handeye_stereo_image_t m, v, d;
  char why[256];
  size_t len;
  uint8_t *b = make_encoded(12345u + (uint32_t)_i, &m, &len);
  g_mallocs = 0;
  int rc = he_view_stereo_image(b, len, &v, why, sizeof why);
  long mallocs = g_mallocs;
  ck_assert_msg(rc == HE_OK, "view of a valid payload failed (%d): %s", rc, why);
  ck_assert_int_eq(mallocs, 0);
  ck_assert_int_eq(he_decode_stereo_image(b, len, &d, why, sizeof why), HE_OK);
  ck_assert_int_eq(v.utime, d.utime);
  ck_assert_int_eq(v.seq, d.seq);
  ck_assert_str_eq(v.source, d.source);
  for (int i = 0; i < 2; i++) assert_same_image(&v.images[i], &d.images[i], i);
  /* in place: exactly where the fields sit on the wire */
  ck_assert_ptr_eq(v.source, (char *)b + off_source() + 4);
  for (int i = 0; i < 2; i++) ck_assert_ptr_eq(v.images[i].data, b + off_image(&m, i) + O_DATA);
  ck_assert_ptr_eq(v.images[1].data + v.images[1].size, b + len);
  b[len - 1] ^= 0xff;   /* a write to the payload shows through the view: nothing was copied */
  ck_assert_int_eq(v.images[1].data[v.images[1].size - 1], b[len - 1]);
  handeye_stereo_image_t_decode_cleanup(&d);
  free(b);
}
END_TEST

START_TEST(test_stereo_view__full_size_frame_in_place)
{
  enum { W = 640, H = 480 };
  static uint8_t big[2][W * H];
  handeye_stereo_image_t m = {.utime = 1, .seq = 2, .source = "plant_sim"};
  for (int i = 0; i < 2; i++) {
    for (int k = 0; k < W * H; k++) big[i][k] = (uint8_t)(k * 7 + i);
    m.images[i] = (handeye_camera_image_t){.camera = (int8_t)i, .width = W, .height = H, .stride = W,
                                           .pixelformat = HANDEYE_CAMERA_IMAGE_T_FORMAT_GRAY8, .size = W * H,
                                           .data = big[i]};
  }
  size_t len;
  uint8_t *b = encode(&m, &len);
  handeye_stereo_image_t v;
  char why[256];
  g_mallocs = 0;
  int rc = he_view_stereo_image(b, len, &v, why, sizeof why);
  long mallocs = g_mallocs;
  ck_assert_msg(rc == HE_OK, "%s", why);
  ck_assert_int_eq(mallocs, 0);
  for (int i = 0; i < 2; i++) {
    ck_assert_ptr_eq(v.images[i].data, b + off_image(&m, i) + O_DATA);
    ck_assert(memcmp(v.images[i].data, big[i], W * H) == 0);
  }
  free(b);
}
END_TEST

/* ---- refusals ------------------------------------------------------------------------------- */
/* The field a payload cut at byte l (of a valid m) is missing: the reason names it. */
static const char *cut_field(const handeye_stereo_image_t *m, size_t l)
{
  static char f[32];
  if (l < 8) return "fingerprint";
  if (l < 16) return "utime";
  if (l < 24) return "seq";
  if (l < off_image(m, 0)) return "source";
  int i = l >= off_image(m, 1);
  size_t r = l - off_image(m, i);
  static const char *names[] = {"camera", "width", "height", "stride", "pixelformat", "size"};
  static const size_t ends[] = {O_WIDTH, O_HEIGHT, O_STRIDE, O_FORMAT, O_SIZE, (size_t)-1};
  int k = 0;
  while (r >= ends[k]) k++;
  snprintf(f, sizeof f, "images[%d].%s", i, names[k]);
  return f;
}

START_TEST(test_stereo_view__every_truncation_refused)
{
  handeye_stereo_image_t m, v, d;
  size_t len;
  uint8_t *b = make_encoded(777u + (uint32_t)_i, &m, &len);
  for (size_t l = 0; l < len; l++) {
    char why[256], dwhy[256];
    int rc = view_copy(b, l, &v, why, sizeof why);
    ck_assert_msg(rc == HE_EDECODE, "cut to %zu of %zu bytes: rc %d (%s)", l, len, rc, why);
    const char *f = cut_field(&m, l);
    ck_assert_msg(strncmp(why, "stereo_image_t", 14) == 0 && strstr(why, f) != NULL,
                  "cut to %zu of %zu bytes: reason \"%s\" does not name %s", l, len, why, f);
    assert_zeroed(&v);
    /* the same code and reason as the copying decoder */
    ck_assert_int_eq(he_decode_stereo_image(b, l, &d, dwhy, sizeof dwhy), rc);
    ck_assert_str_eq(why, dwhy);
  }
  free(b);
}
END_TEST

START_TEST(test_stereo_view__wrong_fingerprint_or_trailing_bytes_refused)
{
  handeye_stereo_image_t m, v;
  size_t len;
  uint8_t *b = make_encoded(99, &m, &len);
  char why[256];
  for (int k = 0; k < 8; k++) {
    b[k] ^= 0x10;
    ck_assert_int_eq(view_copy(b, len, &v, why, sizeof why), HE_EDECODE);
    ck_assert_msg(strstr(why, "stereo_image_t: wrong fingerprint") == why, "byte %d: %s", k, why);
    assert_zeroed(&v);
    b[k] ^= 0x10;
  }
  /* a twist_t payload is not an image */
  handeye_twist_t tw = {.utime = 1, .seq = 1};
  uint8_t tb[256];
  int tn = handeye_twist_t_encode(tb, 0, sizeof tb, &tw);
  ck_assert_int_gt(tn, 8);
  ck_assert_int_eq(view_copy(tb, (size_t)tn, &v, why, sizeof why), HE_EDECODE);
  ck_assert_ptr_nonnull(strstr(why, "wrong fingerprint"));
  /* one byte more than the message */
  uint8_t *b2 = malloc(len + 1);
  ck_assert_ptr_nonnull(b2);
  memcpy(b2, b, len);
  b2[len] = 0;
  ck_assert_int_eq(view_copy(b2, len + 1, &v, why, sizeof why), HE_EDECODE);
  ck_assert_str_eq(why, "stereo_image_t: 1 trailing bytes after the message");
  free(b2);
  free(b);
}
END_TEST

/* Negative and huge values of every length, size and dimension field, in both cameras. */
START_TEST(test_stereo_view__negative_and_huge_fields_refused)
{
  int i = _i;
  handeye_stereo_image_t m;
  size_t len;
  uint8_t *b = make_encoded(4242u + (uint32_t)i, &m, &len);
  size_t im = off_image(&m, i);
  char f[128];
  const int32_t neg[] = {-1, -16, INT32_MIN}, huge[] = {INT32_MAX, 1 << 24, 65536};
  for (int k = 0; k < 3; k++) {
    snprintf(f, sizeof f, "stereo_image_t.images[%d].size: negative length field %d", i, (int)neg[k]);
    expect_patched(b, len, im + O_SIZE, neg[k], HE_EDECODE, f);
    snprintf(f, sizeof f, "stereo_image_t.images[%d].size: length field %d exceeds", i, (int)huge[k]);
    expect_patched(b, len, im + O_SIZE, huge[k], HE_EDECODE, f);
    snprintf(f, sizeof f, "stereo_image_t.images[%d].width = %d is out of range [1, 4096]", i, (int)neg[k]);
    expect_patched(b, len, im + O_WIDTH, neg[k], HE_EINVAL, f);
    snprintf(f, sizeof f, "stereo_image_t.images[%d].height = %d is out of range [1, 4096]", i, (int)huge[k]);
    expect_patched(b, len, im + O_HEIGHT, huge[k], HE_EINVAL, f);
    snprintf(f, sizeof f, "stereo_image_t.images[%d].stride = %d is less than width", i, (int)neg[k]);
    expect_patched(b, len, im + O_STRIDE, neg[k], HE_EINVAL, f);
    expect_patched(b, len, off_source(), neg[k], HE_EDECODE, "stereo_image_t.source: bad string length field");
    expect_patched(b, len, off_source(), huge[k], HE_EDECODE, "stereo_image_t.source: string length field");
  }
  /* a huge stride: stride*height is taken in 64 bits, it does not wrap onto size */
  snprintf(f, sizeof f, "stereo_image_t.images[%d].size = %d, must be stride*height = %lld", i,
           (int)m.images[i].size, (long long)INT32_MAX * m.images[i].height);
  expect_patched(b, len, im + O_STRIDE, INT32_MAX, HE_EINVAL, f);
  free(b);
}
END_TEST

/* width, height, stride and size that disagree with each other or with the data. */
START_TEST(test_stereo_view__inconsistent_dimensions_refused)
{
  int i = _i;
  handeye_stereo_image_t m, v;
  size_t len;
  uint8_t *b = make_encoded(31337u + (uint32_t)i, &m, &len);
  handeye_camera_image_t *ci = &m.images[i];
  size_t im = off_image(&m, i);
  char f[128];
  snprintf(f, sizeof f, "stereo_image_t.images[%d].size = %d, must be stride*height = %d", i, (int)ci->size,
           (int)(ci->stride * (ci->height + 1)));
  expect_patched(b, len, im + O_HEIGHT, ci->height + 1, HE_EINVAL, f);
  snprintf(f, sizeof f, "stereo_image_t.images[%d].stride = %d is less than width %d", i, (int)ci->stride,
           (int)ci->stride + 1);
  expect_patched(b, len, im + O_WIDTH, ci->stride + 1, HE_EINVAL, f);
  /* a data array one byte short of width*height (the size field says so, consistently) */
  ci->stride = ci->width;
  ci->size = ci->width * ci->height - 1;
  free(b);
  b = encode(&m, &len);
  char why[256];
  ck_assert_int_eq(view_copy(b, len, &v, why, sizeof why), HE_EINVAL);
  snprintf(f, sizeof f, "stereo_image_t.images[%d].size = %d, must be stride*height = %d", i, (int)ci->size,
           (int)(ci->width * ci->height));
  ck_assert_str_eq(why, f);
  assert_zeroed(&v);
  /* the image in the other camera's slot */
  make_random(&m);
  m.images[i].camera = (int8_t)(1 - i);
  free(b);
  b = encode(&m, &len);
  ck_assert_int_eq(view_copy(b, len, &v, why, sizeof why), HE_EINVAL);
  snprintf(f, sizeof f, "stereo_image_t.images[%d].camera = %d, must be %d", i, 1 - i, i);
  ck_assert_str_eq(why, f);
  free(b);
}
END_TEST

START_TEST(test_stereo_view__null_arguments_handled)
{
  handeye_stereo_image_t m, v;
  size_t len;
  uint8_t *b = make_encoded(5, &m, &len);
  char why[256];
  ck_assert_int_eq(he_view_stereo_image(b, len, NULL, why, sizeof why), HE_EINVAL);
  ck_assert_str_eq(why, "stereo_image_t: output is NULL");
  ck_assert_int_eq(he_view_stereo_image(NULL, 10, &v, why, sizeof why), HE_EDECODE);
  ck_assert_str_eq(why, "stereo_image_t: payload is NULL");
  ck_assert_int_eq(he_view_stereo_image(NULL, 0, &v, why, sizeof why), HE_EDECODE);
  ck_assert_int_eq(he_view_stereo_image(b, len, &v, NULL, 0), HE_OK);   /* why may be NULL */
  ck_assert_int_eq(he_view_stereo_image(b, 3, &v, NULL, 0), HE_EDECODE);
  free(b);
}
END_TEST

static const he_check_opts_t loop_random = {NULL, NULL, 200};   /* seeds */
static const he_check_opts_t loop_cuts = {NULL, NULL, 20};      /* seeds */
static const he_check_opts_t loop_cameras = {NULL, NULL, 2};    /* the camera patched */
#define LOOP_RANDOM (&loop_random)
#define LOOP_CUTS (&loop_cuts)
#define LOOP_CAMERAS (&loop_cameras)

void he_check_suites(SRunner *sr)
{
  const he_check_case_t cases[] = {
      {"stereo_view", "agrees", test_stereo_view__agrees_with_lcm_decoder, 0, LOOP_RANDOM},
      {"stereo_view", "full_size", test_stereo_view__full_size_frame_in_place, 0, NULL},
      {"stereo_view", "truncated", test_stereo_view__every_truncation_refused, 60, LOOP_CUTS},
      {"stereo_view", "fingerprint", test_stereo_view__wrong_fingerprint_or_trailing_bytes_refused, 0, NULL},
      {"stereo_view", "huge_negative", test_stereo_view__negative_and_huge_fields_refused, 0, LOOP_CAMERAS},
      {"stereo_view", "inconsistent", test_stereo_view__inconsistent_dimensions_refused, 0, LOOP_CAMERAS},
      {"stereo_view", "api", test_stereo_view__null_arguments_handled, 0, NULL},
  };
  he_check_add(sr, cases, HE_NCASES(cases));
}
