#include "he/config.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

/* The file format (also of tools/hetools/ini.py): [section], key = value, full-line comments
 * starting with # or ;, inline comments after whitespace. Keys appear once per section. */

#define MAX_LINE 1024

static char *trim(char *s)
{
  while (isspace((unsigned char)*s)) s++;
  char *e = s + strlen(s);
  while (e > s && isspace((unsigned char)e[-1])) *--e = '\0';
  return s;
}

int he_cfg_parse_double(const char *text, double *out)
{
  char *end;
  errno = 0;
  while (isspace((unsigned char)*text)) text++;
  if (!*text) return -1;
  double v = strtod(text, &end);
  while (isspace((unsigned char)*end)) end++;
  if (*end || errno == ERANGE || !isfinite(v)) return -1;
  *out = v;
  return 0;
}

int he_cfg_parse_int(const char *text, int *out)
{
  char *end;
  errno = 0;
  while (isspace((unsigned char)*text)) text++;
  if (!*text) return -1;
  long v = strtol(text, &end, 10);
  while (isspace((unsigned char)*end)) end++;
  if (*end || errno == ERANGE || v < -2147483647L || v > 2147483647L) return -1;
  *out = (int)v;
  return 0;
}

int he_cfg_parse_bool(const char *text, bool *out)
{
  static const char *yes[] = {"true", "yes", "on", "1"};
  static const char *no[] = {"false", "no", "off", "0"};
  for (size_t i = 0; i < 4; i++) {
    if (!strcasecmp(text, yes[i])) { *out = true; return 0; }
    if (!strcasecmp(text, no[i])) { *out = false; return 0; }
  }
  return -1;
}

int he_cfg_parse_doubles(const char *text, double *out, size_t n)
{
  char buf[MAX_LINE];
  snprintf(buf, sizeof buf, "%s", text);
  size_t k = 0;
  char *save = NULL;
  for (char *tok = strtok_r(buf, ", \t", &save); tok; tok = strtok_r(NULL, ", \t", &save)) {
    if (k >= n) return -1;
    if (he_cfg_parse_double(tok, &out[k]) != 0) return -1;
    k++;
  }
  return k == n ? 0 : -1;
}

static const char *type_name(he_cfg_type_t t)
{
  switch (t) {
  case HE_CFG_INT: return "integer";
  case HE_CFG_DOUBLE: return "number";
  case HE_CFG_BOOL: return "boolean";
  case HE_CFG_STRING: return "string";
  case HE_CFG_VEC: return "vector";
  case HE_CFG_ENUM: return "choice";
  }
  return "?";
}

static int check_range(const he_cfg_entry_t *e, double v, char *why, size_t whylen)
{
  if (v < e->min) {
    snprintf(why, whylen, "%.10g is below the minimum %.10g", v, e->min);
    return -1;
  }
  if (v > e->max) {
    snprintf(why, whylen, "%.10g is above the maximum %.10g", v, e->max);
    return -1;
  }
  return 0;
}

/* INT and DOUBLE: a number within [min, max]. */
static int set_number(const he_cfg_entry_t *e, char *field, const char *value, char *why,
                      size_t whylen)
{
  bool is_int = e->type == HE_CFG_INT;
  int iv = 0;
  double v = 0;
  int bad = is_int ? he_cfg_parse_int(value, &iv) : he_cfg_parse_double(value, &v);
  if (bad) {
    snprintf(why, whylen, "'%s' is not %s", value, is_int ? "an integer" : "a finite number");
    return -1;
  }
  if (is_int) v = iv;
  if (check_range(e, v, why, whylen) != 0) return -1;
  if (is_int) *(int *)field = iv;
  else *(double *)field = v;
  return 0;
}

static int set_enum(const he_cfg_entry_t *e, char *field, const char *value, char *why,
                    size_t whylen)
{
  char buf[256];
  snprintf(buf, sizeof buf, "%s", e->choices ? e->choices : "");
  char *save = NULL;
  int idx = 0;
  for (char *tok = strtok_r(buf, "|", &save); tok; tok = strtok_r(NULL, "|", &save), idx++) {
    if (!strcasecmp(tok, value)) {
      *(int *)field = idx;
      return 0;
    }
  }
  snprintf(why, whylen, "'%s' is not one of %s", value, e->choices ? e->choices : "");
  return -1;
}

int he_cfg_set(const he_cfg_entry_t *e, void *obj, const char *value, char *why, size_t whylen)
{
  char *field = (char *)obj + e->offset;
  switch (e->type) {
  case HE_CFG_INT:
  case HE_CFG_DOUBLE: return set_number(e, field, value, why, whylen);
  case HE_CFG_BOOL: {
    bool v;
    if (he_cfg_parse_bool(value, &v) != 0) {
      snprintf(why, whylen, "'%s' is not true or false", value);
      return -1;
    }
    *(bool *)field = v;
    return 0;
  }
  case HE_CFG_STRING: {
    size_t len = strlen(value);
    if (len + 1 > e->size) {
      snprintf(why, whylen, "'%s' is longer than %zu characters", value, e->size - 1);
      return -1;
    }
    memcpy(field, value, len + 1);
    return 0;
  }
  case HE_CFG_VEC: {
    double tmp[64];
    if (e->size > 64 || he_cfg_parse_doubles(value, tmp, e->size) != 0) {
      snprintf(why, whylen, "'%s' is not %zu finite numbers", value, e->size);
      return -1;
    }
    for (size_t i = 0; i < e->size; i++)
      if (check_range(e, tmp[i], why, whylen) != 0) return -1;
    memcpy(field, tmp, e->size * sizeof(double));
    return 0;
  }
  case HE_CFG_ENUM: return set_enum(e, field, value, why, whylen);
  }
  snprintf(why, whylen, "unknown type");
  return -1;
}

static const he_cfg_entry_t *find(const he_cfg_entry_t *t, size_t n, const char *sec,
                                  const char *key, bool *section_known)
{
  *section_known = false;
  for (size_t i = 0; i < n; i++) {
    if (strcmp(t[i].section, sec) != 0) continue;
    *section_known = true;
    if (!strcmp(t[i].key, key)) return &t[i];
  }
  return NULL;
}

/* One load: the table, the object it fills, which keys were given, and where errors go. */
typedef struct {
  const he_cfg_entry_t *table;
  size_t n;
  void *obj;
  unsigned char *seen;
  he_cfg_other_fn other;
  void *user;
  const char *path;
  int lineno;
  char section[64];
  char *err;
  size_t errlen;
} load_t;

static int apply_defaults(load_t *ld)
{
  char why[512];
  for (size_t i = 0; i < ld->n; i++) {
    const he_cfg_entry_t *e = &ld->table[i];
    if (!e->def) continue;
    if (he_cfg_set(e, ld->obj, e->def, why, sizeof why) != 0) {
      snprintf(ld->err, ld->errlen, "built-in default of [%s] %s: %s", e->section, e->key, why);
      return -1;
    }
  }
  return 0;
}

/* inline comment: # or ; after whitespace */
static void strip_inline_comment(char *line)
{
  for (char *c = line + 1; *c; c++)
    if ((*c == '#' || *c == ';') && isspace((unsigned char)c[-1])) {
      *c = '\0';
      return;
    }
}

static int parse_section(load_t *ld, char *s)
{
  char *e = strchr(s, ']');
  if (!e || e[1] != '\0') {
    snprintf(ld->err, ld->errlen, "%s:%d: malformed section header '%s'", ld->path, ld->lineno, s);
    return -1;
  }
  *e = '\0';
  char *name = trim(s + 1);
  if (!*name || strlen(name) >= sizeof ld->section) {
    snprintf(ld->err, ld->errlen, "%s:%d: bad section name '%s'", ld->path, ld->lineno, name);
    return -1;
  }
  snprintf(ld->section, sizeof ld->section, "%s", name);
  return 0;
}

/* key = val of the current section: a table entry, or else (unknown section) `other`. */
static int apply_key(load_t *ld, const char *key, const char *val)
{
  char why[512];
  const char *path = ld->path, *section = ld->section;
  int lineno = ld->lineno;
  bool known;
  const he_cfg_entry_t *e = find(ld->table, ld->n, section, key, &known);
  if (e) {
    size_t idx = (size_t)(e - ld->table);
    if (ld->seen[idx]) {
      snprintf(ld->err, ld->errlen, "%s:%d: [%s] %s: given twice", path, lineno, section, key);
      return -1;
    }
    ld->seen[idx] = 1;
    if (he_cfg_set(e, ld->obj, val, why, sizeof why) == 0) return 0;
    snprintf(ld->err, ld->errlen, "%s:%d: [%s] %s: %s", path, lineno, section, key, why);
    return -1;
  }
  if (!known && ld->other) {
    why[0] = '\0';
    if (ld->other(ld->user, section, key, val, lineno, why, sizeof why) == 0) return 0;
    snprintf(ld->err, ld->errlen, "%s:%d: [%s] %s: %s", path, lineno, section, key,
             why[0] ? why : "rejected");
    return -1;
  }
  snprintf(ld->err, ld->errlen, "%s:%d: [%s] %s: unknown %s", path, lineno, section, key,
           known ? "key" : "section");
  return -1;
}

static int parse_line(load_t *ld, char *line)
{
  strip_inline_comment(line);
  char *s = trim(line);
  if (!*s || *s == '#' || *s == ';') return 0;
  if (*s == '[') return parse_section(ld, s);
  char *eq = strchr(s, '=');
  if (!eq) {
    snprintf(ld->err, ld->errlen, "%s:%d: expected 'key = value', got '%s'", ld->path, ld->lineno,
             s);
    return -1;
  }
  *eq = '\0';
  char *key = trim(s);
  char *val = trim(eq + 1);
  if (!ld->section[0]) {
    snprintf(ld->err, ld->errlen, "%s:%d: key '%s' before any [section]", ld->path, ld->lineno,
             key);
    return -1;
  }
  return apply_key(ld, key, val);
}

static int load_file(load_t *ld)
{
  FILE *f = fopen(ld->path, "r");
  if (!f) {
    snprintf(ld->err, ld->errlen, "%s: cannot open: %s", ld->path, strerror(errno));
    return -1;
  }
  char line[MAX_LINE + 2];
  int rc = 0;
  while (rc == 0 && fgets(line, sizeof line, f)) {
    ld->lineno++;
    if (!strchr(line, '\n') && !feof(f)) {
      snprintf(ld->err, ld->errlen, "%s:%d: line longer than %d characters", ld->path, ld->lineno,
               MAX_LINE);
      rc = -1;
    } else {
      rc = parse_line(ld, line);
    }
  }
  fclose(f);
  return rc;
}

/* --set SECTION.KEY=VALUE */
static int apply_override(load_t *ld, const char *text)
{
  char why[512];
  char buf[MAX_LINE];
  snprintf(buf, sizeof buf, "%s", text);
  char *eq = strchr(buf, '=');
  /* section names may hold dots ("true.camera1"), keys do not: split at the last dot */
  char *dot = NULL;
  for (char *c = buf; eq && c < eq; c++)
    if (*c == '.') dot = c;
  if (!eq || !dot) {
    snprintf(ld->err, ld->errlen, "--set %s: expected SECTION.KEY=VALUE", text);
    return -1;
  }
  *eq = '\0';
  *dot = '\0';
  char *sec = trim(buf), *key = trim(dot + 1), *val = trim(eq + 1);
  bool known;
  const he_cfg_entry_t *e = find(ld->table, ld->n, sec, key, &known);
  if (!e) {
    snprintf(ld->err, ld->errlen, "--set %s: unknown %s", text, known ? "key" : "section");
    return -1;
  }
  ld->seen[e - ld->table] = 1;
  if (he_cfg_set(e, ld->obj, val, why, sizeof why) != 0) {
    snprintf(ld->err, ld->errlen, "--set [%s] %s: %s", sec, key, why);
    return -1;
  }
  return 0;
}

static int check_required(const load_t *ld)
{
  for (size_t i = 0; i < ld->n; i++)
    if (!ld->table[i].def && !ld->seen[i]) {
      snprintf(ld->err, ld->errlen, "%s: [%s] %s: required key is missing",
               ld->path ? ld->path : "(no file)", ld->table[i].section, ld->table[i].key);
      return -1;
    }
  return 0;
}

int he_cfg_load(const he_cfg_entry_t *table, size_t n, void *obj, const char *path,
                const char *const *overrides, int noverrides, he_cfg_other_fn other, void *user,
                char *err, size_t errlen)
{
  load_t ld = {.table = table, .n = n, .obj = obj, .other = other, .user = user, .path = path,
               .err = err, .errlen = errlen};
  ld.seen = calloc(n ? n : 1, 1);
  if (!ld.seen) {
    snprintf(err, errlen, "out of memory");
    return -1;
  }
  int rc = apply_defaults(&ld);
  if (rc == 0 && path) rc = load_file(&ld);
  for (int i = 0; rc == 0 && i < noverrides; i++) rc = apply_override(&ld, overrides[i]);
  if (rc == 0) rc = check_required(&ld);
  free(ld.seen);
  return rc;
}

void he_cfg_print(const he_cfg_entry_t *table, size_t n)
{
  const char *sec = "";
  for (size_t i = 0; i < n; i++) {
    const he_cfg_entry_t *e = &table[i];
    if (strcmp(sec, e->section)) {
      printf("[%s]\n", e->section);
      sec = e->section;
    }
    printf("  %-22s %-8s", e->key, type_name(e->type));
    if (e->type == HE_CFG_INT || e->type == HE_CFG_DOUBLE || e->type == HE_CFG_VEC)
      printf(" [%g, %g]", e->min, e->max);
    if (e->type == HE_CFG_ENUM) printf(" {%s}", e->choices);
    printf(" default %s  %s\n", e->def ? e->def : "(required)", e->help ? e->help : "");
  }
}

/* The section of an override "section.key=value" (up to the last dot before '=', without
 * surrounding blanks): its start in *start and its length, or -1 if there is none. */
static int override_section(const char *ov, int *start)
{
  const char *eq = strchr(ov, '=');
  int dot = -1;
  for (const char *c = ov; eq && c < eq; c++)
    if (*c == '.') dot = (int)(c - ov);
  int s = 0;
  while (s < dot && isspace((unsigned char)ov[s])) s++;
  int e = dot;
  while (e > s && isspace((unsigned char)ov[e - 1])) e--;
  *start = s;
  return e > s ? e - s : -1;
}

/* Whether the section sec (len chars) is one of the space-separated names of list. */
static bool section_in(const char *sec, int len, const char *list)
{
  for (const char *p = list; *p;) {
    while (*p == ' ') p++;
    size_t w = strcspn(p, " ");
    if (w == 0) break;
    bool any = p[w - 1] == '*';
    size_t m = any ? w - 1 : w;
    if ((any ? (size_t)len > m : (size_t)len == m) && !strncmp(sec, p, m)) return true;
    p += w;
  }
  return false;
}

int he_cfg_overrides_split(const char *const *overrides, int noverrides, he_cfg_file_ov_t *files,
                           int nfiles, char *err, size_t errlen)
{
  for (int f = 0; f < nfiles; f++) files[f].n = 0;
  for (int i = 0; i < noverrides; i++) {
    const char *ov = overrides[i];
    int s0, len = override_section(ov, &s0);
    if (len < 0) {
      snprintf(err, errlen, "--set %s: expected SECTION.KEY=VALUE", ov);
      return -1;
    }
    he_cfg_file_ov_t *to = NULL;
    for (int f = 0; f < nfiles && !to; f++)
      if (files[f].sections && section_in(ov + s0, len, files[f].sections)) to = &files[f];
    for (int f = 0; f < nfiles && !to; f++)
      if (!files[f].sections) to = &files[f];
    if (!to) {
      int w = snprintf(err, errlen, "--set %s: unknown section (known:", ov);
      for (int f = 0; f < nfiles && w >= 0 && (size_t)w < errlen; f++)
        w += snprintf(err + w, errlen - w, "%s %s", f ? "," : "", files[f].sections);
      if (w >= 0 && (size_t)w < errlen) snprintf(err + w, errlen - w, ")");
      return -1;
    }
    if (to->n >= HE_CFG_MAX_OVERRIDES) {
      snprintf(err, errlen, "--set %s: more than %d overrides for one file", ov,
               HE_CFG_MAX_OVERRIDES);
      return -1;
    }
    to->ov[to->n++] = ov;
  }
  return 0;
}

int he_cfg_overrides_pick(const char *const *overrides, int noverrides, const char *sections,
                          const char **out, int nmax)
{
  int k = 0;
  for (int i = 0; i < noverrides; i++) {
    int s0, len = override_section(overrides[i], &s0);
    if (len < 0 || !section_in(overrides[i] + s0, len, sections)) continue;
    if (k >= nmax) return -1;
    out[k++] = overrides[i];
  }
  return k;
}
