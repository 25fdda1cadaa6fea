// The adaptive proportional gain: a schedule of the error norm (the form of ViSP's
// vpAdaptiveGain), and the gain a skill's regulator uses for a given error.
#include "vs_internal.hpp"

namespace vs {

double k1_scheduled(const vs_skill_params_t &p, double e_norm) {
  if (!(p.k1_slope > 0)) return p.k1;
  return vs_gain_adaptive(p.k1, p.k1_inf, p.k1_slope, e_norm);
}

bool gain_params_ok(const vs_skill_params_t &p) {
  if (!std::isfinite(p.k1_slope) || p.k1_slope < 0) return false;
  if (p.k1_slope == 0) return std::isfinite(p.k1_inf) && p.k1_inf >= 0;
  return std::isfinite(p.k1_inf) && p.k1_inf > 0;
}

}  // namespace vs

extern "C" double vs_gain_adaptive(double l0, double linf, double slope, double x) {
  if (!std::isfinite(l0) || !std::isfinite(linf) || !std::isfinite(slope) || !(l0 > 0) ||
      !(linf > 0) || !(slope >= 0) || !(x >= 0))
    return std::isfinite(l0) ? l0 : 0.0;
  const double d = l0 - linf;
  if (d == 0 || slope == 0) return l0;
  if (!std::isfinite(x)) return linf;
  // exp of a non-positive argument: in (0, 1], so lambda stays between linf and l0
  return d * std::exp(-slope * x / std::fabs(d)) + linf;
}
