#include "dmn_task.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dmn_grip.h"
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
  if (st->gripper && st->skill != HANDEYE_SKILL_REQUEST_T_SKILL_NONE)
    return fail(ps, "step '%s': a gripper step runs no skill (its 'skill' line comes after "
                "'gripper')", st->name);
  bool moves = false;
  for (int k = 0; k < 3; k++) moves = moves || st->move_mm[k] != 0 || st->rotate_rad[k] != 0;
  if (st->gripper && (moves || st->nsetpoints))
    return fail(ps, "step '%s': a gripper step takes no 'move', 'rotate' or 'setpoint'", st->name);
  if (st->gripper) return 0;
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
  if (st->skill == HANDEYE_SKILL_REQUEST_T_SKILL_MOVE && !moves)
    return fail(ps, "step '%s': skill move needs 'move DX DY DZ' (mm) or 'rotate RX RY RZ' "
                "(degrees)", st->name);
  if (st->skill != HANDEYE_SKILL_REQUEST_T_SKILL_MOVE && moves)
    return fail(ps, "step '%s': 'move' and 'rotate' are for the move skill", st->name);
  return 0;
}

#define MAX_WORDS 8

/* The state of one parse: the task being filled, the step keys go to (the defaults before the
 * first step), and the words of the current line. */
typedef struct {
  parser_t ps;
  dmn_task_t *out;
  dmn_step_t defaults;
  dmn_step_t *cur;       /* keys before the first step set every step's defaults */
  int step_line;
  bool have_repeat, have_task;
  int nw;
  char *w[MAX_WORDS];
} parse_t;

/* check_step on the step that began at step_line */
static int check_step_at(parse_t *st)
{
  int line = st->ps.line;
  st->ps.line = st->step_line;
  int rc = check_step(&st->ps, st->cur);
  st->ps.line = line;
  return rc;
}

static int kw_task(parse_t *st)
{
  if (st->have_task || st->out->nsteps > 0)
    return fail(&st->ps, "'task' must come once, before the steps");
  if (!valid_name(st->w[1])) return fail(&st->ps, "bad task name '%s'", st->w[1]);
  snprintf(st->out->name, sizeof st->out->name, "%s", st->w[1]);
  st->have_task = true;
  return 0;
}

/* scene FILE, tracker FILE, plant KEY VALUE: the world the task is written for (the plant's
 * scene, the tracker's config, a plant setting), read by the tools that start the system
 * ('tools/handeye demo'); the daemon checks their place and form and otherwise ignores them. */
static int kw_world(parse_t *st)
{
  if (st->out->nsteps > 0)
    return fail(&st->ps, "'%s' belongs before the steps (it describes the task's world)", st->w[0]);
  for (int i = 1; i < st->nw; i++)
    for (const char *c = st->w[i]; *c; c++)
      if (!isalnum((unsigned char)*c) && !strchr("_.-/,", *c))
        return fail(&st->ps, "%s: '%s' is not a path, key or value of [A-Za-z0-9_./,-]", st->w[0], st->w[i]);
  return 0;
}

static int kw_repeat(parse_t *st)
{
  if (st->have_repeat || st->out->nsteps > 0)
    return fail(&st->ps, "'repeat' must come once, before the steps");
  double v;
  if (number(&st->ps, st->w[1], "repeat", 1, 1000, &v) != 0) return -1;
  if (v != floor(v)) return fail(&st->ps, "repeat: %g is not a whole number", v);
  st->out->repeat = (int)v;
  st->have_repeat = true;
  return 0;
}

static int kw_let(parse_t *st)
{
  parser_t *ps = &st->ps;
  const char *name = st->w[1];
  if (!valid_name(name) || strchr(name, '.') || strchr(name, '-'))
    return fail(ps, "bad variable name '%s'", name);
  int i;
  for (i = 0; i < ps->nvars; i++)
    if (!strcmp(ps->var[i], name)) break;
  if (i == ps->nvars) {
    if (ps->nvars == DMN_TASK_MAX_VARS) return fail(ps, "more than %d variables", DMN_TASK_MAX_VARS);
    ps->nvars++;
  }
  snprintf(ps->var[i], DMN_NAME_MAX, "%s", name);
  return number(ps, st->w[2], name, -1e6, 1e6, &ps->val[i]) != 0 ? -1 : 0;
}

static int kw_step(parse_t *st)
{
  if (st->cur != &st->defaults && check_step_at(st) != 0) return -1;
  dmn_task_t *out = st->out;
  if (out->nsteps == DMN_TASK_MAX_STEPS) return fail(&st->ps, "more than %d steps", DMN_TASK_MAX_STEPS);
  if (!valid_name(st->w[1])) return fail(&st->ps, "bad step name '%s'", st->w[1]);
  st->cur = &out->step[out->nsteps++];
  *st->cur = st->defaults;
  st->cur->nsetpoints = 0; /* setpoint changes belong to one step, never defaults */
  snprintf(st->cur->name, sizeof st->cur->name, "%s", st->w[1]);
  st->step_line = st->ps.line;
  return 0;
}

static int kw_skill(parse_t *st)
{
  int s = dmn_skill_parse(st->w[1]);
  if (s < 0)
    return fail(&st->ps, "unknown skill '%s' (position, pose, align, align_point, gamma, hold, "
                "move)", st->w[1]);
  st->cur->skill = (int8_t)s;
  return 0;
}

static const char ROLE_KEYS[] = "pstlmx";

static int kw_role(parse_t *st)
{
  const char *v = st->w[1];
  int r = (int)(strchr(ROLE_KEYS, st->w[0][0]) - ROLE_KEYS);
  char nm[DMN_NAME_MAX], pt[DMN_NAME_MAX];
  dmn_role_split(v, nm, pt);
  bool line_role = dmn_role_is_line((dmn_role_t)r);
  bool at = strchr(v, '@') != NULL;
  if (!valid_name(nm) || (at && (!line_role || !valid_name(pt))))
    return fail(&st->ps, "bad feature name '%s'%s", v,
                at && !line_role ? " (LINE@POINT is for l and m only)" : "");
  snprintf(st->cur->role[r], DMN_NAME_MAX, "%s", v);
  return 0;
}

static int kw_setpoint(parse_t *st)
{
  dmn_step_t *cur = st->cur;
  if (cur == &st->defaults) return fail(&st->ps, "'setpoint' belongs inside a step");
  if (!valid_name(st->w[1])) return fail(&st->ps, "bad feature name '%s'", st->w[1]);
  int i;
  for (i = 0; i < cur->nsetpoints; i++)
    if (!strcmp(cur->setpoint[i].name, st->w[1])) break;
  if (i == cur->nsetpoints) {
    if (cur->nsetpoints == DMN_STEP_MAX_SETPOINTS)
      return fail(&st->ps, "more than %d setpoints in one step", DMN_STEP_MAX_SETPOINTS);
    cur->nsetpoints++;
  }
  dmn_setpoint_t *sp = &cur->setpoint[i];
  snprintf(sp->name, sizeof sp->name, "%s", st->w[1]);
  if (number(&st->ps, st->w[2], "setpoint d1", -100, 100, &sp->d1) != 0) return -1;
  if (number(&st->ps, st->w[3], "setpoint d2", -100, 100, &sp->d2) != 0) return -1;
  return 0;
}

/* The step keys that take one number: name, range, field. */
static const struct {
  const char *kw;
  double lo, hi;
  size_t offset;
} NUMBER_KEYS[] = {
    {"k1", 0, 100, offsetof(dmn_step_t, k1)},
    {"k2", 0, 100, offsetof(dmn_step_t, k2)},
    {"kd", 0, 100, offsetof(dmn_step_t, kd)},
    {"tolerance_px", 0.001, 1000, offsetof(dmn_step_t, tolerance_px)},
    {"dwell", 0, 3600, offsetof(dmn_step_t, dwell_s)},
    {"timeout", 0.1, 36000, offsetof(dmn_step_t, timeout_s)},
    {"ramp", 0, 3600, offsetof(dmn_step_t, ramp_s)},
};
#define NNUMBER_KEYS (sizeof NUMBER_KEYS / sizeof NUMBER_KEYS[0])

static int kw_number(parse_t *st)
{
  for (size_t k = 0; k < NNUMBER_KEYS; k++)
    if (!strcmp(NUMBER_KEYS[k].kw, st->w[0])) {
      double *field = (double *)((char *)st->cur + NUMBER_KEYS[k].offset);
      return number(&st->ps, st->w[1], NUMBER_KEYS[k].kw, NUMBER_KEYS[k].lo, NUMBER_KEYS[k].hi,
                    field) != 0 ? -1 : 0;
    }
  return -1;
}

static int kw_move(parse_t *st)
{
  const char *kw = st->w[0];
  dmn_step_t *cur = st->cur;
  if (cur == &st->defaults) return fail(&st->ps, "'%s' belongs inside a step", kw);
  bool mv = kw[0] == 'm';
  for (int k = 0; k < 3; k++) {
    double v;
    if (number(&st->ps, st->w[1 + k], kw, mv ? -1000 : -180, mv ? 1000 : 180, &v) != 0) return -1;
    if (mv) cur->move_mm[k] = v;
    else cur->rotate_rad[k] = v * M_PI / 180.0;
  }
  return 0;
}

/* gripper open|close: the step commands the gripper and runs no skill (the defaults' skill and
 * roles do not apply to it). */
static int kw_gripper(parse_t *st)
{
  dmn_step_t *cur = st->cur;
  if (cur == &st->defaults) return fail(&st->ps, "'gripper' belongs inside a step");
  int c = dmn_grip_parse(st->w[1]);
  if (c < 0) return fail(&st->ps, "gripper: expected open or close, got '%s'", st->w[1]);
  cur->gripper = (int8_t)c;
  cur->skill = HANDEYE_SKILL_REQUEST_T_SKILL_NONE;
  memset(cur->role, 0, sizeof cur->role);
  return 0;
}

/* k1_adaptive L0 LINF SLOPE: the gain schedule (SLOPE 0 = the fixed k1). */
static int kw_adaptive(parse_t *st)
{
  double v[3];
  static const char *what[3] = {"k1_adaptive L0", "k1_adaptive LINF", "k1_adaptive SLOPE"};
  for (int k = 0; k < 3; k++)
    if (number(&st->ps, st->w[1 + k], what[k], k < 2 ? 0.01 : 0, 100, &v[k]) != 0) return -1;
  memcpy(st->cur->k1_adaptive, v, sizeof v);
  st->cur->k1_adaptive_set = true;
  return 0;
}

static int kw_approach(parse_t *st)
{
  if (!strcmp(st->w[1], "on")) st->cur->approach = true;
  else if (!strcmp(st->w[1], "off")) st->cur->approach = false;
  else return fail(&st->ps, "approach: expected on or off, got '%s'", st->w[1]);
  return 0;
}

/* The task file's keywords: how many arguments each takes and what it does. */
typedef struct {
  const char *kw;
  int nargs;
  int (*parse)(parse_t *st);
} keyword_t;

static const keyword_t KEYWORDS[] = {
    {"task", 1, kw_task},         {"repeat", 1, kw_repeat},     {"let", 2, kw_let},
    {"step", 1, kw_step},         {"skill", 1, kw_skill},       {"setpoint", 3, kw_setpoint},
    {"move", 3, kw_move},         {"rotate", 3, kw_move},       {"approach", 1, kw_approach},
    {"scene", 1, kw_world},       {"tracker", 1, kw_world},     {"plant", 2, kw_world},
    {"gripper", 1, kw_gripper},
    {"k1_adaptive", 3, kw_adaptive},
};
#define NKEYWORDS (sizeof KEYWORDS / sizeof KEYWORDS[0])

static keyword_t keyword_find(const char *kw)
{
  static const keyword_t role = {"", 1, kw_role}, num = {"", 1, kw_number}, none = {"", 0, NULL};
  for (size_t k = 0; k < NKEYWORDS; k++)
    if (!strcmp(KEYWORDS[k].kw, kw)) return KEYWORDS[k];
  if (strlen(kw) == 1 && strchr(ROLE_KEYS, kw[0])) return role;
  for (size_t k = 0; k < NNUMBER_KEYS; k++)
    if (!strcmp(NUMBER_KEYS[k].kw, kw)) return num;
  return none;
}

/* Splits one line (comment cut, control characters refused) into st->w. */
static int split_words(parse_t *st, char *line)
{
  char *hash = strchr(line, '#');
  if (hash) *hash = '\0';
  for (char *c = line; *c; c++)
    if ((unsigned char)*c < 32 && *c != '\t' && *c != '\r')
      return fail(&st->ps, "control character 0x%02x in the text", (unsigned char)*c);
  st->nw = 0;
  char *save = NULL;
  for (char *tok = strtok_r(line, " \t\r=", &save); tok; tok = strtok_r(NULL, " \t\r=", &save)) {
    if (st->nw == MAX_WORDS) return fail(&st->ps, "too many words on the line");
    st->w[st->nw++] = tok;
  }
  return 0;
}

static int parse_line(parse_t *st, char *line)
{
  if (split_words(st, line) != 0) return -1;
  if (st->nw == 0) return 0;
  const char *kw = st->w[0];
  keyword_t k = keyword_find(kw);
  if (!k.parse) return fail(&st->ps, "unknown keyword '%s'", kw);
  if (st->nw != k.nargs + 1)
    return fail(&st->ps, "'%s' takes %d argument%s, got %d", kw, k.nargs, k.nargs == 1 ? "" : "s",
                st->nw - 1);
  return k.parse(st);
}

int dmn_task_parse(dmn_task_t *out, const char *text, const char *origin, char *err,
                   size_t errlen)
{
  parse_t st = {.ps = {.origin = origin ? origin : "task", .line = 0, .err = err, .errlen = errlen},
                .out = out};
  st.defaults.dwell_s = -1.0;
  st.cur = &st.defaults;

  memset(out, 0, sizeof *out);
  out->repeat = 1;
  if (!text) return fail(&st.ps, "no task text");

  const char *p = text;
  while (*p) {
    char line[512];
    const char *nl = strchr(p, '\n');
    size_t len = nl ? (size_t)(nl - p) : strlen(p);
    st.ps.line++;
    if (len >= sizeof line) return fail(&st.ps, "line longer than %zu characters", sizeof line - 1);
    memcpy(line, p, len);
    line[len] = '\0';
    p += len + (nl ? 1 : 0);
    if (parse_line(&st, line) != 0) return -1;
  }
  if (out->nsteps == 0) return fail(&st.ps, "no steps (a task needs at least one 'step NAME')");
  st.ps.line = st.step_line;
  return check_step(&st.ps, st.cur);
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
