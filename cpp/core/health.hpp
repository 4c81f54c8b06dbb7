// The run's health, judged at every step from reductions the step takes anyway (no extra pass
// over the particles or the cells): a run that goes wrong stops at the step it went wrong, and
// the caller names the particle or cell from the state it stopped in.
#pragma once
#include <cstdint>

namespace fluidbed {

enum class HealthIssue : std::uint8_t {
  none,
  particle_not_finite,  // a position or velocity is NaN or infinite (their energy sum is not finite)
  overlap,              // a contact's compression (or a wall's) beyond the allowed fraction of d_p
  gas_not_finite,       // the gas velocity, volume fraction or pressure equation is not finite
};

// The first failure since the solver was built; later steps do not overwrite it.
struct Health {
  HealthIssue issue = HealthIssue::none;
  std::int64_t step = 0;  // the step at whose end the failure was seen
  double value = 0.0;     // the offending reduction (kinetic energy, overlap ratio, residual norm)

  bool ok() const { return issue == HealthIssue::none; }
  void fail(HealthIssue what, std::int64_t at_step, double found) {
    if (!ok()) return;
    issue = what;
    step = at_step;
    value = found;
  }
};

inline const char* health_issue_name(HealthIssue issue) {
  switch (issue) {
    case HealthIssue::particle_not_finite: return "particle_not_finite";
    case HealthIssue::overlap: return "overlap";
    case HealthIssue::gas_not_finite: return "gas_not_finite";
    default: return "none";
  }
}

}  // namespace fluidbed
