// Gas -> particle: second-order (trilinear) interpolation of the gas fields to the particle
// centres (§3.2): interstitial velocity and div(tau) from their faces, eps_f from the cells.
#pragma once
#include "gas/gas_solver.hpp"
#include "particles/particle_store.hpp"

namespace fluidbed {

// Fills particles.fluid (velocity, volume_fraction, stress_force = V_p div(tau)); the gas's
// stress divergence must be current (GasSolver::compute_stress_divergence).
void sample_gas(const GasSolver& gas, ParticleStore& particles);

// A polydisperse bed: the local Sauter mean diameter <d> = sum d^3 / sum d^2 at each particle,
// from the mollified solid volume and surface moment pi d^2 / 6 (cell fields in the gas's
// layout, ghosts filled), each interpolated like eps_f; where no surface is found, the
// particle's own diameter (a bed of one size).
void sample_mean_diameter(const GasSolver& gas, const Field& solid_volume, const Field& solid_surface,
                          ParticleStore& particles);

}  // namespace fluidbed
