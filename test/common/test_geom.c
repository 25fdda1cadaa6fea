/* test_geom — he/geom.h (SO(3) exp and log, quaternions, look-at, camera turn) on hard cases
 * (zero, 1e-9 rad, near and at pi) and seeded random rotations, and libvs's J J+ e split
 * (vs_error_split) against a direct solve. The suite "geom" of the test_common runner. */
#include "check_main.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "he/geom.h"
#include "test_geom.h"
#include "vs.h"

static double norm3(const double a[3]) { return sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

/* A seeded random unit vector. */
static void rand_unit(unsigned short seed[3], double k[3])
{
  double n;
  do {
    for (int i = 0; i < 3; i++) k[i] = 2 * erand48(seed) - 1;
    n = norm3(k);
  } while (n < 0.1 || n > 1);
  for (int i = 0; i < 3; i++) k[i] /= n;
}

static void assert_rotation(const double R[9], double tol)
{
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      double d = 0;
      for (int m = 0; m < 3; m++) d += R[3 * i + m] * R[3 * j + m];
      ck_assert_double_eq_tol(d, i == j, tol);
    }
  double det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) +
               R[2] * (R[3] * R[7] - R[4] * R[6]);
  ck_assert_double_eq_tol(det, 1, tol);
}

static double max_diff(const double *a, const double *b, int n)
{
  double m = 0;
  for (int i = 0; i < n; i++) m = fmax(m, fabs(a[i] - b[i]));
  return m;
}

/* exp(w) through the quaternion (cos t/2, sin t/2 k): an independent formula. */
static void exp_by_quat(double R[9], const double w[3])
{
  double t = norm3(w), q[4] = {cos(t / 2), 0, 0, 0};
  for (int i = 0; i < 3; i++) q[1 + i] = t > 0 ? sin(t / 2) * w[i] / t : 0;
  he_quat_to_R(R, q);
}

START_TEST(test_geom__angle_between_rotations)
{
  unsigned short seed[3] = {41, 42, 43};
  for (int n = 0; n < 100; n++) {
    double k[3], w[3], A[9], B[9], AB[9], t = M_PI * erand48(seed);
    rand_unit(seed, k);
    for (int i = 0; i < 3; i++) w[i] = t * k[i];
    he_so3_exp(B, (double[3]){0.3, -0.1, 0.2});
    he_so3_exp(A, w);
    for (int i = 0; i < 3; i++)     /* AB = Exp(w) B: the angle from B is t */
      for (int j = 0; j < 3; j++)
        AB[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
    ck_assert_double_eq_tol(he_so3_angle(AB, B), t, 1e-12);
    ck_assert_double_eq_tol(he_so3_angle(B, AB), t, 1e-12);
  }
  double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, R[9];
  he_so3_exp(R, (double[3]){1e-9, 0, 0});
  ck_assert_double_eq_tol(he_so3_angle(R, I), 1e-9, 1e-20);
}
END_TEST

START_TEST(test_geom__exp_log_round_trip_on_random_rotations)
{
  unsigned short seed[3] = {1, 2, 3};
  for (int n = 0; n < 1000; n++) {
    double k[3], w[3], R[9], Rq[9], v[3], R2[9];
    rand_unit(seed, k);
    double t = M_PI * erand48(seed);
    for (int i = 0; i < 3; i++) w[i] = t * k[i];
    he_so3_exp(R, w);
    assert_rotation(R, 1e-14);
    exp_by_quat(Rq, w);
    ck_assert_msg(max_diff(R, Rq, 9) < 1e-14, "exp vs quaternion at t = %.17g", t);
    he_so3_log(v, R);
    ck_assert_msg(max_diff(v, w, 3) < 1e-12, "log(exp(w)) - w = %g at t = %.17g",
                  max_diff(v, w, 3), t);
    he_so3_exp(R2, v);
    ck_assert(max_diff(R2, R, 9) < 1e-14);
  }
}
END_TEST

START_TEST(test_geom__tiny_angles_and_zero)
{
  const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, zero[3] = {0, 0, 0};
  double R[9], v[3];
  he_so3_exp(R, zero);
  ck_assert(memcmp(R, I, sizeof I) == 0);
  he_so3_log(v, I);
  ck_assert(v[0] == 0 && v[1] == 0 && v[2] == 0);
  unsigned short seed[3] = {7, 8, 9};
  const double ts[] = {1e-9, 3e-7, 1e-5, 0.99e-4, 1.01e-4, 1e-3};
  for (size_t j = 0; j < sizeof ts / sizeof ts[0]; j++) {
    double k[3], w[3];
    rand_unit(seed, k);
    for (int i = 0; i < 3; i++) w[i] = ts[j] * k[i];
    he_so3_exp(R, w);
    /* the off-diagonal entries carry w: [w]x + w w^T / 2 to third order */
    const double K[9] = {0, -w[2], w[1], w[2], 0, -w[0], -w[1], w[0], 0};
    for (int a = 0; a < 3; a++)
      for (int b = 0; b < 3; b++)
        if (a != b)
          ck_assert_double_eq_tol(R[3 * a + b], K[3 * a + b] + w[a] * w[b] / 2,
                                  1e-15 * ts[j] + ts[j] * ts[j] * ts[j]);
    he_so3_log(v, R);
    ck_assert_msg(max_diff(v, w, 3) <= 1e-12 * ts[j], "t = %g: relative error %g", ts[j],
                  max_diff(v, w, 3) / ts[j]);
  }
}
END_TEST

START_TEST(test_geom__angles_near_pi)
{
  unsigned short seed[3] = {4, 5, 6};
  const double eps[] = {1e-3, 1e-6, 1e-9, 1e-12};
  for (int n = 0; n < 50; n++)
    for (size_t j = 0; j < sizeof eps / sizeof eps[0]; j++) {
      double k[3], w[3], R[9], v[3];
      rand_unit(seed, k);
      for (int i = 0; i < 3; i++) w[i] = (M_PI - eps[j]) * k[i];
      he_so3_exp(R, w);
      assert_rotation(R, 1e-14);
      he_so3_log(v, R);
      ck_assert_msg(max_diff(v, w, 3) < 1e-12, "pi - %g: log(exp(w)) - w = %g", eps[j],
                    max_diff(v, w, 3));
    }
  /* at pi either sign: the rotation comes back, the angle is pi */
  for (int n = 0; n < 50; n++) {
    double k[3], w[3], R[9], v[3], R2[9];
    rand_unit(seed, k);
    for (int i = 0; i < 3; i++) w[i] = M_PI * k[i];
    he_so3_exp(R, w);
    he_so3_log(v, R);
    ck_assert_double_eq_tol(norm3(v), M_PI, 1e-12);
    he_so3_exp(R2, v);
    ck_assert(max_diff(R2, R, 9) < 1e-14);
  }
}
END_TEST

START_TEST(test_geom__quaternion_round_trip)
{
  unsigned short seed[3] = {11, 12, 13};
  for (int n = 0; n < 500; n++) {
    double q[4], R[9], p[4], Rw[9], nq = 0;
    for (int i = 0; i < 4; i++) q[i] = 2 * erand48(seed) - 1;
    if (n % 4 == 1) q[0] = 0;   /* half turns: the branches without a dominant w */
    for (int i = 0; i < 4; i++) nq += q[i] * q[i];
    for (int i = 0; i < 4; i++) q[i] /= sqrt(nq);
    he_quat_to_R(R, q);
    assert_rotation(R, 1e-14);
    he_R_to_quat(p, R);
    ck_assert(p[0] >= 0);
    double s = q[0] < 0 || (q[0] == 0 && q[1] * p[1] + q[2] * p[2] + q[3] * p[3] < 0) ? -1 : 1;
    for (int i = 0; i < 4; i++) ck_assert_double_eq_tol(p[i], s * q[i], 1e-14);
    /* the quaternion's rotation is the exp of its rotation vector */
    double v[3];
    he_so3_log(v, R);
    exp_by_quat(Rw, v);
    ck_assert(max_diff(Rw, R, 9) < 1e-14);
  }
}
END_TEST

START_TEST(test_geom__look_at_is_a_rotation_aimed_at_the_target)
{
  unsigned short seed[3] = {21, 22, 23};
  const double up[3] = {0, 0, 1};
  for (int n = 0; n < 200; n++) {
    double c[3], look[3], R[9], d[3];
    for (int i = 0; i < 3; i++) {
      c[i] = 2000 * erand48(seed) - 1000;
      look[i] = 2000 * erand48(seed) - 1000;
      d[i] = look[i] - c[i];
    }
    ck_assert_int_eq(he_look_at(R, c, look, up), 0);
    assert_rotation(R, 1e-14);
    double nd = norm3(d);
    for (int i = 0; i < 3; i++) ck_assert_double_eq_tol(R[6 + i], d[i] / nd, 1e-14);
    /* the target is on the optical axis: image (0, 0) in front; image down is against up */
    double x = 0, y = 0, z = 0;
    for (int i = 0; i < 3; i++) {
      x += R[i] * d[i];
      y += R[3 + i] * d[i];
      z += R[6 + i] * d[i];
    }
    ck_assert(fabs(x) < 1e-9 && fabs(y) < 1e-9 && z > 0);
    ck_assert(R[3] * up[0] + R[4] * up[1] + R[5] * up[2] <= 0);
    ck_assert_double_eq_tol(R[0] * up[0] + R[1] * up[1] + R[2] * up[2], 0, 1e-14);
  }
  /* the lab's camera 0 (config/cameras.ini) as libvs builds it */
  const double c0[3] = {1000, -125, 200}, aim[3] = {350, 0, 170};
  double R[9], Rv[9];
  ck_assert_int_eq(he_look_at(R, c0, aim, up), 0);
  ck_assert_int_eq(vs_camera_look_at(Rv, c0, aim, up), VS_OK);
  ck_assert(memcmp(R, Rv, sizeof R) == 0);
  /* degenerate: at the target, axis along up, no up, not finite */
  const double above[3] = {1000, -125, 900}, none[3] = {0, 0, 0}, bad[3] = {NAN, 0, 0};
  ck_assert_int_eq(he_look_at(R, c0, c0, up), -1);
  ck_assert_int_eq(he_look_at(R, c0, above, up), -1);
  ck_assert_int_eq(he_look_at(R, c0, aim, none), -1);
  ck_assert_int_eq(he_look_at(R, c0, bad, up), -1);
  ck_assert_int_eq(vs_camera_look_at(Rv, c0, above, up), VS_E_DEGENERATE);
}
END_TEST

START_TEST(test_geom__camera_turn_turns_the_axes)
{
  const double c0[3] = {1000, -125, 200}, aim[3] = {350, 0, 170}, up[3] = {0, 0, 1};
  const double w[3] = {0.01, -0.02, 0.3};
  double R[9], Rt[9], B[9];
  ck_assert_int_eq(he_look_at(R, c0, aim, up), 0);
  he_camera_turn(Rt, R, w);
  he_so3_exp(B, w);
  for (int a = 0; a < 3; a++)        /* axis a (row a of R) becomes B a */
    for (int i = 0; i < 3; i++) {
      double s = 0;
      for (int m = 0; m < 3; m++) s += B[3 * i + m] * R[3 * a + m];
      ck_assert_double_eq_tol(Rt[3 * a + i], s, 1e-15);
    }
  he_camera_turn(R, R, w);           /* in place */
  ck_assert(memcmp(R, Rt, sizeof R) == 0);
}
END_TEST

/* J J+ e by the normal equations and Cramer's rule (the direct solve), 3 translation columns. */
static void direct_split(double ec[4], const double J[4 * 6], const double e[4])
{
  double A[3][3] = {{0}}, b[3] = {0}, x[3];
  for (int r = 0; r < 4; r++)
    for (int i = 0; i < 3; i++) {
      b[i] += J[r * 6 + i] * e[r];
      for (int j = 0; j < 3; j++) A[i][j] += J[r * 6 + i] * J[r * 6 + j];
    }
#define DET3(M) (M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) - \
                 M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) + \
                 M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]))
  double det = DET3(A);
  for (int c = 0; c < 3; c++) {
    double M[3][3];
    memcpy(M, A, sizeof M);
    for (int r = 0; r < 3; r++) M[r][c] = b[r];
    x[c] = DET3(M) / det;
  }
#undef DET3
  for (int r = 0; r < 4; r++) ec[r] = J[r * 6] * x[0] + J[r * 6 + 1] * x[1] + J[r * 6 + 2] * x[2];
}

START_TEST(test_geom__error_split_against_a_direct_solve)
{
  unsigned short seed[3] = {31, 32, 33};
  for (int n = 0; n < 200; n++) {
    double J[4 * 6], e[4], ec[4], x0[3];
    for (int i = 0; i < 24; i++) J[i] = 2 * erand48(seed) - 1;   /* rotation columns ignored */
    for (int r = 0; r < 4; r++) e[r] = 2 * erand48(seed) - 1;
    vs_error_split_t sp;
    ck_assert_int_eq(vs_error_split(&sp, VS_SKILL_POSITION, J, e, 4), VS_OK);
    ck_assert_int_eq(sp.rows, 4);
    direct_split(ec, J, e);
    double r2 = 0;
    for (int r = 0; r < 4; r++) {
      ck_assert_double_eq_tol(sp.e_c[r], ec[r], 1e-9);
      ck_assert_double_eq_tol(sp.r[r], e[r] - sp.e_c[r], 1e-15);
      r2 += sp.r[r] * sp.r[r];
    }
    ck_assert_double_eq_tol(sp.r_norm, sqrt(r2), 1e-15);
    ck_assert(sp.r_norm > 1e-6);     /* 4 random rows, 3 columns: a remainder is left */
    for (int i = 0; i < 3; i++) {    /* ... orthogonal to every column J can move */
      double d = 0;
      for (int r = 0; r < 4; r++) d += J[r * 6 + i] * sp.r[r];
      ck_assert_double_eq_tol(d, 0, 1e-12);
    }
    /* an error J x0 (consistent stereo images) has no residual */
    for (int i = 0; i < 3; i++) x0[i] = 2 * erand48(seed) - 1;
    for (int r = 0; r < 4; r++) e[r] = J[r * 6] * x0[0] + J[r * 6 + 1] * x0[1] + J[r * 6 + 2] * x0[2];
    ck_assert_int_eq(vs_error_split(&sp, VS_SKILL_HOLD, J, e, 4), VS_OK);
    ck_assert_msg(sp.r_norm < 1e-12, "residual %g of a consistent error", sp.r_norm);
    ck_assert(max_diff(sp.e_c, e, 4) < 1e-12);
  }
}
END_TEST

START_TEST(test_geom__error_split_square_singular_and_bad_input)
{
  double J[6 * 6] = {0}, e[6] = {1, -2, 3, -4, 5, -6};
  for (int i = 0; i < 6; i++) J[i * 6 + i] = 1 + i;
  vs_error_split_t sp;
  ck_assert_int_eq(vs_error_split(&sp, VS_SKILL_POSE, J, e, 6), VS_OK);
  ck_assert(memcmp(sp.e_c, e, sizeof e) == 0 && sp.r_norm == 0);   /* J J+ = I */
  ck_assert_int_eq(vs_error_split(&sp, VS_SKILL_ALIGN, J, e, 4), VS_OK);
  ck_assert(memcmp(sp.e_c, e, 4 * sizeof(double)) == 0 && sp.r_norm == 0);
  /* POSITION with a rank-2 translation block: singular, zeroed */
  double Js[4 * 6] = {1, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 1, 0, 0, 0, 0, 2, -1, 0, 0, 0, 0};
  ck_assert_int_eq(vs_error_split(&sp, VS_SKILL_POSITION, Js, e, 4), VS_E_SINGULAR);
  ck_assert(sp.rows == 0 && sp.r_norm == 0 && sp.e_c[0] == 0);
  e[2] = NAN;
  ck_assert_int_eq(vs_error_split(&sp, VS_SKILL_POSITION, J, e, 4), VS_E_NONFINITE);
  ck_assert_int_eq(vs_error_split(&sp, VS_SKILL_POSITION, J, e, 0), VS_E_ARG);
  ck_assert_int_eq(vs_error_split(&sp, (vs_skill_kind_t)9, J, e, 4), VS_E_ARG);
  ck_assert_int_eq(vs_error_split(NULL, VS_SKILL_POSITION, J, e, 4), VS_E_ARG);
}
END_TEST

START_TEST(test_geom__image_line_foot_and_intersection)
{
  /* l: the line y = 0.2 (normal (0, 1), p . l = 0 on it), m: x = y through the origin */
  const double l[3] = {0, 1, -0.2}, s = sqrt(0.5), m[3] = {s, -s, 0}, p[2] = {0.3, -0.5};
  double x[2];
  ck_assert_int_eq(vs_line_foot(x, l, p), VS_OK);
  ck_assert_double_eq_tol(x[0], 0.3, 1e-15);
  ck_assert_double_eq_tol(x[1], 0.2, 1e-15);
  ck_assert_int_eq(vs_line_foot(x, m, p), VS_OK);   /* on m, and p - x along its normal */
  ck_assert_double_eq_tol(x[0] * m[0] + x[1] * m[1] + m[2], 0, 1e-15);
  ck_assert_double_eq_tol((p[0] - x[0]) * m[1] - (p[1] - x[1]) * m[0], 0, 1e-15);
  ck_assert_int_eq(vs_line_intersect(x, l, m), VS_OK);
  ck_assert_double_eq_tol(x[0], 0.2, 1e-15);
  ck_assert_double_eq_tol(x[1], 0.2, 1e-15);
  const double l2[3] = {0, -1, 0.7}, bad[3] = {0, 2, 0};
  ck_assert_int_eq(vs_line_intersect(x, l, l2), VS_E_DEGENERATE);   /* parallel */
  ck_assert(x[0] == 0 && x[1] == 0);
  ck_assert_int_eq(vs_line_foot(x, bad, p), VS_E_ARG);
}
END_TEST

void geom_cases_add(SRunner *sr)
{
  const he_check_case_t cases[] = {
      {"geom", "so3", test_geom__exp_log_round_trip_on_random_rotations, 0, NULL},
      {"geom", "so3", test_geom__tiny_angles_and_zero, 0, NULL},
      {"geom", "so3", test_geom__angles_near_pi, 0, NULL},
      {"geom", "so3", test_geom__quaternion_round_trip, 0, NULL},
      {"geom", "so3", test_geom__angle_between_rotations, 0, NULL},
      {"geom", "look_at", test_geom__look_at_is_a_rotation_aimed_at_the_target, 0, NULL},
      {"geom", "look_at", test_geom__camera_turn_turns_the_axes, 0, NULL},
      {"geom", "error_split", test_geom__error_split_against_a_direct_solve, 0, NULL},
      {"geom", "error_split", test_geom__error_split_square_singular_and_bad_input, 0, NULL},
      {"geom", "image_lines", test_geom__image_line_foot_and_intersection, 0, NULL},
  };
  he_check_add(sr, cases, HE_NCASES(cases));
}
