// GridBlock over MPI: one rank's block of a decomposed grid. The ghost layer's neighbour sides
// come through BlockHalo; reductions are MPI_Allreduce over the communicator; whole lines along
// a cut direction are redistributed among the ranks of that direction's row (the blocks that
// share the other two block coordinates) with one all-to-all each way, so a line solve runs on
// whole lines with the same arithmetic as on one rank. Compiled only where CMake found MPI.
#pragma once
#ifdef FLUIDBED_WITH_MPI
#include <mpi.h>

#include <array>

#include "core/block_halo.hpp"
#include "core/grid_block.hpp"

namespace fluidbed {

class RankBlock : public GridBlock {
 public:
  // Collective over comm, whose size must be the decomposition's rank count.
  RankBlock(const Decomposition& decomposition, int rank, MPI_Comm comm);
  ~RankBlock() override;
  RankBlock(const RankBlock&) = delete;
  RankBlock& operator=(const RankBlock&) = delete;

  MPI_Comm comm() const { return comm_; }
  double sum_all(double local) const override;
  double max_all(double local) const override;
  void fold_margins(double* field, const std::array<index_t, 3>& extent, const std::array<index_t, 3>& margin_lo,
                    const std::array<index_t, 3>& margin_hi) const override;
  void gather_lines(const double* field, int d, const std::array<index_t, 3>& begin,
                    const std::array<index_t, 3>& count, LineShare& share) const override;
  void scatter_lines(double* field, int d, const std::array<index_t, 3>& begin,
                     const std::array<index_t, 3>& count, LineShare& share) const override;

 protected:
  void exchange_direction(double* field, int d) const override { halo_.fill_direction(field, d); }
  void fold_direction(double* field, int d) const override { halo_.fold_direction(field, d); }

 private:
  // How the lines of one call are shared: which lines each row member takes, and each member's
  // segment length along d.
  struct LinePlan {
    int members = 1, me = 0;
    index_t lines = 0;                   // lines through the box, the same on every member
    std::vector<index_t> segment;        // per member
    std::vector<int> send_counts, send_offsets, receive_counts, receive_offsets;
    index_t first_line(int m) const { return lines * m / members; }
  };
  LinePlan plan(int d, const std::array<index_t, 3>& count) const;

  MPI_Comm comm_;
  BlockHalo halo_;
  std::array<MPI_Comm, 3> row_{MPI_COMM_NULL, MPI_COMM_NULL, MPI_COMM_NULL};  // per cut direction
};

}  // namespace fluidbed
#endif
