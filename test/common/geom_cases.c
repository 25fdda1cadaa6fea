/* geom_cases — he/geom.h on fixed inputs, printed as JSON (%.17g, exact doubles) for
 * test_geom.py, which runs tools/hetools/geom.py on the same inputs. */
#include <math.h>
#include <stdio.h>

#include "he/geom.h"

static void vec(const char *key, const double *v, int n, const char *tail)
{
  printf("\"%s\": [", key);
  for (int i = 0; i < n; i++) printf("%s%.17g", i ? ", " : "", v[i]);
  printf("]%s", tail);
}

static const double W[][3] = {
    {0, 0, 0}, {1e-9, 0, 0}, {1e-9, -2e-9, 3e-9}, {5e-5, 2e-5, -7e-5}, {0.3, -0.2, 0.1},
    {1, 2, 3}, {0, 0, M_PI / 2}, {-1.2, 0.4, 1.9}, {0, M_PI - 1e-6, 0},
    {1.8, -1.8, 1.1}, {M_PI, 0, 0}, {0, 0, -M_PI}, {0.5773502691896258 * (M_PI - 1e-9),
    0.5773502691896258 * (M_PI - 1e-9), -0.5773502691896258 * (M_PI - 1e-9)},
};
#define NW (int)(sizeof W / sizeof W[0])

static const double Q[][4] = {
    {1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 0, 1}, {0.5, -0.5, 0.5, 0.5}, {0.9, 0.1, -0.3, 0.2},
    {-0.7, 0.2, 0.1, 0.6}, {2, 0, 0, 0}, {1e-3, 0.8, -0.6, 0},
};
#define NQ (int)(sizeof Q / sizeof Q[0])

static const double LOOK[][3][3] = {   /* c, look, up */
    {{1000, -125, 200}, {350, 0, 170}, {0, 0, 1}}, {{1000, 125, 200}, {350, 0, 170}, {0, 0, 1}},
    {{0, 0, 0}, {1, 2, 3}, {0, 1, 0}},             {{5, 5, 5}, {5, 5, 5}, {0, 0, 1}},
    {{0, 0, 0}, {0, 0, 10}, {0, 0, 1}},            {{0, 0, 0}, {1, 0, 0}, {0, 0, 0}},
    {{-300, 40, 900}, {350, 0, 170}, {0.1, -0.2, 0.97}},
};
#define NL (int)(sizeof LOOK / sizeof LOOK[0])

int main(void)
{
  double R[9], w[3], q[4], B[9], angle;
  he_so3_exp(B, W[4]);
  printf("{\"B\": [");
  for (int i = 0; i < 9; i++) printf("%s%.17g", i ? ", " : "", B[i]);
  printf("], \"exp_log\": [\n");
  for (int k = 0; k < NW; k++) {
    he_so3_exp(R, W[k]);
    he_so3_log(w, R);
    angle = he_so3_angle(R, B);
    printf(" {");
    vec("w", W[k], 3, ", ");
    vec("R", R, 9, ", ");
    vec("log", w, 3, ", ");
    vec("angle_to_B", &angle, 1, "}");
    printf("%s\n", k + 1 < NW ? "," : "");
  }
  printf("], \"quat\": [\n");
  for (int k = 0; k < NQ; k++) {
    he_quat_to_R(R, Q[k]);
    he_R_to_quat(q, R);
    printf(" {");
    vec("q", Q[k], 4, ", ");
    vec("R", R, 9, ", ");
    vec("quat", q, 4, "}");
    printf("%s\n", k + 1 < NQ ? "," : "");
  }
  printf("], \"look_at\": [\n");
  for (int k = 0; k < NL; k++) {
    int rc = he_look_at(R, LOOK[k][0], LOOK[k][1], LOOK[k][2]);
    printf(" {");
    vec("c", LOOK[k][0], 3, ", ");
    vec("look", LOOK[k][1], 3, ", ");
    vec("up", LOOK[k][2], 3, ", ");
    if (rc == 0) {
      double Rt[9];
      he_camera_turn(Rt, R, W[k + 3]);
      vec("R", R, 9, ", ");
      vec("turn", W[k + 3], 3, ", ");
      vec("turned", Rt, 9, "}");
    } else {
      printf("\"R\": null}");
    }
    printf("%s\n", k + 1 < NL ? "," : "");
  }
  printf("]}\n");
  return 0;
}
