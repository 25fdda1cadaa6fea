#include "vs.h"
#pragma GCC diagnostic ignored "-Wunused-parameter"
extern "C" {
int vs_point_triangulate(double P[3], double *cond_opt, const vs_rig_t *rig,
                         const vs_point_obs_t *obs) { return VS_E_ARG; }
int vs_point_update(double P[3], const vs_rig_t *rig, const vs_point_obs_t *obs,
                    const double u_opt[3], const double w_opt[3], const double a_opt[3],
                    double dt, double k3) { return VS_E_ARG; }
int vs_line_dir_estimate(double Lv[3], const vs_rig_t *rig, const vs_line_obs_t *obs,
                         const double Ld[3]) { return VS_E_ARG; }
int vs_line_dir_update(double Lv[3], const vs_rig_t *rig, const vs_line_obs_t *obs,
                       const double Ld[3], const double w_opt[3], double dt, double k4, bool exact) { return VS_E_ARG; }
int vs_center_estimate(double a[3], double Omega[9], double *rms_opt, const double *P_F,
                       const double *P_W, int n) { return VS_E_ARG; }
int vs_tool_offset(double off_F[3], const double a[3], const double Omega[9], const double Ld[3]) { return VS_E_ARG; }
}
