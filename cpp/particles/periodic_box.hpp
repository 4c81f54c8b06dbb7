// The box as a kernel sees it: plain numbers, with inverse lengths zero along walled
// directions so that one minimum-image expression serves both kinds of boundary.
#pragma once
#include <cstdint>

#include "core/box.hpp"
#include "core/parallel.hpp"

namespace fluidbed {

// A periodic image as one byte: image k (k_d in {-1, 0, 1}) has code 9 (k_x + 1) + 3 (k_y + 1)
// + (k_z + 1); the partner's image lies at x_j + k L, so the separation is x_i - x_j - k L.
inline constexpr std::uint8_t same_image = 13;

struct BoxView {
  double lo[3];
  double hi[3];
  double length[3];
  double inverse_periodic_length[3];  // 1/L if periodic, else 0
  bool wall[3];                       // walls at lo and hi along d
  double image_shift[27][3];          // k L of each image code

  static BoxView from(const Box& b) {
    BoxView v{};
    for (int d = 0; d < 3; ++d) {
      v.lo[d] = b.lo[d];
      v.hi[d] = b.hi(d);
      v.length[d] = b.length[d];
      v.inverse_periodic_length[d] = b.periodic[d] ? 1.0 / b.length[d] : 0.0;
      v.wall[d] = !b.periodic[d];
    }
    for (int code = 0; code < 27; ++code) {
      const int k[3] = {code / 9 - 1, (code / 3) % 3 - 1, code % 3 - 1};
      for (int d = 0; d < 3; ++d) v.image_shift[code][d] = k[d] * v.length[d];
    }
    return v;
  }

  FLUIDBED_INLINE double separation(int d, double xa, double xb) const {
    return minimum_image(xa - xb, length[d], inverse_periodic_length[d]);
  }
  // The image code of the minimum image of b seen from a.
  FLUIDBED_INLINE std::uint8_t image_of(const double a[3], const double b[3]) const {
    int code = 0;
    for (int d = 0; d < 3; ++d) code = 3 * code + static_cast<int>(std::nearbyint((a[d] - b[d]) * inverse_periodic_length[d])) + 1;
    return static_cast<std::uint8_t>(code);
  }
};

}  // namespace fluidbed
