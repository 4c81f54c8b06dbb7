// Deterministic parallel reductions of several quantities in one pass: each thread reduces a
// fixed, static chunk, and the partial results are combined in thread order, so a given thread
// count always gives the same bits.
#pragma once
#include <omp.h>

#include <vector>

#include "core/parallel.hpp"

namespace fluidbed {

// Acc must provide: a default value (identity), and `void merge(const Acc&)`.
// body(i, acc) accumulates item i into acc.
template <class Acc, class Body>
inline Acc for_each_reduce(index_t n, Body&& body) {
  const int threads = n > parallel_threshold ? omp_get_max_threads() : 1;
  std::vector<Acc> partial(static_cast<std::size_t>(threads));
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num();
    const int nt = omp_get_num_threads();
    const index_t begin = n * t / nt;
    const index_t end = n * (t + 1) / nt;
    Acc acc{};
    for (index_t i = begin; i < end; ++i) body(i, acc);
    partial[static_cast<std::size_t>(t)] = acc;
  }
  Acc total{};
  for (const Acc& p : partial) total.merge(p);
  return total;
}

}  // namespace fluidbed
