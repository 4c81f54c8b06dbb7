// The particles' share of the decomposition (design §3): one block of the domain, with the two
// operations a decomposition owes the particle solver.
//  - migrate: particles that left the block are handed to the block that now holds them. With
//    one block, that is the periodic wrap into the box.
//  - partner images: a partner across a block side is reached through a ghost copy. With one
//    block along a periodic direction the ghost is the partner's own periodic image, recorded
//    as an image code in the neighbour list (periodic_box.hpp), which the force kernel applies.
// Both run at list builds only. A multi-block (MPI) build would implement the same two
// operations with ghost particles appended after the owned ones.
#pragma once
#include "core/box.hpp"
#include "particles/particle_store.hpp"
#include "particles/periodic_box.hpp"

namespace fluidbed {

class ParticleBlock {
 public:
  explicit ParticleBlock(const Box& box) : box_(box), view_(BoxView::from(box)) {}

  // The block as kernels see it: bounds, walls and the image shifts of its periodic sides.
  const BoxView& view() const { return view_; }
  const Box& box() const { return box_; }

  // Hand particles outside the block to their block: with one block, wrap them into the box.
  void migrate(const ParticleView& p) const {
    const BoxView box = view_;
    for_each(p.count, [=](index_t i) {
      for (int d = 0; d < 3; ++d) {
        double& x = p.position[d * p.stride + i];
        // Most centres are inside: test first, and wrap (a division) only the few outside.
        if (!box.wall[d] && !(x >= box.lo[d] && x < box.hi[d])) x = wrap_periodic(x, box.lo[d], box.length[d]);
      }
    });
  }

 private:
  Box box_;
  BoxView view_;
};

}  // namespace fluidbed
