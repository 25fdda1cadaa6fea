#include "dmn_task.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lcmtypes/handeye_skill_request_t.h"

#define P_ (1u << DMN_ROLE_P)
#define S_ (1u << DMN_ROLE_S)
#define T_ (1u << DMN_ROLE_T)
#define L_ (1u << DMN_ROLE_L)
#define M_ (1u << DMN_ROLE_M)
#define X_ (1u << DMN_ROLE_X)

static const struct {
  int8_t skill;
  const char *name;
  unsigned roles;
} skills[] = {
    {HANDEYE_SKILL_REQUEST_T_SKILL_POSITION, "position", P_ | S_},
    {HANDEYE_SKILL_REQUEST_T_SKILL_POSE, "pose", P_ | S_ | T_ | L_ | M_},
    {HANDEYE_SKILL_REQUEST_T_SKILL_ALIGN, "align", P_ | S_ | L_},
    {HANDEYE_SKILL_REQUEST_T_SKILL_ALIGN_POINT, "align_point", P_ | S_ | L_ | X_},
    {HANDEYE_SKILL_REQUEST_T_SKILL_GAMMA, "gamma", P_ | S_ | T_ | L_ | M_},
    {HANDEYE_SKILL_REQUEST_T_SKILL_HOLD, "hold", S_},
    {HANDEYE_SKILL_REQUEST_T_SKILL_MOVE, "move", 0},
};
#define NSKILLS (sizeof skills / sizeof skills[0])

static const char *role_names[DMN_NROLES] = {"P", "S", "T", "L", "M", "X"};

unsigned dmn_skill_roles(int8_t skill)
{
  for (size_t i = 0; i < NSKILLS; i++)
    if (skills[i].skill == skill) return skills[i].roles;
  return 0;
}

bool dmn_skill_known(int8_t skill)
{
  for (size_t i = 0; i < NSKILLS; i++)
    if (skills[i].skill == skill) return true;
  return false;
}

bool dmn_role_is_line(dmn_role_t r) { return r == DMN_ROLE_L || r == DMN_ROLE_M; }

const char *dmn_skill_name(int8_t skill)
{
  for (size_t i = 0; i < NSKILLS; i++)
    if (skills[i].skill == skill) return skills[i].name;
  return skill == HANDEYE_SKILL_REQUEST_T_SKILL_NONE ? "none" : "?";
}

int dmn_skill_parse(const char *word)
{
  for (size_t i = 0; i < NSKILLS; i++)
    if (!strcmp(skills[i].name, word)) return skills[i].skill;
  return -1;
}

const char *dmn_role_name(dmn_role_t r) { return (unsigned)r < DMN_NROLES ? role_names[r] : "?"; }

void dmn_role_split(const char *role, char name[DMN_NAME_MAX], char point[DMN_NAME_MAX])
{
  const char *at = strchr(role, '@');
  if (!at) {
    snprintf(name, DMN_NAME_MAX, "%s", role);
    point[0] = '\0';
  } else {
    snprintf(name, DMN_NAME_MAX, "%.*s", (int)(at - role), role);
    snprintf(point, DMN_NAME_MAX, "%s", at + 1);
  }
}

/* ---- parser --------------------------------------------------------------------------- */

typedef struct {
  const char *origin;
  int line;
  char *err;
  size_t errlen;
  int nvars;
  char var[DMN_TASK_MAX_VARS][DMN_NAME_MAX];
  double val[DMN_TASK_MAX_VARS];
} parser_t;

__attribute__((format(printf, 2, 3))) static int fail(parser_t *ps, const char *fmt, ...)
{
  char msg[384];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  snprintf(ps->err, ps->errlen, "%s:%d: %s", ps->origin, ps->line, msg);
  return -1;
}

static bool valid_name(const char *s)
{
  if (!*s || strlen(s) >= DMN_NAME_MAX) return false;
  for (; *s; s++)
    if (!(isalnum((unsigned char)*s) || *s == '_' || *s == '.' || *s == '-')) return false;
  return true;
}

/* A number, or $var / -$var defined by an earlier `let`. */
static int number(parser_t *ps, const char *word, const char *what, double lo, double hi,
                  double *out)
{
  double v;
  const char *w = word;
  double sign = 1.0;
  if (w[0] == '-' && w[1] == '$') { sign = -1.0; w++; }
  if (w[0] == '$') {
    int i;
    for (i = 0; i < ps->nvars; i++)
      if (!strcmp(ps->var[i], w + 1)) break;
    if (i == ps->nvars) return fail(ps, "%s: unknown variable '%s' (define it with let)", what, w);
    v = sign * ps->val[i];
  } else {
    char *end;
    errno = 0;
    v = strtod(word, &end);
    if (end == word || *end || errno == ERANGE || !isfinite(v))
      return fail(ps, "%s: '%s' is not a number", what, word);
  }
  if (v < lo || v > hi) return fail(ps, "%s: %g is outside [%g, %g]", what, v, lo, hi);
  *out = v;
  return 0;
}

static int check_step(parser_t *ps, const dmn_step_t *st)
{
  if (st->skill == HANDEYE_SKILL_REQUEST_T_SKILL_NONE)
    return fail(ps, "step '%s' has no skill line", st->name);
  unsigned need = dmn_skill_roles(st->skill);
  for (int r = 0; r < DMN_NROLES; r++) {
    bool has = st->role[r][0] != '\0';
    if ((need & (1u << r)) && !has)
      return fail(ps, "step '%s': skill %s needs feature role %s (line '%c NAME')", st->name,
                  dmn_skill_name(st->skill), role_names[r], tolower((unsigned char)role_names[r][0]));
  }
  if (st->approach && st->skill != HANDEYE_SKILL_REQUEST_T_SKILL_POSE)
    return fail(ps, "step '%s': approach is only for the pose skill", st->name);
  bool moves = false;
  for (int k = 0; k < 3; k++) moves = moves || st->move_mm[k] != 0 || st->rotate_rad[k] != 0;
  if (st->skill == HANDEYE_SKILL_REQUEST_T_SKILL_MOVE && !moves)
    return fail(ps, "step '%s': skill move needs 'move DX DY DZ' (mm) or 'rotate RX RY RZ' "
                "(degrees)", st->name);
  if (st->skill != HANDEYE_SKILL_REQUEST_T_SKILL_MOVE && moves)
    return fail(ps, "step '%s': 'move' and 'rotate' are for the move skill", st->name);
  return 0;
}

#define MAX_WORDS 8

int dmn_task_parse(dmn_task_t *out, const char *text, const char *origin, char *err,
                   size_t errlen)
{
  static const dmn_step_t zero_step;
  parser_t ps = {.origin = origin ? origin : "task", .line = 0, .err = err, .errlen = errlen};
  dmn_step_t defaults = zero_step;
  defaults.dwell_s = -1.0;
  dmn_step_t *cur = &defaults;   /* keys before the first step set every step's defaults */
  int step_line = 0;
  bool have_repeat = false, have_task = false;

  memset(out, 0, sizeof *out);
  out->repeat = 1;
  if (!text) { ps.line = 0; return fail(&ps, "no task text"); }

  const char *p = text;
  while (*p) {
    char line[512];
    const char *nl = strchr(p, '\n');
    size_t len = nl ? (size_t)(nl - p) : strlen(p);
    ps.line++;
    if (len >= sizeof line) return fail(&ps, "line longer than %zu characters", sizeof line - 1);
    memcpy(line, p, len);
    line[len] = '\0';
    p += len + (nl ? 1 : 0);

    char *hash = strchr(line, '#');
    if (hash) *hash = '\0';
    for (char *c = line; *c; c++)
      if ((unsigned char)*c < 32 && *c != '\t' && *c != '\r')
        return fail(&ps, "control character 0x%02x in the text", (unsigned char)*c);
    char *w[MAX_WORDS];
    int nw = 0;
    char *save = NULL;
    for (char *tok = strtok_r(line, " \t\r=", &save); tok; tok = strtok_r(NULL, " \t\r=", &save)) {
      if (nw == MAX_WORDS) return fail(&ps, "too many words on the line");
      w[nw++] = tok;
    }
    if (nw == 0) continue;
    const char *kw = w[0];
#define NARGS(n)                                                                   \
  do {                                                                             \
    if (nw != (n) + 1) return fail(&ps, "'%s' takes %d argument%s, got %d", kw, (n), \
                                   (n) == 1 ? "" : "s", nw - 1);                   \
  } while (0)

    if (!strcmp(kw, "task")) {
      NARGS(1);
      if (have_task || out->nsteps > 0) return fail(&ps, "'task' must come once, before the steps");
      if (!valid_name(w[1])) return fail(&ps, "bad task name '%s'", w[1]);
      snprintf(out->name, sizeof out->name, "%s", w[1]);
      have_task = true;
    } else if (!strcmp(kw, "repeat")) {
      NARGS(1);
      if (have_repeat || out->nsteps > 0)
        return fail(&ps, "'repeat' must come once, before the steps");
      double v;
      if (number(&ps, w[1], "repeat", 1, 1000, &v) != 0) return -1;
      if (v != floor(v)) return fail(&ps, "repeat: %g is not a whole number", v);
      out->repeat = (int)v;
      have_repeat = true;
    } else if (!strcmp(kw, "let")) {
      NARGS(2);
      if (!valid_name(w[1]) || strchr(w[1], '.') || strchr(w[1], '-'))
        return fail(&ps, "bad variable name '%s'", w[1]);
      int i;
      for (i = 0; i < ps.nvars; i++)
        if (!strcmp(ps.var[i], w[1])) break;
      if (i == ps.nvars) {
        if (ps.nvars == DMN_TASK_MAX_VARS)
          return fail(&ps, "more than %d variables", DMN_TASK_MAX_VARS);
        ps.nvars++;
      }
      snprintf(ps.var[i], DMN_NAME_MAX, "%s", w[1]);
      if (number(&ps, w[2], w[1], -1e6, 1e6, &ps.val[i]) != 0) return -1;
    } else if (!strcmp(kw, "step")) {
      NARGS(1);
      if (cur != &defaults && check_step(&(parser_t){.origin = ps.origin, .line = step_line,
                                                      .err = err, .errlen = errlen},
                                         cur) != 0)
        return -1;
      if (out->nsteps == DMN_TASK_MAX_STEPS)
        return fail(&ps, "more than %d steps", DMN_TASK_MAX_STEPS);
      if (!valid_name(w[1])) return fail(&ps, "bad step name '%s'", w[1]);
      cur = &out->step[out->nsteps++];
      *cur = defaults;
      cur->nsetpoints = 0;       /* setpoint changes belong to one step, never defaults */
      snprintf(cur->name, sizeof cur->name, "%s", w[1]);
      step_line = ps.line;
    } else if (!strcmp(kw, "skill")) {
      NARGS(1);
      int s = dmn_skill_parse(w[1]);
      if (s < 0)
        return fail(&ps, "unknown skill '%s' (position, pose, align, align_point, gamma, hold, "
                    "move)", w[1]);
      cur->skill = (int8_t)s;
    } else if (strlen(kw) == 1 && strchr("pstlmx", kw[0])) {
      NARGS(1);
      int r = (int)(strchr("pstlmx", kw[0]) - "pstlmx");
      char nm[DMN_NAME_MAX], pt[DMN_NAME_MAX];
      dmn_role_split(w[1], nm, pt);
      bool line_role = dmn_role_is_line((dmn_role_t)r);
      if (!valid_name(nm) || (strchr(w[1], '@') && (!line_role || !valid_name(pt))))
        return fail(&ps, "bad feature name '%s'%s", w[1],
                    strchr(w[1], '@') && !line_role ? " (LINE@POINT is for l and m only)" : "");
      snprintf(cur->role[r], DMN_NAME_MAX, "%s", w[1]);
    } else if (!strcmp(kw, "setpoint")) {
      NARGS(3);
      if (cur == &defaults) return fail(&ps, "'setpoint' belongs inside a step");
      if (!valid_name(w[1])) return fail(&ps, "bad feature name '%s'", w[1]);
      int i;
      for (i = 0; i < cur->nsetpoints; i++)
        if (!strcmp(cur->setpoint[i].name, w[1])) break;
      if (i == cur->nsetpoints) {
        if (cur->nsetpoints == DMN_STEP_MAX_SETPOINTS)
          return fail(&ps, "more than %d setpoints in one step", DMN_STEP_MAX_SETPOINTS);
        cur->nsetpoints++;
      }
      dmn_setpoint_t *sp = &cur->setpoint[i];
      snprintf(sp->name, sizeof sp->name, "%s", w[1]);
      if (number(&ps, w[2], "setpoint d1", -100, 100, &sp->d1) != 0) return -1;
      if (number(&ps, w[3], "setpoint d2", -100, 100, &sp->d2) != 0) return -1;
    } else if (!strcmp(kw, "k1")) {
      NARGS(1);
      if (number(&ps, w[1], "k1", 0, 100, &cur->k1) != 0) return -1;
    } else if (!strcmp(kw, "k2")) {
      NARGS(1);
      if (number(&ps, w[1], "k2", 0, 100, &cur->k2) != 0) return -1;
    } else if (!strcmp(kw, "kd")) {
      NARGS(1);
      if (number(&ps, w[1], "kd", 0, 100, &cur->kd) != 0) return -1;
    } else if (!strcmp(kw, "tolerance_px")) {
      NARGS(1);
      if (number(&ps, w[1], "tolerance_px", 0.001, 1000, &cur->tolerance_px) != 0) return -1;
    } else if (!strcmp(kw, "dwell")) {
      NARGS(1);
      if (number(&ps, w[1], "dwell", 0, 3600, &cur->dwell_s) != 0) return -1;
    } else if (!strcmp(kw, "timeout")) {
      NARGS(1);
      if (number(&ps, w[1], "timeout", 0.1, 36000, &cur->timeout_s) != 0) return -1;
    } else if (!strcmp(kw, "ramp")) {
      NARGS(1);
      if (number(&ps, w[1], "ramp", 0, 3600, &cur->ramp_s) != 0) return -1;
    } else if (!strcmp(kw, "move") || !strcmp(kw, "rotate")) {
      NARGS(3);
      if (cur == &defaults) return fail(&ps, "'%s' belongs inside a step", kw);
      bool mv = kw[0] == 'm';
      for (int k = 0; k < 3; k++) {
        double v;
        if (number(&ps, w[1 + k], kw, mv ? -1000 : -180, mv ? 1000 : 180, &v) != 0) return -1;
        if (mv) cur->move_mm[k] = v;
        else cur->rotate_rad[k] = v * M_PI / 180.0;
      }
    } else if (!strcmp(kw, "approach")) {
      NARGS(1);
      if (!strcmp(w[1], "on")) cur->approach = true;
      else if (!strcmp(w[1], "off")) cur->approach = false;
      else return fail(&ps, "approach: expected on or off, got '%s'", w[1]);
    } else {
      return fail(&ps, "unknown keyword '%s'", kw);
    }
#undef NARGS
  }
  if (out->nsteps == 0) return fail(&ps, "no steps (a task needs at least one 'step NAME')");
  ps.line = step_line;
  if (check_step(&ps, cur) != 0) return -1;
  return 0;
}

int dmn_task_load(dmn_task_t *out, const char *path, char *err, size_t errlen)
{
  FILE *f = fopen(path, "r");
  if (!f) {
    snprintf(err, errlen, "%s: cannot open: %s", path, strerror(errno));
    return -1;
  }
  static char buf[65536];
  size_t n = fread(buf, 1, sizeof buf - 1, f);
  bool more = !feof(f);
  fclose(f);
  if (more) {
    snprintf(err, errlen, "%s: longer than %zu bytes", path, sizeof buf - 1);
    return -1;
  }
  buf[n] = '\0';
  if (strlen(buf) != n) {
    snprintf(err, errlen, "%s: contains a NUL byte", path);
    return -1;
  }
  return dmn_task_parse(out, buf, path, err, errlen);
}
