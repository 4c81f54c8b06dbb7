// What the particle solver asks of the domain decomposition (design §6), at list builds and
// between force evaluations. One rank (LocalExchange) wraps centres into the box and has
// nothing to exchange; several ranks (rank_exchange.hpp) hand particles to the rank that now
// holds them and keep ghost copies of the particles within contact reach of a rank's block.
//
// Ghosts are rows of the rank's store like its own particles, flagged in ParticleStore::ghost
// and ordered with them (cell_bins.hpp: canonical order). They carry the owner's position
// folded into the box, as the owner itself stores it; the neighbour list reaches them through
// the same periodic image codes as one rank would, so a pair force is the same number on every
// decomposition. Integrators may update ghosts (their forces are partial): refresh() copies
// the owners' values over them before the next force evaluation, and reductions skip them.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <vector>

#include "core/decomposition.hpp"
#include "particles/cell_bins.hpp"
#include "particles/contact_history.hpp"
#include "particles/particle_block.hpp"
#include "particles/particle_store.hpp"

namespace fluidbed {

// The block coordinate along d of the block holding a centre at x (folded into the box along a
// periodic direction), and the rank owning a centre: the block of the gas cell it lies in.
inline int block_of_centre(const Decomposition& dec, const Box& box, int d, double x) {
  const auto cells = dec.cells[d];
  auto c = static_cast<index_t>(std::floor((x - box.lo[d]) / box.length[d] * static_cast<double>(cells)));
  if (box.periodic[d]) c = ((c % cells) + cells) % cells;
  else c = std::clamp<index_t>(c, 0, cells - 1);
  return dec.block_of(d, c);
}
inline int owner_of_centre(const Decomposition& dec, const Box& box, const double x[3]) {
  std::array<int, 3> c{};
  for (int d = 0; d < 3; ++d) c[d] = block_of_centre(dec, box, d, box.periodic[d] ? wrap_periodic(x[d], box.lo[d], box.length[d]) : x[d]);
  return dec.rank_at(c);
}

// Particles and values moved between ranks, and the seconds spent moving them (benchmarks).
struct ExchangeTraffic {
  std::int64_t migrated = 0;          // particles sent to another rank
  std::int64_t ghosts = 0;            // ghost rows received, summed over builds
  std::int64_t refreshed_values = 0;  // doubles received by refresh()
  double seconds = 0.0;               // wall time inside MPI calls and their packing
  double reduction_seconds = 0.0;     // wall time in the step's reductions (waits for the slowest rank)
};

class ParticleExchange {
 public:
  virtual ~ParticleExchange() = default;
  // The windows of the whole box's bins this rank holds (extent 0: the whole direction), for
  // pairs listed up to `reach` apart (2 r_max + force range + skin).
  virtual std::array<BinWindow, 3> windows(const std::array<std::int32_t, 3>& global_bins, double bin_size_x,
                                           double bin_size_y, double bin_size_z, double reach) = 0;
  // At a scheduled list build: centres folded into the box, particles handed to the blocks
  // holding them, ghosts gathered. The store may be reallocated; arrays that `dead` names are
  // then left zero (as the sort leaves them unmoved).
  virtual void redistribute(ParticleStore& store, const PermuteSkip& dead = {}) = 0;
  // Before a redistribute(): hand the pair springs this rank remembered to the ranks that hold
  // one of the pair's particles as a ghost (the ghost plan of the last build), so that a particle
  // moving to another rank finds its contacts' springs there.
  virtual void share_springs(const ParticleStore& store, ContactHistory& history) {
    (void)store;
    (void)history;
  }
  // The store was replaced from outside (a restart): forget the last build's ghost plan, whose
  // rows named the old store, until the next redistribute() makes a new one.
  virtual void discard_plan() {}
  // The store's rows were permuted: new row r is old row order[r].
  virtual void permuted(const std::vector<std::int32_t>& order) { (void)order; }
  // Copy the owners' values of these three-component arrays into the ghost rows.
  virtual void refresh(ParticleStore& store, std::initializer_list<std::vector<double>*> arrays) {
    (void)store;
    (void)arrays;
  }
  // In place across ranks: the largest of each value, the sum of each value.
  virtual void max_all(double* values, int n) const { (void)values, (void)n; }
  virtual void sum_all(double* values, int n) const { (void)values, (void)n; }
  virtual int ranks() const { return 1; }
  virtual ExchangeTraffic traffic() const { return {}; }
};

class LocalExchange : public ParticleExchange {
 public:
  explicit LocalExchange(const Box& box) : block_(box) {}
  std::array<BinWindow, 3> windows(const std::array<std::int32_t, 3>&, double, double, double, double) override { return {}; }
  void redistribute(ParticleStore& store, const PermuteSkip&) override { block_.migrate(store.view()); }

 private:
  ParticleBlock block_;
};

}  // namespace fluidbed
