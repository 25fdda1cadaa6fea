/* he/config.h — table-driven configuration (INI files under config/, read also by the Python
 * tools with tools/hetools/ini.py, the same syntax).
 *
 * A process describes its keys in a table of {section, key, type, min, max, default, offset};
 * he_cfg_load() fills the caller's struct from the defaults, then the file, then the
 * "section.key=value" overrides of the command line. Unknown sections or keys, values that do
 * not parse, values out of [min, max] and missing required keys are errors: the message names
 * the file, the line and the key ("config/handeyed.ini:12: [control] rate_hz: 400 is above
 * the maximum 20"). Sections not in the table may be handed to a callback (repeated objects
 * such as features or scene objects). */
#ifndef HE_CONFIG_H
#define HE_CONFIG_H
#include <stdbool.h>
#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
  HE_CFG_INT,      /* int field */
  HE_CFG_DOUBLE,   /* double field */
  HE_CFG_BOOL,     /* bool field: true/false/yes/no/on/off/1/0 */
  HE_CFG_STRING,   /* char[n] field, n = size; longer is an error */
  HE_CFG_VEC,      /* double[n] field: n comma- or space-separated numbers, each in [min, max] */
  HE_CFG_ENUM      /* int field: one of the |-separated words in choices, stored as its index */
} he_cfg_type_t;

typedef struct {
  const char *section;
  const char *key;
  he_cfg_type_t type;
  double min, max;        /* numeric bounds (INT, DOUBLE, VEC) */
  const char *def;        /* default as text; NULL = the key is required */
  size_t offset;          /* offsetof(struct, field) */
  size_t size;            /* STRING: buffer size; VEC: element count */
  const char *choices;    /* ENUM: "dynamic|static" */
  const char *help;       /* one line, with the unit */
} he_cfg_entry_t;

/* Table rows for a field of struct T whose key is the field's name: the offset, and for STRING
 * and VEC the size, are taken from T; min, max and the default as in he_cfg_entry_t (BOOL's
 * default is the word true or false). Used as initialisers of he_cfg_entry_t. */
#define HE_CFG_ROW_INT(T, sec, field, min, max, def, help) \
  {sec, #field, HE_CFG_INT, min, max, def, offsetof(T, field), 0, NULL, help}
#define HE_CFG_ROW_DOUBLE(T, sec, field, min, max, def, help) \
  {sec, #field, HE_CFG_DOUBLE, min, max, def, offsetof(T, field), 0, NULL, help}
#define HE_CFG_ROW_BOOL(T, sec, field, def, help) /* def: true or false */ \
  {sec, #field, HE_CFG_BOOL, 0, 0, #def, offsetof(T, field), 0, NULL, help}
#define HE_CFG_ROW_STRING(T, sec, field, def, help) \
  {sec, #field, HE_CFG_STRING, 0, 0, def, offsetof(T, field), sizeof(((T *)0)->field), NULL, help}
#define HE_CFG_ROW_VEC(T, sec, field, min, max, def, help)                    \
  {sec, #field, HE_CFG_VEC, min, max, def, offsetof(T, field),                 \
   sizeof(((T *)0)->field) / sizeof(((T *)0)->field[0]), NULL, help}
#define HE_CFG_ROW_ENUM(T, sec, field, choices, def, help) \
  {sec, #field, HE_CFG_ENUM, 0, 0, def, offsetof(T, field), 0, choices, help}

/* Called for a key of a section the table does not know. Return 0 if taken, or -1 and write
 * a reason into why (size whylen) to reject it. */
typedef int (*he_cfg_other_fn)(void *user, const char *section, const char *key,
                               const char *value, int line, char *why, size_t whylen);

/* Loads defaults, then path (NULL = none), then overrides. obj is the struct the offsets point
 * into. Returns 0, or -1 with a message naming file, line and key in err (size errlen). */
int he_cfg_load(const he_cfg_entry_t *table, size_t n, void *obj, const char *path,
                const char *const *overrides, int noverrides, he_cfg_other_fn other, void *user,
                char *err, size_t errlen);

/* Parses one value of the given entry into obj. Returns 0 or -1 with a reason in why. */
int he_cfg_set(const he_cfg_entry_t *e, void *obj, const char *value, char *why, size_t whylen);

/* Helpers for "other" callbacks: parse n doubles / one double / one int / a bool from text.
 * Return 0, or -1 if the text is not exactly that. */
int he_cfg_parse_doubles(const char *text, double *out, size_t n);
int he_cfg_parse_double(const char *text, double *out);
int he_cfg_parse_int(const char *text, int *out);
int he_cfg_parse_bool(const char *text, bool *out);

/* --set ownership: which of a process's config files an override "section.key=value" belongs
 * to is decided by its section, by the two functions below only. A file's sections are a
 * space-separated list of names; a name ending in '*' stands for every section that begins with
 * the rest ("object.*": object.plate, object.tool). */
#define HE_CFG_MAX_OVERRIDES 64

typedef struct {
  const char *sections;                  /* in: the file's sections; NULL: every section that
                                            no other file of the split names */
  const char *ov[HE_CFG_MAX_OVERRIDES];  /* out: its overrides, in command-line order (the
                                            caller's strings, not copied) */
  int n;                                 /* out: how many */
} he_cfg_file_ov_t;

/* Sorts the overrides into files[0..nfiles-1]: each goes to the first file whose sections name
 * its section, else to the file with sections NULL. Returns 0, or -1 with err naming the
 * override: not SECTION.KEY=VALUE, a section no file takes ("--set x.y=1: unknown section
 * (known: ...)"), or more than HE_CFG_MAX_OVERRIDES for one file. */
int he_cfg_overrides_split(const char *const *overrides, int noverrides, he_cfg_file_ov_t *files,
                           int nfiles, char *err, size_t errlen);

/* Copies into out (at most nmax) the overrides whose section is one of sections (as above), in
 * order. Returns how many, or -1 if more than nmax match. */
int he_cfg_overrides_pick(const char *const *overrides, int noverrides, const char *sections,
                          const char **out, int nmax);

/* Prints the table as documentation (key, type, range, default, help) to stdout. */
void he_cfg_print(const he_cfg_entry_t *table, size_t n);

#ifdef __cplusplus
}
#endif
#endif
