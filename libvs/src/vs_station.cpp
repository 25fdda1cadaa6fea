#include "vs.h"
#pragma GCC diagnostic ignored "-Wunused-parameter"
extern "C" {
int vs_station_solve(vs_station_t out[VS_STATION_MAX], int *n, const double P[3],
                     const double S[3], const double T[3], const double Ld[3],
                     const double Lv[3], const double Md[3], const double Mv[3]) { return VS_E_ARG; }
int vs_station_apply(double Xo[3], double Vo_opt[3], const vs_station_t *st, const double Ld[3],
                     const double X[3], const double V_opt[3]) { return VS_E_ARG; }
}
