/* The suite "geom" (test_geom.c) of the test_common runner. */
#ifndef TEST_GEOM_H
#define TEST_GEOM_H
#include <check.h>

Suite *geom_suite(void);
#endif
