// The box as a kernel sees it: plain numbers, with inverse lengths zero along walled
// directions so that one minimum-image expression serves both kinds of boundary.
#pragma once
#include "core/box.hpp"
#include "core/parallel.hpp"

namespace fluidbed {

struct BoxView {
  double lo[3];
  double hi[3];
  double length[3];
  double inverse_periodic_length[3];  // 1/L if periodic, else 0
  bool wall[3];                       // walls at lo and hi along d

  static BoxView from(const Box& b) {
    BoxView v{};
    for (int d = 0; d < 3; ++d) {
      v.lo[d] = b.lo[d];
      v.hi[d] = b.hi(d);
      v.length[d] = b.length[d];
      v.inverse_periodic_length[d] = b.periodic[d] ? 1.0 / b.length[d] : 0.0;
      v.wall[d] = !b.periodic[d];
    }
    return v;
  }

  FLUIDBED_INLINE double separation(int d, double xa, double xb) const {
    return minimum_image(xa - xb, length[d], inverse_periodic_length[d]);
  }
};

}  // namespace fluidbed
