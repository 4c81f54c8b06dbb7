// The collision force of every particle from the half neighbour list, with Newton's third
// law, in a fixed summation order (neighbor_list.hpp): each pair is evaluated once, and
// particle i's force is complete when its row is reached, so the integrator's update of i runs
// in the same pass (fused kernels, one read of the particle data per stage).
//
// Order of the sum on i: partners in ascending index. Contributions from rows j < i arrive
// first (row j adds -c to i when it is swept, rows ascending; those of earlier blocks come from
// the cross entries, evaluated before the sweep), then i's own row adds its partners j > i.
// This is the order of a full list with sorted rows, for any number of blocks.
//
// A GPU build would use the same pair_force over a full list instead (one thread per row).
#pragma once
#include <vector>

#include "core/parallel.hpp"
#include "core/reduce.hpp"
#include "particles/contact_force.hpp"
#include "particles/neighbor_list.hpp"

namespace fluidbed {

// The complete collision forces (pairs, then walls) of up to sweep_batch consecutive
// particles, handed to the integrator together so that its per-particle update can run as one
// vector loop over them (for_batch) instead of one particle at a time.
inline constexpr int sweep_batch = 8;
struct ForceBatch {
  double f[3][sweep_batch];  // component d of the force on particle first + k: f[d][k]
  // Writes the batch's forces into force (component-major, stride s).
  FLUIDBED_INLINE void store(double* force, index_t s, index_t first, int n) const {
    for (int d = 0; d < 3; ++d)
      for (int k = 0; k < n; ++k) force[d * s + first + k] = f[d][k];
  }
};

// finish(first, n, forces, acc) receives the complete collision forces on particles first to
// first + n - 1, once all of their rows were swept. `accumulate` (3 * stride) holds the partial
// sums: it must be zero on entry unless clear_first, each entry is zeroed again once its
// particle's row is reached, and finish may then write it (the step kernels store the final
// force there). Nothing later in the sweep reads a finished particle: rows only look ahead.
// Acc is a reduction record with merge(); returns the merged partials.
template <class Acc, bool Mono, class Finish>
Acc sweep_contacts_as(const PairView& given_p, const NeighborList& list, const SpringDashpot& given_law,
                      const BoxView& given_box, double* accumulate, std::vector<double>& cross_value, bool clear_first,
                      Finish&& finish) {
  const index_t s = given_p.stride;
  const int blocks = list.blocks;
  cross_value.resize(3 * list.cross_entries());
  double* cv = cross_value.data();
  const std::int32_t* rows = list.row_start.data();
  Acc* const partial = kept_block_records<Acc>(blocks);
  // Each block works on its own copies of the views and pointers (captured by value), which
  // the compiler then keeps in registers; through references it would reload them.
  // Cross entries first: pairs whose partner is swept by a later block.
  // Each block reduces into a local record (the shared array would put two threads' records
  // in one cache line) and stores it once.
  auto cross_entries = [&list, p = given_p, law = given_law, box = given_box, cv, partial](int b) FLUIDBED_LAMBDA_INLINE {
    Acc acc{};
    const std::uint8_t* image = list.block_image[b].data();
    const std::int32_t base = list.block_entry_start(b);
    for (std::int32_t k = list.cross_start[b]; k < list.cross_start[b + 1]; ++k) {
      const ContactBody a = ContactBody::load<Mono>(p, list.cross_row[k]);
      double c[3] = {0.0, 0.0, 0.0};
      pair_force<Mono>(a, list.cross_partner[k], image[list.cross_entry[k] - base], p, law, box, c, acc.overlap);
      for (int d = 0; d < 3; ++d) cv[3 * k + d] = c[d];
    }
    partial[b] = acc;
  };
  auto rows_of = [&list, &finish, p = given_p, law = given_law, box = given_box, s, cv, rows, partial, accumulate,
                  clear_first](int b) FLUIDBED_LAMBDA_INLINE {
    Acc acc = partial[b];
    const std::int32_t first = list.block_start[b], end = list.block_start[b + 1];
    if (clear_first)
      for (int d = 0; d < 3; ++d)
        for (std::int32_t i = first; i < end; ++i) accumulate[d * s + i] = 0.0;
    for (std::int32_t q = list.incoming_start[b]; q < list.incoming_start[b + 1]; ++q) {
      const std::int32_t k = list.incoming[q];
      const std::int32_t j = list.cross_partner[k];
      for (int d = 0; d < 3; ++d) accumulate[d * s + j] -= cv[3 * k + d];
    }
    std::int32_t next_cross = list.cross_start[b];
    // This block's entries; m counts from the block's first entry.
    const std::int32_t* partner = list.block_partner[b].data();
    const std::uint8_t* image = list.block_image[b].data();
    const std::int32_t base = list.block_entry_start(b);
    ForceBatch forces;
    for (std::int32_t i = first; i < end; ++i) {
      const ContactBody a = ContactBody::load<Mono>(p, i);
      double f[3];
      for (int d = 0; d < 3; ++d) {
        f[d] = accumulate[d * s + i];
        accumulate[d * s + i] = 0.0;
      }
      for (std::int32_t m = rows[i] - base; m < rows[i + 1] - base; ++m) {
        const std::int32_t j = partner[m];
        if (j >= end) {  // a cross entry (the row's last partners): already evaluated
          for (int d = 0; d < 3; ++d) f[d] += cv[3 * next_cross + d];
          ++next_cross;
          continue;
        }
        double c[3];
        if (!pair_force<Mono>(a, j, image[m], p, law, box, c, acc.overlap)) continue;
        for (int d = 0; d < 3; ++d) {
          f[d] += c[d];
          accumulate[d * s + j] -= c[d];
        }
      }
      add_wall_force<Mono>(a, law, box, f, acc.overlap);
      const int lane = static_cast<int>((i - first) % sweep_batch);
      for (int d = 0; d < 3; ++d) forces.f[d][lane] = f[d];
      if (lane == sweep_batch - 1 || i + 1 == end) finish(static_cast<index_t>(i - lane), lane + 1, forces, acc);
    }
    partial[b] = acc;
  };
  for_each_block_twice(blocks, list.threads, cross_entries, rows_of);
  Acc total{};
  for (int b = 0; b < blocks; ++b) total.merge(partial[b]);
  if constexpr (Mono) total.overlap /= 2.0 * given_p.common_radius;  // pair_force: the compression alone
  return total;
}

// The sweep, built for one radius and mass (p.monodisperse()) or for any.
template <class Acc, class Finish>
Acc sweep_contacts(const PairView& p, const NeighborList& list, const SpringDashpot& law, const BoxView& box,
                   double* accumulate, std::vector<double>& cross_value, bool clear_first, Finish&& finish) {
  if (p.monodisperse() && law.uniform_mass)
    return sweep_contacts_as<Acc, true>(p, list, law, box, accumulate, cross_value, clear_first, finish);
  return sweep_contacts_as<Acc, false>(p, list, law, box, accumulate, cross_value, clear_first, finish);
}

}  // namespace fluidbed
