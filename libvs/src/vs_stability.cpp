#include "vs.h"
#pragma GCC diagnostic ignored "-Wunused-parameter"
extern "C" {
int vs_stability_eigs(double eig_re[6], double eig_im[6], int *n_opt, vs_skill_kind_t kind,
                      const vs_rig_t *rig_true, const vs_rig_t *rig_cal,
                      const vs_geometry_t *goal, int xcam) { return VS_E_ARG; }
int vs_stability_2d(double M_opt[4], const vs_cam2d_t *true_cam, const vs_cam2d_t *cal_cam,
                    double Px, double Pz) { return VS_E_ARG; }
}
