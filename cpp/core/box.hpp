// Geometry of the computational box, shared by the gas grid and the particles.
// Axis convention (the paper's): direction 0 (x) is vertical and streamwise, gravity points
// towards -x; directions 1 (y) and 2 (z) are lateral. In 2-D, z is one particle layer thick.
#pragma once
#include <array>
#include <cmath>

namespace fluidbed {

struct Box {
  std::array<double, 3> lo{0.0, 0.0, 0.0};      // lower corner [m]
  std::array<double, 3> length{1.0, 1.0, 1.0};  // edge lengths [m]
  std::array<bool, 3> periodic{false, true, true};

  double hi(int d) const { return lo[d] + length[d]; }
};

// Minimum-image displacement along one direction: inv_length = 0 switches wrapping off, so
// the same branch-free expression serves periodic and walled directions.
inline double minimum_image(double dx, double length, double inv_length) {
  return dx - length * std::nearbyint(dx * inv_length);
}

// Bring a coordinate back into [lo, lo + length) along a periodic direction.
inline double wrap_periodic(double x, double lo, double length) {
  double s = x - lo;
  s -= length * std::floor(s / length);
  if (s >= length) s -= length;  // guards the round-off case s == length
  return lo + s;
}

}  // namespace fluidbed
