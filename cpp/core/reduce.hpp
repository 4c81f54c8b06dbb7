// Deterministic parallel reductions of several quantities in one pass. The range is cut into a
// fixed number of blocks that depends on n only, never on the thread count; each block is
// reduced in ascending order and the block results are merged in block order. A result has
// the same bits for any number of threads (a sum split by thread would not: its rounding
// depends on where the splits fall), which is what lets a run give the same fields on 1 and 2
// threads. Ranges up to parallel_threshold are one block on the calling thread, as before.
#pragma once
#include <array>
#include <cstddef>
#include <vector>

#include "core/parallel.hpp"

namespace fluidbed {

// Blocks of a parallel reduction: enough to balance up to a few dozen threads (with T threads
// the busiest takes ceil(256 / T) blocks), few enough that merging them costs nothing.
inline constexpr index_t reduce_blocks = 256;

// `blocks` identity records for the blocks of a sweep, kept by the calling thread between calls
// so that a time step allocates nothing. Hand the pointer to the team: a thread_local named
// inside a parallel region is each thread's own.
template <class Acc>
Acc* kept_block_records(int blocks) {
  static thread_local std::vector<Acc> kept;
  kept.assign(static_cast<std::size_t>(blocks), Acc{});
  return kept.data();
}

// Acc must provide: a default value (identity), and `void merge(const Acc&)`.
// body(i, acc) accumulates item i into acc.
template <class Acc, class Body>
inline Acc for_each_reduce(index_t n, Body&& body) {
  if (n <= parallel_threshold) {
    Acc acc{};
    for (index_t i = 0; i < n; ++i) body(i, acc);
    Acc total{};
    total.merge(acc);
    return total;
  }
  std::array<Acc, reduce_blocks> partial;
#pragma omp parallel for schedule(static)
  for (index_t b = 0; b < reduce_blocks; ++b) {
    Acc acc{};
    const index_t end = n * (b + 1) / reduce_blocks;
    for (index_t i = n * b / reduce_blocks; i < end; ++i) body(i, acc);
    partial[static_cast<std::size_t>(b)] = acc;
  }
  Acc total{};
  for (const Acc& p : partial) total.merge(p);
  return total;
}

}  // namespace fluidbed
