// The frictional contacts of every particle from the half neighbour list in one sweep, with
// Newton's third law for forces and torques, in the fixed order of the frictionless sweep
// (contact_sweep.hpp): cross entries first, then every block's rows ascending, so that a
// particle's sum is complete when its row is reached and the integrator's update of it runs in
// the same pass. Each pair is evaluated once (frictional_contacts.hpp), its springs advanced in
// its list entry; a row's partners are tested first and the touching ones then evaluated
// together (FoundContacts).
//
// The sums on particle i, in this order: the contributions of rows j < i (ascending), then its
// own row's partners (ascending), then its walls; the same for any number of threads or blocks.
#pragma once
#include <type_traits>
#include <vector>

#include "core/parallel.hpp"
#include "core/reduce.hpp"
#include "particles/contact_sweep.hpp"
#include "particles/frictional_contacts.hpp"
#include "particles/neighbor_list.hpp"

namespace fluidbed {

// Numbers a contact hands its partner: force (3), n x F_t l / r (3), rolling torque (3).
FLUIDBED_INLINE int frictional_width(const FrictionalLaws& laws) { return laws.rolls ? 9 : 6; }

// The complete contact forces and torques of up to sweep_batch consecutive particles
// (contact_sweep.hpp's ForceBatch with the torques), handed to the integrator together so that
// its update runs as one vector loop over them.
struct TorqueBatch {
  double f[3][sweep_batch], torque[3][sweep_batch];  // component d on particle first + k: [d][k]
};

// The sweep's partner sums: frictional_width numbers per particle (particle j's at
// frictional_width * j, one cache line) and a byte per particle saying whether a partner handed
// it any. A particle that received nothing reads and writes none of its line, which then stays
// clean: in a bed's dilute parts, most particles (zero between sweeps, both).
struct PartnerSums {
  double* sum;
  std::uint8_t* received;
};

// finish(first, n, batch, acc) receives the complete contact forces and torques of particles
// first to first + n - 1, once all of their rows were swept (nothing later reads them).
// `partners` holds the partner sums: zero on entry, zero again on return. Acc is a reduction
// record with `overlap` and merge(); returns the merged partials.
template <class Acc, bool Mono, bool Rolls, class Finish>
Acc sweep_frictional_as(const RotatingView& view, const NeighborList& list, ContactHistory& history,
                        const FrictionalLaws& given_laws, const BoxView& given_box, const ShearPass& given_pass,
                        const SpringSet& given_shear, const SpringSet& given_roll, PartnerSums partners,
                        std::vector<double>& cross_value, Finish&& finish) {
  const index_t s = view.stride;
  constexpr int width = Rolls ? 9 : 6;  // frictional_width(laws)
  const int blocks = list.blocks;
  cross_value.resize(static_cast<std::size_t>(width) * list.cross_entries());
  double* cv = cross_value.data();
  std::uint8_t* touching = history.touching.data();
  const std::int32_t* rows = list.row_start.data();
  Acc* const partial = kept_block_records<Acc>(blocks);
  // Each block's own copies of the views and pointers (captured by value, then copied out): no
  // store of the sweep (a byte may alias anything) can then change them, so the compiler keeps
  // them in registers instead of reloading them per pair.
  struct Copies {
    RotatingView p;
    FrictionalLaws laws;
    BoxView box;
    ShearPass pass;
    SpringSet shear, roll;
  };
  const Copies given{view, given_laws, given_box, given_pass, given_shear, given_roll};
  // Cross entries first: pairs whose partner is swept by a later block.
  auto cross_entries = [&list, given, cv_ = cv, touching_ = touching, partial_ = partial](int b) FLUIDBED_LAMBDA_INLINE {
    double* const cv = cv_;
    std::uint8_t* const touching = touching_;
    Acc* const partial = partial_;
    const RotatingView p = given.p;
    const FrictionalLaws laws = given.laws;
    const BoxView box = given.box;
    const ShearPass pass = given.pass;
    const SpringSet shear = given.shear, roll = given.roll;
    Acc acc{};
    const std::uint8_t* image = list.block_image[b].data();
    const std::int32_t base = list.block_entry_start(b);
    for (std::int32_t k = list.cross_start[b]; k < list.cross_start[b + 1]; ++k) {
      const std::int32_t m = list.cross_entry[k];
      const RotatingBody a = RotatingBody::load<Mono>(p, list.cross_row[k]);
      const std::int32_t j = list.cross_partner[k];
      double dx[3], d2;
      if (!entry_touches<Mono>(a, p, j, image[m - base], m, touching, laws, box, shear, roll, dx, d2)) continue;
      FoundContacts one;
      one.add(j, m, dx, d2);
      double c[1][9];
      evaluate_contacts<Mono>(a, p, one, laws, pass, shear, roll, c, acc.overlap);
      for (int e = 0; e < width; ++e) cv[static_cast<index_t>(width) * k + e] = c[0][e];
    }
    partial[b] = acc;
  };
  auto rows_of = [&list, &finish, given, s_ = s, cv_ = cv, touching_ = touching, rows_ = rows, partial_ = partial,
                  partners_ = partners](int b) FLUIDBED_LAMBDA_INLINE {
    const index_t s = s_;
    double* const cv = cv_;
    std::uint8_t* const touching = touching_;
    const std::int32_t* const rows = rows_;
    Acc* const partial = partial_;
    const PartnerSums partners = partners_;
    const RotatingView p = given.p;
    const FrictionalLaws laws = given.laws;
    const BoxView box = given.box;
    const ShearPass pass = given.pass;
    const SpringSet shear = given.shear, roll = given.roll;
    Acc acc = partial[b];
    const std::int32_t first = list.block_start[b], end = list.block_start[b + 1];
    // a partner's share of a contact: minus the force, the same n x F_t, minus the rolling torque
    auto hand_to_partner = [&](std::int32_t j, const double* c) {
      double* sum = partners.sum + static_cast<index_t>(width) * j;
      partners.received[j] = 1;
      for (int d = 0; d < 3; ++d) {
        sum[d] -= c[d];
        sum[3 + d] += c[3 + d];
      }
      if constexpr (Rolls)
        for (int d = 0; d < 3; ++d) sum[6 + d] -= c[6 + d];
    };
    for (std::int32_t q = list.incoming_start[b]; q < list.incoming_start[b + 1]; ++q) {
      const std::int32_t k = list.incoming[q];
      if (touching[list.cross_entry[k]]) hand_to_partner(list.cross_partner[k], cv + static_cast<index_t>(width) * k);
    }
    std::int32_t next_cross = list.cross_start[b];
    const std::int32_t* partner = list.block_partner[b].data();
    const std::uint8_t* image = list.block_image[b].data();
    const std::int32_t base = list.block_entry_start(b);
    TorqueBatch batch;
    for (std::int32_t i = first; i < end; ++i) {
      const RotatingBody a = RotatingBody::load<Mono>(p, i);
      double f[3] = {0.0, 0.0, 0.0}, w[3] = {0.0, 0.0, 0.0}, rolling[3] = {0.0, 0.0, 0.0};
      if (partners.received[i]) {
        double* sum = partners.sum + static_cast<index_t>(width) * i;
        for (int d = 0; d < 3; ++d) {
          f[d] = sum[d];
          w[d] = sum[3 + d];
        }
        if constexpr (Rolls)
          for (int d = 0; d < 3; ++d) rolling[d] = sum[6 + d];
        for (int c = 0; c < width; ++c) sum[c] = 0.0;
        partners.received[i] = 0;
      }
      auto add = [&](const double* c) {
        for (int d = 0; d < 3; ++d) {
          f[d] += c[d];
          w[d] += c[3 + d];
        }
        if constexpr (Rolls)
          for (int d = 0; d < 3; ++d) rolling[d] += c[6 + d];
      };
      // The row's partners in this block: tested first, the touching ones then evaluated together
      // and summed in entry order.
      FoundContacts found;
      auto evaluate_found = [&]() {
        if (found.count == 0) return;
        double c[FoundContacts::capacity][9];
        evaluate_contacts<Mono>(a, p, found, laws, pass, shear, roll, c, acc.overlap);
        for (int k = 0; k < found.count; ++k) {
          add(c[k]);
          hand_to_partner(found.partner[k], c[k]);
        }
        found.count = 0;
      };
      std::int32_t m = rows[i];
      for (; m < rows[i + 1]; ++m) {
        const std::int32_t j = partner[m - base];
        if (j >= end) break;  // the row's last partners are cross entries
        double dx[3], d2;
        if (!entry_touches<Mono>(a, p, j, image[m - base], m, touching, laws, box, shear, roll, dx, d2)) continue;
        found.add(j, m, dx, d2);
        if (found.count == FoundContacts::capacity) evaluate_found();
      }
      evaluate_found();
      for (; m < rows[i + 1]; ++m, ++next_cross)  // cross entries: already evaluated
        if (touching[m]) add(cv + static_cast<index_t>(width) * next_cross);
      double torque[3];
      for (int d = 0; d < 3; ++d) torque[d] = rolling[d] - a.radius * w[d];  // both partners: -r (n x F_t) l / r
      const std::uint8_t touched_before = p.wall_contacts[i];
      if (touched_before != 0 || pass.advance_into_stage || near_a_wall(a, laws, box)) {
        std::uint8_t touched = touched_before;
        add_frictional_walls(a, i, s, touched, laws, box, pass, shear, roll, f, torque, acc.overlap);
        if (touched != touched_before) p.wall_contacts[i] = touched;
      }
      const int lane = static_cast<int>((i - first) % sweep_batch);
      for (int d = 0; d < 3; ++d) {
        batch.f[d][lane] = f[d];
        batch.torque[d][lane] = torque[d];
      }
      if (lane == sweep_batch - 1 || i + 1 == end) finish(static_cast<index_t>(i - lane), lane + 1, batch, acc);
    }
    partial[b] = acc;
  };
  for_each_block_twice(blocks, list.threads, cross_entries, rows_of);
  Acc total{};
  for (int b = 0; b < blocks; ++b) total.merge(partial[b]);
  return total;
}

// The sweep, built for one radius and mass (p.common_radius with uniform-mass laws) or for any.
template <class Acc, class Finish>
Acc sweep_frictional(const RotatingView& p, const NeighborList& list, ContactHistory& history, const FrictionalLaws& laws,
                     const BoxView& box, const ShearPass& pass, const SpringSet& shear, const SpringSet& roll,
                     PartnerSums partners, std::vector<double>& cross_value, Finish&& finish) {
  const bool mono = p.common_radius > 0.0 && laws.uniform_mass;
  auto as = [&](auto mono_tag, auto rolls_tag) {
    return sweep_frictional_as<Acc, decltype(mono_tag)::value, decltype(rolls_tag)::value>(
        p, list, history, laws, box, pass, shear, roll, partners, cross_value, finish);
  };
  using yes = std::true_type;
  using no = std::false_type;
  if (laws.rolls) return mono ? as(yes{}, yes{}) : as(no{}, yes{});
  return mono ? as(yes{}, no{}) : as(no{}, no{});
}

}  // namespace fluidbed
