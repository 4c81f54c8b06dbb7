// The halo exchange of one rank's block of a cell field across the decomposition
// (core/decomposition.hpp), over MPI: fill copies the neighbours' edge cells into the block's
// ghost layer, and fold, its adjoint, adds ghost values back into the neighbours' edge cells
// (the mollifier's deposits beyond a seam) and clears them. Directions go one after another
// over the full extent of the others, so edge and corner ghosts come through two hops, as in
// fill_halo (core/halo.hpp), which this generalises to many ranks. Wall ghosts are left to the
// boundary conditions: neither call touches them.
#pragma once
#ifdef FLUIDBED_WITH_MPI
#include <mpi.h>

#include <vector>

#include "core/decomposition.hpp"
#include "core/field.hpp"

namespace fluidbed {

class BlockHalo {
 public:
  BlockHalo(const Decomposition& decomposition, int rank, MPI_Comm comm);

  // The layout of this rank's block: its cells with one ghost layer where the grid has more
  // than one cell.
  const Layout& layout() const { return layout_; }
  void fill(double* field) const;
  void fold(double* field) const;
  // One direction of fill and fold: the sides along d that face a rank (walls untouched).
  void fill_direction(double* field, int d) const;
  void fold_direction(double* field, int d) const;

 private:
  // Copy (pack) or write (unpack, optionally adding) the slab of storage at index `at` along d,
  // over the full extent of the other two directions.
  void pack(const double* field, int d, index_t at, std::vector<double>& out) const;
  void unpack(double* field, int d, index_t at, const std::vector<double>& in, bool add) const;
  void exchange(int d, int to, int from, std::vector<double>& send, std::vector<double>& receive) const;

  Layout layout_;
  std::array<int, 3> low_{}, high_{};  // neighbour ranks, MPI_PROC_NULL across a wall
  MPI_Comm comm_;
  mutable std::vector<double> send_, receive_;
};

}  // namespace fluidbed
#endif
