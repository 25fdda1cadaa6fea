/* Unit tests of the solid boxes in the rendered images (sim_camera_render_boxes; no LCM): a
 * block's pixels lie within its projected corners' hull and fill it, a nearer box hides a farther
 * one, the block's image follows its pose, and a scene without boxes renders exactly as the
 * flat-plate renderer (a reference painter here) does. Camera 0 of config/cameras.ini, no noise,
 * no blur. */
#include "check_main.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "he/log.h"
#include "hr/render.h"
#include "sim_blocks.h"
#include "sim_camera.h"
#include "sim_world.h"

void he_check_setup(void)
{
  he_log_init("test_render_boxes", HE_LOG_WARN);
}

#define BG 40.0
#define W 640
#define H 480

static const sim_render_params_t RP = {.noise_sigma = 0, .blur_sigma_px = 0, .contrast = 1,
                                       .subdiv = 16};

static sim_camera_t cam;
static sim_scene_t empty;
static float work[W * H];

static void load_camera(void)
{
  char err[256];
  ck_assert_msg(sim_camera_load(&cam, "config/cameras.ini", 0, NULL, 0, err, sizeof err) == 0,
                "camera: %s", err);
  ck_assert_int_eq(cam.cfg.width, W);
  ck_assert_int_eq(cam.cfg.height, H);
  memset(&empty, 0, sizeof empty);
  empty.background = BG;
}

/* A box of edges e_mm centred at p, turned by yaw_deg about W's z. */
static sim_box_t box(const double p[3], const double e_mm[3], double yaw_deg, double grey)
{
  sim_box_t b = {.grey = grey};
  double a = yaw_deg * M_PI / 180;
  double R[9] = {cos(a), -sin(a), 0, sin(a), cos(a), 0, 0, 0, 1};
  memcpy(b.T.R, R, sizeof R);
  for (int d = 0; d < 3; d++) {
    b.T.p[d] = p[d];
    b.half_mm[d] = e_mm[d] / 2;
  }
  return b;
}

static void render(const sim_box_t *b, int n, uint8_t *img)
{
  uint64_t rng = 1;
  ck_assert_int_eq(sim_camera_render_boxes(&cam, &empty, NULL, b, n, &RP, work, img, &rng), 0);
}

/* The 8 corners of b projected, then their convex hull (counter-clockwise in u, v). Returns the
 * hull's vertex count. */
static int cmp_uv(const void *a, const void *b)
{
  const double *p = a, *q = b;
  return p[0] < q[0] ? -1 : p[0] > q[0] ? 1 : (p[1] < q[1] ? -1 : p[1] > q[1]);
}

static double cross(const double o[2], const double a[2], const double b[2])
{
  return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
}

static int box_hull(const sim_box_t *b, double hull[9][2])
{
  double uv[8][2];
  for (int k = 0; k < 8; k++) {
    double l[3] = {k & 1 ? 1 : -1, k & 2 ? 1 : -1, k & 4 ? 1 : -1}, X[3];
    for (int d = 0; d < 3; d++) {
      X[d] = b->T.p[d];
      for (int e = 0; e < 3; e++) X[d] += b->T.R[3 * d + e] * l[e] * b->half_mm[e];
    }
    ck_assert_int_eq(sim_camera_project(&cam, X, uv[k]), 0);
  }
  qsort(uv, 8, sizeof uv[0], cmp_uv);
  int n = 0;
  for (int i = 0; i < 8; i++) {   /* lower hull */
    while (n >= 2 && cross(hull[n - 2], hull[n - 1], uv[i]) <= 0) n--;
    memcpy(hull[n++], uv[i], sizeof uv[i]);
  }
  for (int i = 6, lo = n + 1; i >= 0; i--) {   /* upper hull */
    while (n >= lo && cross(hull[n - 2], hull[n - 1], uv[i]) <= 0) n--;
    memcpy(hull[n++], uv[i], sizeof uv[i]);
  }
  return n - 1;   /* the last repeats the first */
}

/* Signed distance of (u, v) to the hull (> 0 inside). */
static double hull_dist(double hull[9][2], int n, double u, double v)
{
  double d = INFINITY, p[2] = {u, v};
  for (int k = 0; k < n; k++) {
    const double *a = hull[k], *b = hull[(k + 1) % n];
    double len = hypot(b[0] - a[0], b[1] - a[1]);
    double s = cross(a, b, p) / len;
    if (s < d) d = s;
  }
  return d;
}

static const double BLOCK_E[3] = {40, 40, 40}, BLOCK_P[3] = {350, 0, 60};

START_TEST(test_boxes__block_fills_its_projected_hull)
{
  load_camera();
  static uint8_t img[W * H];
  sim_box_t b = box(BLOCK_P, BLOCK_E, 20, 170);
  render(&b, 1, img);
  double hull[9][2];
  int n = box_hull(&b, hull);
  ck_assert_int_ge(n, 4);
  int changed = 0, interior = 0, outside = 0, unfilled = 0;
  for (int y = 0; y < H; y++)
    for (int x = 0; x < W; x++) {
      double d = hull_dist(hull, n, x, y);
      bool ch = img[y * W + x] != (uint8_t)BG;
      changed += ch;
      if (ch && d < -1) outside++;
      if (d >= 2) {
        interior++;
        if (!ch) unfilled++;
      }
    }
  fprintf(stderr, "block: %d px changed, hull interior %d px, %d outside, %d unfilled\n", changed,
          interior, outside, unfilled);
  ck_assert_int_gt(interior, 500);
  ck_assert_int_eq(outside, 0);
  ck_assert_int_eq(unfilled, 0);
}
END_TEST

/* Pixels well inside one face of the image (their 3 x 3 neighbourhood one grey). */
static bool flat_at(const uint8_t *img, int x, int y)
{
  if (x < 1 || y < 1 || x >= W - 1 || y >= H - 1) return false;
  for (int dy = -1; dy <= 1; dy++)
    for (int dx = -1; dx <= 1; dx++)
      if (img[(y + dy) * W + x + dx] != img[y * W + x]) return false;
  return img[y * W + x] != (uint8_t)BG;
}

/* A finger between the camera and the block (toward) or behind it: in the overlap the nearer
 * box's grey wins. */
static void check_overlap(bool finger_in_front)
{
  load_camera();
  static uint8_t blk[W * H], fin[W * H], both[W * H];
  double t = finger_in_front ? 0.1 : -0.1, pf[3], fe[3] = {20, 8, 50};
  for (int d = 0; d < 3; d++) pf[d] = BLOCK_P[d] + t * (cam.c[d] - BLOCK_P[d]);
  sim_box_t bx[2] = {box(BLOCK_P, BLOCK_E, 20, 200), box(pf, fe, -30, 100)};
  render(&bx[0], 1, blk);
  render(&bx[1], 1, fin);
  render(bx, 2, both);
  const uint8_t *near = finger_in_front ? fin : blk, *far = finger_in_front ? blk : fin;
  int overlap = 0, wrong = 0;
  for (int y = 0; y < H; y++)
    for (int x = 0; x < W; x++) {
      if (!flat_at(near, x, y) || !flat_at(far, x, y)) continue;
      overlap++;
      if (both[y * W + x] != near[y * W + x]) wrong++;
    }
  fprintf(stderr, "overlap (finger %s): %d px, %d not the nearer box's grey\n",
          finger_in_front ? "in front" : "behind", overlap, wrong);
  ck_assert_int_gt(overlap, 100);
  ck_assert_int_eq(wrong, 0);
}

START_TEST(test_boxes__finger_in_front_hides_block)
{
  check_overlap(true);
}
END_TEST

START_TEST(test_boxes__block_in_front_hides_finger)
{
  check_overlap(false);
}
END_TEST

static void centroid(const uint8_t *img, double c[2])
{
  double su = 0, sv = 0, n = 0;
  for (int y = 0; y < H; y++)
    for (int x = 0; x < W; x++)
      if (img[y * W + x] != (uint8_t)BG) {
        su += x;
        sv += y;
        n++;
      }
  ck_assert(n > 0);
  c[0] = su / n;
  c[1] = sv / n;
}

START_TEST(test_boxes__block_follows_its_pose)
{
  load_camera();
  static uint8_t img0[W * H], img1[W * H];
  static const double moves[3][3] = {{0, 10, 0}, {0, 0, 10}, {-7, 7, 0}};
  for (int m = 0; m < 3; m++) {
    double p1[3];
    for (int d = 0; d < 3; d++) p1[d] = BLOCK_P[d] + moves[m][d];
    sim_box_t b0 = box(BLOCK_P, BLOCK_E, 20, 170), b1 = box(p1, BLOCK_E, 20, 170);
    render(&b0, 1, img0);
    render(&b1, 1, img1);
    double c0[2], c1[2], u0[2], u1[2];
    centroid(img0, c0);
    centroid(img1, c1);
    ck_assert_int_eq(sim_camera_project(&cam, BLOCK_P, u0), 0);
    ck_assert_int_eq(sim_camera_project(&cam, p1, u1), 0);
    double eu = (c1[0] - c0[0]) - (u1[0] - u0[0]), ev = (c1[1] - c0[1]) - (u1[1] - u0[1]);
    fprintf(stderr, "moved (%g, %g, %g) mm: image moved (%.2f, %.2f) px, projected (%.2f, %.2f)\n",
            moves[m][0], moves[m][1], moves[m][2], c1[0] - c0[0], c1[1] - c0[1], u1[0] - u0[0],
            u1[1] - u0[1]);
    ck_assert_msg(hypot(u1[0] - u0[0], u1[1] - u0[1]) > 5, "the move projects to under 5 px");
    ck_assert_msg(hypot(eu, ev) <= 0.5, "image moved %.3f px off the projected move", hypot(eu, ev));
  }
}
END_TEST

/* The flat-plate painter: the scene's front faces, farthest first, then blur and occlusions. */
typedef struct {
  int i;
  double depth;
} ref_face_t;

static int ref_by_depth(const void *a, const void *b)
{
  double da = ((const ref_face_t *)a)->depth, db = ((const ref_face_t *)b)->depth;
  return da < db ? 1 : (da > db ? -1 : 0);
}

static void ref_render(const sim_camera_t *c, const sim_scene_t *s, const sim_tf_t *T_WT, uint8_t *img)
{
  ck_assert_int_eq(hr_f32_fill(work, W, H, W, s->background), 0);
  ref_face_t f[SIM_MAX_OBJECTS];
  int n = 0;
  for (int i = 0; i < s->nobj; i++) {
    sim_tf_t T;
    sim_scene_object_pose(s, i, T_WT, &T);
    double normal[3] = {T.R[0], T.R[3], T.R[6]}, to_cam[3];
    sim_v3_sub(c->c, T.p, to_cam);
    if (sim_v3_dot(normal, to_cam) > 0) f[n++] = (ref_face_t){i, sim_v3_norm(to_cam)};
  }
  qsort(f, (size_t)n, sizeof f[0], ref_by_depth);
  for (int k = 0; k < n; k++) {
    double q[4][3], xy[8];
    sim_scene_corners(s, f[k].i, T_WT, q);
    bool ok = true;
    for (int v = 0; v < 4; v++) ok = ok && sim_camera_project(c, q[v], xy + 2 * v) == 0;
    if (!ok) continue;
    double g = s->background + (s->obj[f[k].i].grey - s->background);
    ck_assert_int_eq(hr_f32_polygon(work, W, H, W, xy, 4, g), 0);
  }
  for (int k = 0; k < c->nocc; k++) {
    const sim_occlusion_t *o = &c->occ[k];
    for (int y = o->y; y < o->y + o->h; y++)
      for (int x = o->x; x < o->x + o->w; x++)
        if (x >= 0 && y >= 0 && x < W && y < H) work[y * W + x] = (float)o->grey;
  }
  ck_assert_int_eq(hr_f32_to_gray8(work, W, H, W, img, W), 0);
}

START_TEST(test_boxes__scene_without_boxes_renders_as_before)
{
  const char *ov[] = {"camera.noise_sigma=0"};
  char err[512];
  sim_world_t *w = sim_world_create("config/plant.ini", ov, 1, err, sizeof err);
  ck_assert_msg(w != NULL, "world: %s", err);
  ck_assert_ptr_null(sim_world_blocks(w));
  sim_tf_t T;
  sim_world_tool_true(w, &T);
  static uint8_t img[W * H], ref[W * H];
  for (int c = 0; c < 2; c++) {
    sim_camera_t *cm = sim_world_camera(w, c);
    ck_assert_int_eq(cm->cfg.k1 == 0 && cm->cfg.k2 == 0 && cm->cfg.p1 == 0 && cm->cfg.p2 == 0, 1);
    ck_assert_int_eq(sim_world_render(w, c, img), 0);
    ref_render(cm, sim_world_scene(w), &T, ref);
    int differ = 0, plate = 0;
    for (int k = 0; k < W * H; k++) {
      differ += img[k] != ref[k];
      plate += ref[k] != (uint8_t)sim_world_scene(w)->background;
    }
    ck_assert_int_gt(plate, 1000);
    ck_assert_msg(differ == 0, "camera %d: %d pixels differ from the flat-plate painter", c, differ);
  }
  sim_world_destroy(w);
}
END_TEST

/* [block.NAME] grey: default 170, a given value kept, out of [0, 255] refused naming the key. */
START_TEST(test_boxes__block_grey_key)
{
  char path[] = "/tmp/test_render_boxes_XXXXXX";
  int fd = mkstemp(path);
  ck_assert_int_ge(fd, 0);
  FILE *f = fdopen(fd, "w");
  fprintf(f, "[block.a]\nsize_mm = 40, 40, 40\nmass_kg = 0.05\norigin_mm = 0, 0, 0\n"
             "[block.b]\nsize_mm = 40, 40, 40\nmass_kg = 0.05\norigin_mm = 100, 0, 0\ngrey = 90\n");
  fclose(f);
  sim_blocks_scene_t s;
  char err[512];
  ck_assert_msg(sim_blocks_load(&s, path, err, sizeof err) == 0, "%s", err);
  ck_assert_int_eq(s.nblocks, 2);
  ck_assert_double_eq(s.block[0].grey, 170);
  ck_assert_double_eq(s.block[1].grey, 90);
  f = fopen(path, "w");
  fprintf(f, "[block.a]\nsize_mm = 40, 40, 40\nmass_kg = 0.05\norigin_mm = 0, 0, 0\ngrey = 256\n");
  fclose(f);
  ck_assert_int_eq(sim_blocks_load(&s, path, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "grey") && strstr(err, "out of range"), "%s", err);
  unlink(path);
}
END_TEST

void he_check_suites(SRunner *sr)
{
  const he_check_case_t cases[] = {
      {"boxes", "block_fills_its_projected_hull", test_boxes__block_fills_its_projected_hull, 60, NULL},
      {"boxes", "finger_in_front_hides_block", test_boxes__finger_in_front_hides_block, 60, NULL},
      {"boxes", "block_in_front_hides_finger", test_boxes__block_in_front_hides_finger, 60, NULL},
      {"boxes", "block_follows_its_pose", test_boxes__block_follows_its_pose, 60, NULL},
      {"boxes", "scene_without_boxes_renders_as_before",
       test_boxes__scene_without_boxes_renders_as_before, 60, NULL},
      {"boxes", "block_grey_key", test_boxes__block_grey_key, 60, NULL},
  };
  he_check_add(sr, cases, sizeof cases / sizeof cases[0]);
}
