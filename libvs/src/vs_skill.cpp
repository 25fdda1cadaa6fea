#include "vs.h"
#pragma GCC diagnostic ignored "-Wunused-parameter"
extern "C" {
void vs_skill_params_default(vs_skill_params_t *p) {  }
vs_skill_t * vs_skill_create(vs_skill_kind_t kind, const vs_rig_t *rig,
                            const vs_skill_params_t *params, int *err_opt) { return nullptr; }
void vs_skill_destroy(vs_skill_t *s) {  }
void vs_skill_reset(vs_skill_t *s) {  }
void vs_skill_reset_integrator(vs_skill_t *s) {  }
int vs_skill_set_params(vs_skill_t *s, const vs_skill_params_t *params) { return VS_E_ARG; }
int vs_skill_set_rig(vs_skill_t *s, const vs_rig_t *rig) { return VS_E_ARG; }
int vs_skill_set_center(vs_skill_t *s, const double a[3]) { return VS_E_ARG; }
int vs_skill_step(vs_skill_out_t *out, double *J_opt, vs_skill_t *s, const vs_obs_t *obs,
                  const vs_twist_t *prev_opt, double dt) { return VS_E_ARG; }
int vs_twist_offset(double dx[3], double drot[3], const vs_twist_t *tw, double granularity_s) { return VS_E_ARG; }
int vs_skill_error(double e[VS_MAX_ROWS], double *J_opt, int *rows_opt, vs_skill_kind_t kind,
                   const vs_rig_t *rig, const vs_geometry_t *geo, int xcam) { return VS_E_ARG; }
int vs_observe(vs_obs_t *obs, const vs_rig_t *rig, const vs_geometry_t *geo) { return VS_E_ARG; }
}
