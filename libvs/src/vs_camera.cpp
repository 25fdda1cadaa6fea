#include "vs.h"
#pragma GCC diagnostic ignored "-Wunused-parameter"
extern "C" {
const char * vs_strerror(int code) { return "unknown error"; }
int vs_camera_init(vs_camera_t *out, double fx, double fy, double cx, double cy, double k1,
                   double k2, double p1, double p2, const double c[3], const double R[9]) { return VS_E_ARG; }
int vs_camera_init_unit(vs_camera_t *out, const double c[3], const double R[9]) { return VS_E_ARG; }
int vs_camera_look_at(double R[9], const double c[3], const double look_at[3], const double up[3]) { return VS_E_ARG; }
int vs_camera_pixel_to_point(double p[2], const vs_camera_t *cam, double u_px, double v_px) { return VS_E_ARG; }
int vs_camera_point_to_pixel(double *u_px, double *v_px, const vs_camera_t *cam, const double p[2]) { return VS_E_ARG; }
int vs_camera_pixel_line_to_line(double l[3], const vs_camera_t *cam, double u_ref_px,
                                 double v_ref_px, double nx, double ny, double d_px) { return VS_E_ARG; }
int vs_line_from_points(double l[3], const double x0[2], const double x1[2]) { return VS_E_ARG; }
int vs_project_point(double p[2], double *J_opt, const vs_camera_t *cam, const double P[3]) { return VS_E_ARG; }
int vs_project_line(double l[3], const vs_camera_t *cam, const double Ld[3], const double Lv[3]) { return VS_E_ARG; }
}
