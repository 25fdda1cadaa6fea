/* check_main.c: main() of every Check runner (see check_main.h). */
#include "check_main.h"

#include <stdlib.h>
#include <string.h>

void he_check_add(SRunner *sr, const he_check_case_t *cases, size_t n)
{
  Suite *s = NULL;
  TCase *tc = NULL;
  const he_check_case_t *prev = NULL;
  for (size_t k = 0; k < n; k++) {
    const he_check_case_t *c = &cases[k];
    int same_suite = prev && strcmp(prev->suite, c->suite) == 0;
    if (!same_suite) {
      s = suite_create(c->suite);
      srunner_add_suite(sr, s);
    }
    if (!same_suite || strcmp(prev->name, c->name) != 0) {
      tc = tcase_create(c->name);
      if (c->opts && (c->opts->setup || c->opts->teardown))
        tcase_add_checked_fixture(tc, c->opts->setup, c->opts->teardown);
      if (c->timeout_s > 0)
        tcase_set_timeout(tc, c->timeout_s);
      suite_add_tcase(s, tc);
    }
    if (c->opts && c->opts->loop_end > 0)
      tcase_add_loop_test(tc, c->test, 0, c->opts->loop_end);
    else
      tcase_add_test(tc, c->test);
    prev = c;
  }
}

/* A runner's own he_check_setup() replaces this one. */
__attribute__((weak)) void he_check_setup(void)
{
}

int main(void)
{
  he_check_setup();
  SRunner *sr = srunner_create(NULL);
  he_check_suites(sr);
  srunner_run_all(sr, CK_ENV);
  int failed = srunner_ntests_failed(sr);
  srunner_free(sr);
  return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
