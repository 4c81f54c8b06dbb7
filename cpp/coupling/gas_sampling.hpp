// Gas -> particle: second-order (trilinear) interpolation of the gas fields to the particle
// centres (§3.2): interstitial velocity and div(tau) from their faces, eps_f from the cells.
#pragma once
#include "gas/gas_solver.hpp"
#include "particles/particle_store.hpp"

namespace fluidbed {

// Fills particles.fluid (velocity, volume_fraction, stress_force = V_p div(tau)); the gas's
// stress divergence must be current (GasSolver::compute_stress_divergence).
void sample_gas(const GasSolver& gas, ParticleStore& particles);

}  // namespace fluidbed
