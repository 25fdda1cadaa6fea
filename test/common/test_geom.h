/* The suite "geom" (test_geom.c) of the test_common runner. */
#ifndef TEST_GEOM_H
#define TEST_GEOM_H
#include "check_main.h"

/* Adds the geometry core's cases to sr. */
void geom_cases_add(SRunner *sr);
#endif
