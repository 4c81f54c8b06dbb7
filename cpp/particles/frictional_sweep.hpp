// The frictional contacts of every particle from the half neighbour list in one sweep, with
// Newton's third law for forces and torques, in the fixed order of the frictionless sweep
// (contact_sweep.hpp): cross entries first, then every block's rows ascending, so that a
// particle's sum is complete when its row is reached and the integrator's update of it runs in
// the same pass. Each pair is evaluated once (frictional_contacts.hpp), its springs advanced in
// its list entry.
//
// The sums on particle i, in this order: the contributions of rows j < i (ascending), then its
// own row's partners (ascending), then its walls; the same for any number of threads or blocks.
#pragma once
#include <omp.h>

#include <vector>

#include "core/reduce.hpp"
#include "particles/frictional_contacts.hpp"
#include "particles/neighbor_list.hpp"

namespace fluidbed {

// Numbers a contact hands its partner: force (3), n x F_t l / r (3), rolling torque (3).
FLUIDBED_INLINE int frictional_width(const FrictionalLaws& laws) { return laws.rolls ? 9 : 6; }

// finish(i, f[3], torque[3], acc) receives particle i's complete contact force and torque.
// `accumulate` (frictional_width * stride) holds the partner sums: zero on entry, zero again on
// return. Acc is a reduction record with `overlap` and merge(); returns the merged partials.
template <class Acc, class Finish>
Acc sweep_frictional(const RotatingView& p, const NeighborList& list, ContactHistory& history, const FrictionalLaws& laws,
                     const BoxView& box, const ShearPass& pass, const SpringSet& shear, const SpringSet& roll,
                     double* accumulate, std::vector<double>& cross_value, Finish&& finish) {
  const index_t s = p.stride;
  const int width = frictional_width(laws);
  const int blocks = list.blocks;
  cross_value.resize(static_cast<std::size_t>(width) * list.cross_entries());
  double* cv = cross_value.data();
  std::uint8_t* touching = history.touching.data();
  const std::int32_t* rows = list.row_start.data();
  Acc* const partial = kept_block_records<Acc>(blocks);
#pragma omp parallel num_threads(list.threads) if (list.threads > 1)
  {
    const int team = omp_get_num_threads();
    // Cross entries first: pairs whose partner is swept by a later block.
    for (int b = omp_get_thread_num(); b < blocks; b += team) {
      Acc acc{};
      const std::uint8_t* image = list.block_image[b].data();
      const std::int32_t base = list.block_entry_start(b);
      for (std::int32_t k = list.cross_start[b]; k < list.cross_start[b + 1]; ++k) {
        const std::int32_t m = list.cross_entry[k];
        evaluate_entry(p, list.cross_row[k], list.cross_partner[k], image[m - base], m, touching, laws, box, pass, shear,
                       roll, cv + static_cast<index_t>(width) * k, acc.overlap);
      }
      partial[b] = acc;
    }
#pragma omp barrier
    for (int b = omp_get_thread_num(); b < blocks; b += team) {
      Acc acc = partial[b];
      const std::int32_t first = list.block_start[b], end = list.block_start[b + 1];
      // a partner's share of a contact: minus the force, the same n x F_t, minus the rolling torque
      auto hand_to_partner = [&](std::int32_t j, const double* c) {
        for (int d = 0; d < 3; ++d) {
          accumulate[d * s + j] -= c[d];
          accumulate[(3 + d) * s + j] += c[3 + d];
        }
        if (width == 9)
          for (int d = 0; d < 3; ++d) accumulate[(6 + d) * s + j] -= c[6 + d];
      };
      for (std::int32_t q = list.incoming_start[b]; q < list.incoming_start[b + 1]; ++q) {
        const std::int32_t k = list.incoming[q];
        if (touching[list.cross_entry[k]]) hand_to_partner(list.cross_partner[k], cv + static_cast<index_t>(width) * k);
      }
      std::int32_t next_cross = list.cross_start[b];
      const std::int32_t* partner = list.block_partner[b].data();
      const std::uint8_t* image = list.block_image[b].data();
      const std::int32_t base = list.block_entry_start(b);
      for (std::int32_t i = first; i < end; ++i) {
        double f[3], w[3], rolling[3] = {0.0, 0.0, 0.0};
        for (int d = 0; d < 3; ++d) {
          f[d] = accumulate[d * s + i];
          w[d] = accumulate[(3 + d) * s + i];
          accumulate[d * s + i] = accumulate[(3 + d) * s + i] = 0.0;
        }
        if (width == 9)
          for (int d = 0; d < 3; ++d) {
            rolling[d] = accumulate[(6 + d) * s + i];
            accumulate[(6 + d) * s + i] = 0.0;
          }
        auto add = [&](const double* c) {
          for (int d = 0; d < 3; ++d) {
            f[d] += c[d];
            w[d] += c[3 + d];
          }
          if (width == 9)
            for (int d = 0; d < 3; ++d) rolling[d] += c[6 + d];
        };
        for (std::int32_t m = rows[i]; m < rows[i + 1]; ++m) {
          const std::int32_t j = partner[m - base];
          if (j >= end) {  // a cross entry (the row's last partners): already evaluated
            if (touching[m]) add(cv + static_cast<index_t>(width) * next_cross);
            ++next_cross;
            continue;
          }
          double c[9];
          if (!evaluate_entry(p, i, j, image[m - base], m, touching, laws, box, pass, shear, roll, c, acc.overlap)) continue;
          add(c);
          hand_to_partner(j, c);
        }
        double torque[3];
        for (int d = 0; d < 3; ++d) torque[d] = rolling[d] - p.radius[i] * w[d];  // both partners: -r (n x F_t) l / r
        add_frictional_walls(p, i, laws, box, pass, shear, roll, f, torque, acc.overlap);
        finish(static_cast<index_t>(i), f, torque, acc);
      }
      partial[b] = acc;
    }
  }
  Acc total{};
  for (int b = 0; b < blocks; ++b) total.merge(partial[b]);
  return total;
}

}  // namespace fluidbed
