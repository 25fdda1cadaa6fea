#include "he/geom.h"

#include <math.h>
#include <string.h>

static double dot3(const double a[3], const double b[3])
{
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void cross3(double o[3], const double a[3], const double b[3])
{
  double t[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  memcpy(o, t, sizeof t);
}

void he_so3_exp(double R[9], const double w[3])
{
  /* R = I + a [w]x + b [w]x^2 with a = sin(t)/t, b = (1 - cos t)/t^2 and [w]x^2 = w w^T - t^2 I */
  double t2 = dot3(w, w), t = sqrt(t2), a, b;
  if (t < 1e-4) {
    a = 1 - t2 / 6 * (1 - t2 / 20);
    b = 0.5 - t2 / 24 * (1 - t2 / 30);
  } else {
    double h = sin(t / 2);
    a = sin(t) / t;
    b = 2 * h * h / t2;   /* 1 - cos t without the cancellation */
  }
  const double K[9] = {0, -w[2], w[1], w[2], 0, -w[0], -w[1], w[0], 0};
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++)
      R[3 * i + j] = (i == j) * (1 - b * t2) + a * K[3 * i + j] + b * w[i] * w[j];
}

void he_so3_log(double w[3], const double R[9])
{
  double v[3] = {R[7] - R[5], R[2] - R[6], R[3] - R[1]};   /* 2 sin(t) k */
  double c = (R[0] + R[4] + R[8] - 1) / 2, nv = sqrt(dot3(v, v));
  double t = atan2(nv / 2, c);
  if (c > 0) {   /* t < pi/2: the axis of v is well determined */
    double f = nv > 0 ? t / nv : 0.5;
    for (int i = 0; i < 3; i++) w[i] = f * v[i];
    return;
  }
  /* t >= pi/2: (R + R^T)/2 = c I + (1 - c) k k^T; its largest diagonal entry has k_i^2 >= 1/3 */
  int i = (R[0] >= R[4] && R[0] >= R[8]) ? 0 : (R[4] >= R[8] ? 1 : 2);
  double d = 1 - c, k[3];
  double kk = (R[4 * i] - c) / d;
  k[i] = sqrt(kk > 0 ? kk : 0);
  for (int j = 0; j < 3; j++)
    if (j != i) k[j] = (R[3 * i + j] + R[3 * j + i]) / (2 * d * k[i]);
  double nk = sqrt(dot3(k, k)), s = dot3(k, v) < 0 ? -t / nk : t / nk;
  for (int j = 0; j < 3; j++) w[j] = s * k[j];
}

double he_so3_angle(const double Ra[9], const double Rb[9])
{
  double M[9], w[3];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++)
      M[3 * i + j] = Ra[3 * i] * Rb[3 * j] + Ra[3 * i + 1] * Rb[3 * j + 1] + Ra[3 * i + 2] * Rb[3 * j + 2];
  he_so3_log(w, M);
  return sqrt(dot3(w, w));
}

void he_quat_to_R(double R[9], const double q[4])
{
  double n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3], s = 2 / n2;
  double w = q[0], x = q[1], y = q[2], z = q[3];
  double o[9] = {1 - s * (y * y + z * z), s * (x * y - w * z), s * (x * z + w * y),
                 s * (x * y + w * z), 1 - s * (x * x + z * z), s * (y * z - w * x),
                 s * (x * z - w * y), s * (y * z + w * x), 1 - s * (x * x + y * y)};
  memcpy(R, o, sizeof o);
}

void he_R_to_quat(double q[4], const double R[9])
{
  /* Shepperd: divide by the largest of 4 w^2, 4 x^2, 4 y^2, 4 z^2 */
  double tr = R[0] + R[4] + R[8], o[4];
  if (tr > 0) {
    double s = sqrt(tr + 1) * 2;
    o[0] = s / 4; o[1] = (R[7] - R[5]) / s; o[2] = (R[2] - R[6]) / s; o[3] = (R[3] - R[1]) / s;
  } else if (R[0] > R[4] && R[0] > R[8]) {
    double s = sqrt(1 + R[0] - R[4] - R[8]) * 2;
    o[0] = (R[7] - R[5]) / s; o[1] = s / 4; o[2] = (R[1] + R[3]) / s; o[3] = (R[2] + R[6]) / s;
  } else if (R[4] > R[8]) {
    double s = sqrt(1 + R[4] - R[0] - R[8]) * 2;
    o[0] = (R[2] - R[6]) / s; o[1] = (R[1] + R[3]) / s; o[2] = s / 4; o[3] = (R[5] + R[7]) / s;
  } else {
    double s = sqrt(1 + R[8] - R[0] - R[4]) * 2;
    o[0] = (R[3] - R[1]) / s; o[1] = (R[2] + R[6]) / s; o[2] = (R[5] + R[7]) / s; o[3] = s / 4;
  }
  double n = sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2] + o[3] * o[3]);
  if (o[0] < 0) n = -n;
  for (int i = 0; i < 4; i++) q[i] = o[i] / n;
}

int he_look_at(double R[9], const double c[3], const double look[3], const double up[3])
{
  double z[3] = {look[0] - c[0], look[1] - c[1], look[2] - c[2]}, x[3], y[3];
  double nz = sqrt(dot3(z, z)), nu = sqrt(dot3(up, up));
  if (!(nz > 1e-9) || !isfinite(nz) || !isfinite(nu)) return -1;
  for (int i = 0; i < 3; i++) z[i] /= nz;
  cross3(x, z, up);
  double nx = sqrt(dot3(x, x));
  if (!(nx > 1e-9 * nu)) return -1;
  for (int i = 0; i < 3; i++) x[i] /= nx;
  cross3(y, z, x);
  for (int i = 0; i < 3; i++) {
    R[i] = x[i];
    R[3 + i] = y[i];
    R[6 + i] = z[i];
  }
  return 0;
}

void he_camera_turn(double R_out[9], const double R[9], const double w[3])
{
  double B[9], o[9];
  he_so3_exp(B, w);
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++)
      o[3 * i + j] = R[3 * i] * B[3 * j] + R[3 * i + 1] * B[3 * j + 1] + R[3 * i + 2] * B[3 * j + 2];
  memcpy(R_out, o, sizeof o);
}
