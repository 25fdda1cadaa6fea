#include "cal_obsfile.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "he/config.h"

#define MAX_TOK 10

typedef struct {
  long long pose_id;
  char name[CAL_NAME_MAX];
  int cam;
  double u, v;
  int line;
} pending_t;

typedef struct {
  cal_data_t *d;
  const char *path;
  char *err;
  size_t errlen;
  int line;
  int *pose_line;           /* line of each pose */
  int point_line[VS_CALIB_MAX_POINTS];
  pending_t *pend;
  int npend, cap_pend, cap_pose;
} parser_t;

__attribute__((format(printf, 2, 3))) static int perr(parser_t *p, const char *fmt, ...) {
  char what[400];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(what, sizeof what, fmt, ap);
  va_end(ap);
  if (p->line > 0) snprintf(p->err, p->errlen, "%s:%d: %s", p->path, p->line, what);
  else snprintf(p->err, p->errlen, "%s: %s", p->path, what);
  return -1;
}

/* Cuts the comment, splits at white space; returns the count, MAX_TOK + 1 if there are more. */
static int tokenize(char *s, char *tok[MAX_TOK]) {
  char *hash = strchr(s, '#');
  if (hash) *hash = '\0';
  int n = 0;
  for (char *t = strtok(s, " \t\r\n"); t; t = strtok(NULL, " \t\r\n")) {
    if (n == MAX_TOK) return MAX_TOK + 1;
    tok[n++] = t;
  }
  return n;
}

static bool number(const char *t, double *out) {
  char *end;
  errno = 0;
  double v = strtod(t, &end);
  if (end == t || *end || errno == ERANGE || !isfinite(v)) return false;
  *out = v;
  return true;
}

static bool pose_id(const char *t, long long *out) {
  char *end;
  errno = 0;
  if (!isdigit((unsigned char)t[0])) return false;
  long long v = strtoll(t, &end, 10);
  if (*end || errno == ERANGE) return false;
  *out = v;
  return true;
}

static int find_point(const cal_data_t *d, const char *name) {
  for (int j = 0; j < d->npoint; j++)
    if (!strcmp(d->name[j], name)) return j;
  return -1;
}

static int find_pose(const cal_data_t *d, long long id) {
  for (int k = 0; k < d->npose; k++)  /* linear: files hold hundreds of poses */
    if (d->pose_id[k] == id) return k;
  return -1;
}

static int parse_point(parser_t *p, char **tok, int n) {
  cal_data_t *d = p->d;
  if (n != 5) return perr(p, "point: expected 'point NAME X Y Z', got %d fields", n);
  if (strlen(tok[1]) >= CAL_NAME_MAX) return perr(p, "point: name longer than %d", CAL_NAME_MAX - 1);
  int j = find_point(d, tok[1]);
  if (j >= 0) return perr(p, "point %s: already defined on line %d", tok[1], p->point_line[j]);
  if (d->npoint == VS_CALIB_MAX_POINTS) return perr(p, "point: more than %d points", VS_CALIB_MAX_POINTS);
  double X[3];
  for (int a = 0; a < 3; a++)
    if (!number(tok[2 + a], &X[a])) return perr(p, "point %s: '%s' is not a number", tok[1], tok[2 + a]);
  j = d->npoint++;
  snprintf(d->name[j], CAL_NAME_MAX, "%s", tok[1]);
  memcpy(d->X[j], X, sizeof X);
  p->point_line[j] = p->line;
  return 0;
}

static int parse_pose(parser_t *p, char **tok, int n) {
  cal_data_t *d = p->d;
  if (n != 9) return perr(p, "pose: expected 'pose ID PX PY PZ QW QX QY QZ', got %d fields", n);
  long long id;
  if (!pose_id(tok[1], &id)) return perr(p, "pose: ID '%s' is not an integer >= 0", tok[1]);
  int k = find_pose(d, id);
  if (k >= 0) return perr(p, "pose %lld: already defined on line %d", id, p->pose_line[k]);
  double v[7];
  for (int a = 0; a < 7; a++)
    if (!number(tok[2 + a], &v[a])) return perr(p, "pose %lld: '%s' is not a number", id, tok[2 + a]);
  double qn = sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5] + v[6] * v[6]);
  if (fabs(qn - 1) > 1e-6) return perr(p, "pose %lld: quaternion norm %.9g is not 1 (within 1e-6)", id, qn);
  if (d->npose == p->cap_pose) {
    int cap = p->cap_pose ? 2 * p->cap_pose : 64;
    long long *ids = realloc(d->pose_id, cap * sizeof *ids);
    if (ids) d->pose_id = ids;
    vs_calib_pose_t *ps = realloc(d->pose, cap * sizeof *ps);
    if (ps) d->pose = ps;
    int *pl = realloc(p->pose_line, cap * sizeof *pl);
    if (pl) p->pose_line = pl;
    if (!ids || !ps || !pl) return perr(p, "out of memory");
    p->cap_pose = cap;
  }
  k = d->npose++;
  d->pose_id[k] = id;
  p->pose_line[k] = p->line;
  for (int a = 0; a < 3; a++) d->pose[k].p_mm[a] = v[a];
  for (int a = 0; a < 4; a++) d->pose[k].q[a] = v[3 + a] / qn;
  return 0;
}

static int parse_obs(parser_t *p, char **tok, int n) {
  if (n != 6) return perr(p, "obs: expected 'obs ID NAME CAM U V', got %d fields", n);
  pending_t o;
  o.line = p->line;
  if (!pose_id(tok[1], &o.pose_id)) return perr(p, "obs: pose ID '%s' is not an integer >= 0", tok[1]);
  if (strlen(tok[2]) >= CAL_NAME_MAX) return perr(p, "obs: name longer than %d", CAL_NAME_MAX - 1);
  snprintf(o.name, sizeof o.name, "%s", tok[2]);
  if (strcmp(tok[3], "0") && strcmp(tok[3], "1")) return perr(p, "obs: camera '%s' is not 0 or 1", tok[3]);
  o.cam = tok[3][0] - '0';
  if (!number(tok[4], &o.u) || !number(tok[5], &o.v))
    return perr(p, "obs: pixel '%s %s' is not two numbers", tok[4], tok[5]);
  if (p->npend == p->cap_pend) {
    int cap = p->cap_pend ? 2 * p->cap_pend : 256;
    pending_t *np = realloc(p->pend, cap * sizeof *np);
    if (!np) return perr(p, "out of memory");
    p->pend = np;
    p->cap_pend = cap;
  }
  p->pend[p->npend++] = o;
  return 0;
}

static int parse_line(parser_t *p, char *s, bool points_only) {
  char *tok[MAX_TOK];
  int n = tokenize(s, tok);
  if (n == 0) return 0;
  if (n > MAX_TOK) return perr(p, "too many fields");
  if (!strcmp(tok[0], "point")) return parse_point(p, tok, n);
  if (!strcmp(tok[0], "pose")) return points_only ? 0 : parse_pose(p, tok, n);
  if (!strcmp(tok[0], "obs")) return points_only ? 0 : parse_obs(p, tok, n);
  return perr(p, "unknown keyword '%s' (point, pose or obs)", tok[0]);
}

/* obs lines -> observations: names and IDs resolved, each (pose, point, camera) once. */
static int resolve(parser_t *p) {
  cal_data_t *d = p->d;
  d->obs = malloc((p->npend ? p->npend : 1) * sizeof *d->obs);
  d->obs_line = malloc((p->npend ? p->npend : 1) * sizeof *d->obs_line);
  int *first = calloc((size_t)d->npose * d->npoint * 2 + 1, sizeof *first);
  int rc = 0;
  if (!d->obs || !d->obs_line || !first) {
    p->line = 0;
    rc = perr(p, "out of memory");
    goto out;
  }
  for (int t = 0; t < p->npend && !rc; t++) {
    const pending_t *o = &p->pend[t];
    p->line = o->line;
    int k = find_pose(d, o->pose_id), j = find_point(d, o->name);
    if (k < 0) rc = perr(p, "obs: pose %lld is not defined", o->pose_id);
    else if (j < 0) rc = perr(p, "obs: point %s is not defined", o->name);
    else {
      int *f = &first[((size_t)k * d->npoint + j) * 2 + o->cam];
      if (*f) rc = perr(p, "obs: pose %lld, point %s, camera %d already observed on line %d",
                        o->pose_id, o->name, o->cam, *f);
      *f = o->line;
      d->obs_line[d->nobs] = o->line;
      d->obs[d->nobs++] = (vs_calib_obs_t){k, j, o->cam, o->u, o->v};
    }
  }
out:
  free(first);
  return rc;
}

static int load(cal_data_t *d, const char *path, bool points_only, char *err, size_t errlen) {
  memset(d, 0, sizeof *d);
  parser_t p = {.d = d, .path = path, .err = err, .errlen = errlen};
  FILE *f = fopen(path, "r");
  if (!f) return perr(&p, "cannot open: %s", strerror(errno));
  char *buf = NULL;
  size_t cap = 0;
  int rc = 0;
  while (!rc && getline(&buf, &cap, f) >= 0) {
    p.line++;
    rc = parse_line(&p, buf, points_only);
  }
  free(buf);
  fclose(f);
  p.line = 0;
  if (!rc && d->npoint == 0) rc = perr(&p, "no point lines");
  if (!rc && !points_only && d->npose == 0) rc = perr(&p, "no pose lines");
  if (!rc && !points_only && p.npend == 0) rc = perr(&p, "no obs lines");
  if (!rc && !points_only) rc = resolve(&p);
  free(p.pend);
  free(p.pose_line);
  for (int j = 0; j < d->npoint; j++) d->name_ptr[j] = d->name[j];
  if (rc) cal_data_fini(d);
  return rc;
}

int cal_data_load(cal_data_t *d, const char *path, char *err, size_t errlen) {
  return load(d, path, false, err, errlen);
}

int cal_points_load(cal_data_t *d, const char *path, char *err, size_t errlen) {
  return load(d, path, true, err, errlen);
}

void cal_data_fini(cal_data_t *d) {
  if (!d) return;
  free(d->pose_id);
  free(d->pose);
  free(d->obs);
  free(d->obs_line);
  memset(d, 0, sizeof *d);
}

/* ---- the tool disk of a scene file ---------------------------------------------------- */

typedef struct {
  char section[80];
  double origin[3], rpy_deg[3], width, height;
  unsigned have;  /* bits: origin, rpy, width, height */
} plate_t;

static int plate_key(void *user, const char *section, const char *key, const char *value,
                     int line, char *why, size_t whylen) {
  plate_t *pl = user;
  (void)line;
  if (strcmp(section, pl->section)) return 0;  /* other objects are not ours */
  int rc = 0;
  if (!strcmp(key, "origin_mm")) rc = he_cfg_parse_doubles(value, pl->origin, 3), pl->have |= 1;
  else if (!strcmp(key, "rpy_deg")) rc = he_cfg_parse_doubles(value, pl->rpy_deg, 3), pl->have |= 2;
  else if (!strcmp(key, "width_mm")) rc = he_cfg_parse_double(value, &pl->width), pl->have |= 4;
  else if (!strcmp(key, "height_mm")) rc = he_cfg_parse_double(value, &pl->height), pl->have |= 8;
  if (rc) snprintf(why, whylen, "not a number");
  return rc;
}

static void rot_axis(double R[9], int axis, double a) {
  double c = cos(a), s = sin(a);
  const double X[9] = {1, 0, 0, 0, c, -s, 0, s, c}, Y[9] = {c, 0, s, 0, 1, 0, -s, 0, c},
               Z[9] = {c, -s, 0, s, c, 0, 0, 0, 1};
  memcpy(R, axis == 0 ? X : axis == 1 ? Y : Z, sizeof X);
}

static void mul3(double O[9], const double A[9], const double B[9]) {
  double T[9];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++)
      T[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
  memcpy(O, T, sizeof T);
}

int cal_points_from_scene(cal_data_t *d, const char *path, const char *object, char *err,
                          size_t errlen) {
  memset(d, 0, sizeof *d);
  plate_t pl;
  memset(&pl, 0, sizeof pl);
  snprintf(pl.section, sizeof pl.section, "object.%s", object);
  if (he_cfg_load(NULL, 0, NULL, path, NULL, 0, plate_key, &pl, err, errlen)) return -1;
  if (pl.have != 15) {
    snprintf(err, errlen, "%s: [%s] needs origin_mm, rpy_deg, width_mm and height_mm", path, pl.section);
    return -1;
  }
  /* the plate's frame in the tool frame: R = Rz(yaw) Ry(pitch) Rx(roll); corners at the front
   * face (x = 0), bl, br, tr, tl = (0, -+w/2, -+h/2) */
  double R[9], Ry[9], Rz[9], k = M_PI / 180;
  rot_axis(R, 0, pl.rpy_deg[0] * k);
  rot_axis(Ry, 1, pl.rpy_deg[1] * k);
  rot_axis(Rz, 2, pl.rpy_deg[2] * k);
  mul3(R, Ry, R);
  mul3(R, Rz, R);
  const char *cn[4] = {"bl", "br", "tr", "tl"};
  const double sy[4] = {-1, 1, 1, -1}, sz[4] = {-1, -1, 1, 1};
  for (int j = 0; j < 4; j++) {
    double l[3] = {0, sy[j] * pl.width / 2, sz[j] * pl.height / 2};
    for (int a = 0; a < 3; a++)
      d->X[j][a] = pl.origin[a] + R[3 * a] * l[0] + R[3 * a + 1] * l[1] + R[3 * a + 2] * l[2];
    snprintf(d->name[j], CAL_NAME_MAX, "%s.%s", object, cn[j]);
    d->name_ptr[j] = d->name[j];
  }
  d->npoint = 4;
  return 0;
}
