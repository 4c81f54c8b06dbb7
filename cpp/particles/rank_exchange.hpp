// The particles' share of the decomposition across MPI ranks (particle_exchange.hpp): each rank
// owns the particles whose centres lie in its block of the gas grid (core/decomposition.hpp),
// and holds ghost copies of the particles in the window of bins around its block that the
// neighbour search reaches (cell_bins.hpp). At each scheduled list build:
//  - migration: particles that left the block go to the neighbour now holding them, one
//    direction after the other (x, y, z), so a particle crossing a corner takes two hops;
//  - ghosts: along each cut direction, a rank sends each neighbour the particles (its own and
//    the ghosts it received along earlier directions) within the list's reach of that
//    neighbour's block (they lie in the window of bins it holds);
//    corners again come through two hops, and no rank receives a particle twice.
// Between builds, refresh() repeats the same sends with the values of the moment, in the same
// direction order, so ghosts of ghosts are current too. With frictional contacts, a migrating
// particle carries its spin and its walls' springs, and before each build the pair springs go
// where the ghosts went (share_springs), so that both particles' new owners hold them.
#pragma once
#ifdef FLUIDBED_WITH_MPI
#include <mpi.h>

#include <array>
#include <cstdint>
#include <vector>

#include "core/decomposition.hpp"
#include "particles/particle_exchange.hpp"

namespace fluidbed {

struct ExchangeFields;  // the store's arrays as one record per particle (rank_exchange.cpp)

class RankExchange : public ParticleExchange {
 public:
  RankExchange(const Decomposition& decomposition, const Box& box, int rank, MPI_Comm comm);
  std::array<BinWindow, 3> windows(const std::array<std::int32_t, 3>& global_bins, double bin_size_x,
                                   double bin_size_y, double bin_size_z, double reach) override;
  void redistribute(ParticleStore& store, const PermuteSkip& dead) override;
  void share_springs(const ParticleStore& store, ContactHistory& history) override;
  void permuted(const std::vector<std::int32_t>& order) override;
  void discard_plan() override {
    for (auto& links : links_) links.clear();
  }
  void refresh(ParticleStore& store, std::initializer_list<std::vector<double>*> arrays) override;
  void max_all(double* values, int n) const override;
  void sum_all(double* values, int n) const override;
  int ranks() const override { return decomposition_.rank_count(); }

  ExchangeTraffic traffic() const override { return traffic_; }

 private:
  struct Link {  // one neighbour rank along one direction
    int rank = -1;
    int block = 0;                   // its block coordinate along the direction
    std::vector<std::int32_t> send;  // my rows whose values it receives
    std::vector<std::int32_t> recv;  // my ghost rows its values fill
  };
  int block_along(int d, double x) const;
  bool within_reach(int d, int block, double x) const;
  std::vector<Link> neighbours_along(int d) const;
  void migrate(const ParticleStore& store, const ExchangeFields& fields, std::vector<std::int32_t>& keep,
               std::vector<double>& arrived, int d);
  static ParticleStore assemble(const ParticleStore& old, const ExchangeFields& fields, const std::vector<std::int32_t>& keep,
                                const std::vector<double>& arrived, const std::vector<double>& ghosts, index_t n,
                                const PermuteSkip& dead);
  void swap(std::vector<Link>& links, std::vector<std::vector<double>>& send,
            std::vector<std::vector<double>>& recv, bool sizes_known, int tag);

  Decomposition decomposition_;
  Box box_;
  int rank_;
  MPI_Comm comm_;
  std::array<int, 3> coordinate_;
  std::array<std::vector<BinWindow>, 3> block_windows_;  // the window of every block along a cut direction
  std::array<std::int32_t, 3> global_bins_{1, 1, 1};
  double reach_ = 0.0;  // pairs are listed up to this distance apart
  std::array<std::vector<Link>, 3> links_;  // the ghost plan of the last build, per direction
  mutable ExchangeTraffic traffic_;
};

}  // namespace fluidbed
#endif
