// The tangential springs of particle pairs (design §6, per-contact history), kept per entry of
// the half neighbour list and carried across list builds, re-sorts and restarts by the two
// particles' ids, never by storage position.
//
// A spring is stored as seen from the pair's lower id: xi is the displacement of that
// particle's contact point relative to the other's. An entry whose row holds the higher id
// reads it with the opposite sign.
//
// The entries' partners are also laid out flat, for keying the springs.
#pragma once
#include <cstdint>
#include <vector>

#include "particles/neighbor_list.hpp"

namespace fluidbed {

struct PairSpring {
  std::int64_t low_id, high_id;
  double xi[3];    // tangential, as seen from low_id
  double roll[3];  // rolling rotation w_low - w_high integrated (zero without rolling resistance)
};

struct ContactHistory {
  // Per entry of the current list (entry m of row i: row_start[i] <= m < row_start[i + 1]).
  std::vector<std::int32_t> row_start;
  std::vector<std::int32_t> partner;
  std::vector<double> shear;        // 3 per entry (x, y, z of entry m at 3 m): the springs at the step's start
  std::vector<double> shear_stage;  // 3 per entry: the midpoint stage's springs
  std::vector<double> roll;         // 3 per entry: the rolling springs (with rolling resistance only)
  std::vector<double> roll_stage;
  std::vector<std::uint8_t> touching;  // 1 where the last evaluation found the pair in contact
  bool stages = true;  // keep shear_stage and roll_stage (the midpoint rule; Verlet needs none)

  // Before a list build: the springs of the pairs in contact, keyed by id (ids in the storage
  // order the current list refers to). Skipped once after load(), whose springs it would drop.
  void remember(const std::int64_t* id, index_t count);
  // After a list build: the flat entries and each entry's remembered spring.
  void adopt(const NeighborList& list, const std::int64_t* id, index_t count, bool rolling);
  // The springs in contact now, sorted by (low_id, high_id) (a checkpoint's).
  std::vector<PairSpring> springs(const std::int64_t* id, index_t count) const;
  // A checkpoint's springs, taken up at the next adopt().
  void load(std::vector<PairSpring> springs);
  // Several ranks: the remembered springs (before a build), those another rank remembered
  // added to them (a pair this rank did not list, kept where it did), and the next
  // remember() skipped (the springs were taken before the store was redistributed).
  const std::vector<PairSpring>& remembered() const { return remembered_; }
  void merge(const std::vector<PairSpring>& arrived);
  void hold() { loaded_ = true; }
  std::size_t memory_bytes() const;

 private:
  std::vector<PairSpring> remembered_;  // sorted by (low_id, high_id)
  bool loaded_ = false;
};

}  // namespace fluidbed
