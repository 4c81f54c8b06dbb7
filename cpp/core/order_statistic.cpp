#include "core/order_statistic.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <limits>

namespace fluidbed {

namespace {

// Doubles mapped onto unsigned integers of the same order (NaN excluded), so that a bisection
// ends in at most 64 rounds whatever the values' magnitudes.
std::uint64_t ordered_key(double v) {
  std::uint64_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  return bits >> 63 ? ~bits : bits | (std::uint64_t(1) << 63);
}

double from_key(std::uint64_t key) {
  const std::uint64_t bits = key >> 63 ? key & ~(std::uint64_t(1) << 63) : ~key;
  double v;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

}  // namespace

double kth_smallest(std::vector<double>& values, double k, const GridBlock& block) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (!block.several()) {
    if (values.empty()) return nan;
    const auto at = static_cast<std::ptrdiff_t>(k) - 1;
    std::nth_element(values.begin(), values.begin() + at, values.end());
    return values[static_cast<std::size_t>(at)];
  }
  const double inf = std::numeric_limits<double>::infinity();
  double lowest = inf, highest = -inf;
  for (double v : values) {
    lowest = std::min(lowest, v);
    highest = std::max(highest, v);
  }
  lowest = -block.max_all(-lowest);
  highest = block.max_all(highest);
  if (!(lowest <= highest)) return nan;
  std::vector<std::uint64_t> keys(values.size());
  std::transform(values.begin(), values.end(), keys.begin(), ordered_key);
  // Invariant: count(<= lo) < k <= count(<= hi), in key order; the keys in (lo, hi] stay in
  // play and `below` counts those at or below lo. The answer is hi once hi = lo + 1.
  std::uint64_t lo = ordered_key(lowest) - 1, hi = ordered_key(highest);
  double below = 0.0;
  while (hi - lo > 1) {
    const std::uint64_t mid = lo + (hi - lo) / 2;
    index_t local = 0;
    for (std::uint64_t key : keys) local += key <= mid ? 1 : 0;
    const double at_most = below + block.sum_all(static_cast<double>(local));
    if (at_most >= k) {
      hi = mid;
      keys.erase(std::remove_if(keys.begin(), keys.end(), [=](std::uint64_t key) { return key > mid; }), keys.end());
    } else {
      lo = mid;
      below = at_most;
      keys.erase(std::remove_if(keys.begin(), keys.end(), [=](std::uint64_t key) { return key <= mid; }), keys.end());
    }
  }
  return from_key(hi);
}

}  // namespace fluidbed
