// Drag laws (paper §2.3): the force on one particle, f_drag = beta (u_f - u_p), written through
// the dimensionless coefficient F(eps_f, Re_p) of Eq. 11:
//   f_drag / m_p = 18 mu eps_f / (rho_p d^2) (u_f - u_p) F   =>   beta = 3 pi mu d eps_f F.
// F = 1 is Stokes drag on an isolated sphere. Each law is a small evaluator with one formula.
#pragma once
#include <cmath>

#include "core/parallel.hpp"

namespace fluidbed {

enum class DragLaw { beetstra, wen_yu, gidaspow };
// Re_p of Eq. 13 uses the interstitial slip |u_f - u_p| (the paper); most Beetstra
// implementations use the superficial slip eps_f |u_f - u_p|.
enum class SlipReynolds { interstitial, superficial };

// Beetstra, van der Hoef & Kuipers (2007), Eq. 12. The inertial term tends to zero like
// Re^0.657 as Re -> 0, so it is skipped below Re = 1e-12 (where 0 * inf would appear).
FLUIDBED_INLINE double beetstra_coefficient(double eps, double re) {
  const double phi = max_of(0.0, 1.0 - eps);  // interpolation can give eps a rounding above 1
  const double viscous = 10.0 * phi / (eps * eps) + eps * eps * (1.0 + 1.5 * std::sqrt(phi));
  if (re < 1e-12) return viscous;
  const double log_re = std::log(re);  // one log and two exp instead of three pow
  const double numerator = 1.0 / eps + 3.0 * eps * phi + 8.4 * std::exp(-0.343 * log_re);
  const double denominator = 1.0 + std::exp(3.0 * phi * M_LN10 + (-0.5 - 2.0 * phi) * log_re);
  return viscous + 0.413 * re / (24.0 * eps * eps) * numerator / denominator;
}

// Wen & Yu (1966): C_d(Re_s) eps^-3.65 with Re_s = eps Re and Schiller-Naumann C_d, which gives
// F = (1 + 0.15 Re_s^0.687) eps^-3.65 (F -> 1 for an isolated sphere at low Re).
FLUIDBED_INLINE double wen_yu_coefficient(double eps, double re) {
  const double re_s = eps * re;
  const double cd_ratio = re_s < 1000.0 ? 1.0 + 0.15 * std::pow(re_s, 0.687) : 0.44 * re_s / 24.0;
  return cd_ratio * std::pow(eps, -3.65);
}

// Gidaspow (1994): Ergun for eps < 0.8, Wen-Yu above.
FLUIDBED_INLINE double gidaspow_coefficient(double eps, double re) {
  if (eps >= 0.8) return wen_yu_coefficient(eps, re);
  const double phi = max_of(0.0, 1.0 - eps);
  // beta_Ergun = 150 phi^2 mu / (eps d^2) + 1.75 phi rho |w| / d per unit volume; per particle
  // divide by n = phi / V_p and by 3 pi mu d eps: F = (150 phi + 1.75 eps Re) / (18 eps^2).
  return (150.0 * phi + 1.75 * eps * re) / (18.0 * eps * eps);
}

// Polydisperse Beetstra (Beetstra, van der Hoef & Kuipers 2007, from the low-Re bidisperse fit of
// van der Hoef, Beetstra & Kuipers 2005): particle i of diameter d_i in a mixture of local Sauter mean
// diameter <d> = sum d^3 / sum d^2 feels F_i = F(eps, Re_<d>) c(y_i) with y_i = d_i / <d>. Their
// correction eps y + phi y^2 + 0.064 eps y^3 is written on the Stokes drag of <d>; on the particle's
// own Stokes drag 3 pi mu d_i (the beta of Eq. 11) it is divided by y. In the dilute limit that
// leaves (1 + 0.064 y^2) / 1.064 of the sphere's own Stokes drag (0.955 at y = 1/2, 1.18 at y = 2):
// the fit is for dense mixtures. The fit's own value for one size, 1 + 0.064 eps, is divided out,
// so that a bed of one size keeps the paper's Eq. 12 exactly.
FLUIDBED_INLINE double polydisperse_correction(double eps, double y) {
  const double phi = max_of(0.0, 1.0 - eps);
  return (eps + phi * y + 0.064 * eps * y * y) / (1.0 + 0.064 * eps);
}

struct DragModel {
  DragLaw law = DragLaw::beetstra;
  SlipReynolds reynolds = SlipReynolds::interstitial;
  double gas_density = 1.0;
  double gas_viscosity = 1.0;

  FLUIDBED_INLINE double coefficient(double eps, double re) const {
    switch (law) {
      case DragLaw::wen_yu: return wen_yu_coefficient(eps, re);
      case DragLaw::gidaspow: return gidaspow_coefficient(eps, re);
      default: return beetstra_coefficient(eps, re);
    }
  }

  // beta [kg/s] of f_drag = beta (u_f - u_p) for a particle of diameter d at gas fraction eps
  // and interstitial slip speed |u_f - u_p| (Eqs. 11-13).
  FLUIDBED_INLINE double beta(double diameter, double eps, double slip_speed) const {
    const double slip = reynolds == SlipReynolds::superficial ? eps * slip_speed : slip_speed;
    const double re = gas_density * diameter * slip / gas_viscosity;
    return 3.0 * M_PI * gas_viscosity * diameter * eps * coefficient(eps, re);
  }

  // The same in a mixture of local Sauter mean diameter mean_diameter: Beetstra's polydisperse
  // form, Re at the mean diameter; the other laws keep the particle's own diameter (as published).
  FLUIDBED_INLINE double beta(double diameter, double eps, double slip_speed, double mean_diameter) const {
    if (law != DragLaw::beetstra) return beta(diameter, eps, slip_speed);
    const double slip = reynolds == SlipReynolds::superficial ? eps * slip_speed : slip_speed;
    const double re = gas_density * mean_diameter * slip / gas_viscosity;
    const double correction = polydisperse_correction(eps, diameter / mean_diameter);
    return 3.0 * M_PI * gas_viscosity * diameter * eps * coefficient(eps, re) * correction;
  }
};

}  // namespace fluidbed
