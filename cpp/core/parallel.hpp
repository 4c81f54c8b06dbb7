// One loop construct for every kernel (design §3). A kernel is a lambda over an index that
// touches only plain views; on the CPU it runs as an OpenMP loop, and a GPU build can launch
// the same body as a device lambda without rewriting it.
#pragma once
#include <cstdint>
#include <limits>

namespace fluidbed {

using index_t = std::int64_t;

// Kernel helpers called per particle or per pair: always inlined into the loop body.
#define FLUIDBED_INLINE inline __attribute__((always_inline))

// max without the NaN rules of std::fmax, which keep it from being inlined.
FLUIDBED_INLINE double max_of(double a, double b) { return a > b ? a : b; }

// Below this many items a loop runs on the calling thread: starting threads would cost more
// than the work, and far more when the cores are shared with other processes.
inline constexpr index_t parallel_threshold = 4096;

int max_threads();
void set_threads(int n);
int thread_index();  // the calling thread's index in [0, max_threads()) inside a loop, 0 outside

// Whether a loop of this much work goes to the threads. Otherwise it runs as a plain loop, not
// as a one-thread OpenMP region: entering one costs about a microsecond, 4 % of a small bed's
// gas step (demo-2d on one thread, perf). The order of the work, and so every result, is that
// of the one-thread region.
inline bool threads_for(index_t work) { return work > parallel_threshold && max_threads() > 1; }

// Run body(i) for i in [0, n); each output should be written by exactly one i (gather).
template <class Body>
inline void for_each(index_t n, Body&& body) {
  if (!threads_for(n)) {
    for (index_t i = 0; i < n; ++i) body(i);
    return;
  }
#pragma omp parallel for schedule(static)
  for (index_t i = 0; i < n; ++i) body(i);
}

// Run body(i) for i in [0, n), each i a run of about `run` cells (a grid line, a block of
// lines): parallel once the runs together pass the threshold, however few they are (a 2-D
// grid of 384 x 384 cells has only 384 lines).
template <class Body>
inline void for_each_run(index_t n, index_t run, Body&& body) {
  if (!threads_for(n * run)) {
    for (index_t i = 0; i < n; ++i) body(i);
    return;
  }
#pragma omp parallel for schedule(static)
  for (index_t i = 0; i < n; ++i) body(i);
}

// Run body(i, j, k) over an nx * ny * nz box of cell indices, k fastest.
template <class Body>
inline void for_each_cell(index_t nx, index_t ny, index_t nz, Body&& body) {
  if (!threads_for(nx * ny * nz)) {
    for (index_t i = 0; i < nx; ++i)
      for (index_t j = 0; j < ny; ++j)
        for (index_t k = 0; k < nz; ++k) body(i, j, k);
    return;
  }
#pragma omp parallel for collapse(2) schedule(static)
  for (index_t i = 0; i < nx; ++i)
    for (index_t j = 0; j < ny; ++j)
      for (index_t k = 0; k < nz; ++k) body(i, j, k);
}

// Sum of body(i) over [0, n).
template <class Body>
inline double reduce_sum(index_t n, Body&& body) {
  double total = 0.0;
  if (!threads_for(n)) {
    for (index_t i = 0; i < n; ++i) total += body(i);
    return total;
  }
#pragma omp parallel for reduction(+ : total) schedule(static)
  for (index_t i = 0; i < n; ++i) total += body(i);
  return total;
}

// Maximum of body(i) over [0, n); -infinity when n == 0.
template <class Body>
inline double reduce_max(index_t n, Body&& body) {
  double result = -std::numeric_limits<double>::infinity();
  if (!threads_for(n)) {
    for (index_t i = 0; i < n; ++i) {
      const double v = body(i);
      result = v > result ? v : result;
    }
    return result;
  }
#pragma omp parallel for reduction(max : result) schedule(static)
  for (index_t i = 0; i < n; ++i) {
    const double v = body(i);
    result = v > result ? v : result;
  }
  return result;
}

// Run body(i, thread) for i in [0, n), the items handed out one at a time (uneven work: a tile
// of particles), on all threads when `parallel`; `thread` indexes the caller's per-thread
// scratch. Each output should be written by exactly one i.
template <class Body>
inline void for_each_uneven(index_t n, bool parallel, Body&& body) {
  if (!parallel || max_threads() == 1) {
    for (index_t i = 0; i < n; ++i) body(i, 0);
    return;
  }
#pragma omp parallel for schedule(dynamic, 1)
  for (index_t i = 0; i < n; ++i) body(i, thread_index());
}

}  // namespace fluidbed
