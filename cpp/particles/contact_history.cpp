#include "particles/contact_history.hpp"

#include <algorithm>
#include <iterator>

namespace fluidbed {

namespace {

bool key_less(const PairSpring& a, const PairSpring& b) {
  return a.low_id != b.low_id ? a.low_id < b.low_id : a.high_id < b.high_id;
}

// The springs of entry m (row id a, partner id b) as seen from the lower id.
PairSpring keyed(std::int64_t a, std::int64_t b, const double* xi, const double* roll) {
  const double sign = a < b ? 1.0 : -1.0;
  PairSpring out{std::min(a, b), std::max(a, b), {sign * xi[0], sign * xi[1], sign * xi[2]}, {0.0, 0.0, 0.0}};
  if (roll != nullptr)
    for (int d = 0; d < 3; ++d) out.roll[d] = sign * roll[d];
  return out;
}

bool stretched(const double* v) { return v != nullptr && (v[0] != 0.0 || v[1] != 0.0 || v[2] != 0.0); }

}  // namespace

std::vector<PairSpring> ContactHistory::springs(const std::int64_t* id, index_t count) const {
  std::vector<PairSpring> out;
  if (row_start.size() != static_cast<std::size_t>(count) + 1) return out;
  for (index_t i = 0; i < count; ++i)
    for (std::int32_t m = row_start[i]; m < row_start[i + 1]; ++m) {
      const double* xi = &shear[3 * static_cast<std::size_t>(m)];
      const double* turned = roll.empty() ? nullptr : &roll[3 * static_cast<std::size_t>(m)];
      if (!touching[m] || !(stretched(xi) || stretched(turned))) continue;
      out.push_back(keyed(id[i], id[partner[m]], xi, turned));
    }
  std::sort(out.begin(), out.end(), key_less);
  return out;
}

void ContactHistory::remember(const std::int64_t* id, index_t count) {
  if (loaded_) return;
  remembered_ = springs(id, count);
}

void ContactHistory::load(std::vector<PairSpring> loaded) {
  std::sort(loaded.begin(), loaded.end(), key_less);
  remembered_ = std::move(loaded);
  loaded_ = true;
}

void ContactHistory::merge(const std::vector<PairSpring>& arrived) {
  if (arrived.empty()) return;
  std::vector<PairSpring> sorted = arrived;
  std::sort(sorted.begin(), sorted.end(), key_less);
  const auto same = [](const PairSpring& a, const PairSpring& b) { return !key_less(a, b) && !key_less(b, a); };
  sorted.erase(std::unique(sorted.begin(), sorted.end(), same), sorted.end());
  std::vector<PairSpring> merged;
  merged.reserve(remembered_.size() + sorted.size());
  // the union; a pair on both sides keeps this rank's (the same bits: both evaluated it alike)
  std::set_union(remembered_.begin(), remembered_.end(), sorted.begin(), sorted.end(), std::back_inserter(merged),
                 key_less);
  remembered_ = std::move(merged);
}

void ContactHistory::adopt(const NeighborList& list, const std::int64_t* id, index_t count, bool rolling) {
  row_start = list.row_start;
  std::vector<std::uint8_t> image;  // the list keeps its own
  list.gather_entries(partner, image);
  const std::size_t entries = partner.size();
  shear.assign(3 * entries, 0.0);
  if (stages) shear_stage.assign(3 * entries, 0.0);
  if (rolling) roll.assign(3 * entries, 0.0);
  if (rolling && stages) roll_stage.assign(3 * entries, 0.0);
  touching.assign(entries, 0);
  if (!remembered_.empty()) {
    const PairSpring* first = remembered_.data();
    const PairSpring* last = first + remembered_.size();
    const std::int32_t* rows = row_start.data();
    const std::int32_t* partners = partner.data();
    double* xi = shear.data();
    double* turned = rolling ? roll.data() : nullptr;
    std::uint8_t* in_contact = touching.data();
    for_each(count, [=](index_t i) {
      for (std::int32_t m = rows[i]; m < rows[i + 1]; ++m) {
        const std::int64_t a = id[i], b = id[partners[m]];
        const PairSpring key{std::min(a, b), std::max(a, b), {}};
        const PairSpring* found = std::lower_bound(first, last, key, key_less);
        if (found == last || found->low_id != key.low_id || found->high_id != key.high_id) continue;
        const double sign = a < b ? 1.0 : -1.0;
        for (int d = 0; d < 3; ++d) xi[3 * m + d] = sign * found->xi[d];
        if (turned != nullptr)
          for (int d = 0; d < 3; ++d) turned[3 * m + d] = sign * found->roll[d];
        in_contact[m] = 1;
      }
    });
  }
  std::vector<PairSpring>().swap(remembered_);  // its memory too: it is needed again only at the next build
  loaded_ = false;
}

std::size_t ContactHistory::memory_bytes() const {
  return (row_start.capacity() + partner.capacity()) * sizeof(std::int32_t) +
         touching.capacity() +
         (shear.capacity() + shear_stage.capacity() + roll.capacity() + roll_stage.capacity()) * sizeof(double) +
         remembered_.capacity() * sizeof(PairSpring);
}

}  // namespace fluidbed
