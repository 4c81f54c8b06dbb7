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
// The same for a lambda handed to a loop construct, so that its body is compiled into the loop
// as if written there (a call would reach every captured view through the closure, reloading it
// after each store that might alias it).
#define FLUIDBED_LAMBDA_INLINE __attribute__((always_inline))

// max without the NaN rules of std::fmax, which keep it from being inlined.
FLUIDBED_INLINE double max_of(double a, double b) { return a > b ? a : b; }

// Below this many items a loop runs on the calling thread: starting threads would cost more
// than the work, and far more when the cores are shared with other processes.
inline constexpr index_t parallel_threshold = 4096;

int max_threads();
void set_threads(int n);
int thread_index();  // the calling thread's index in [0, max_threads()) inside a loop, 0 outside
int team_size();     // the threads running the calling loop (1 outside)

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

// body(k) for k in [0, n): a short run of particles (a batch of a sweep) as vector lanes when
// Simd, the lanes independent (the body must then be free of calls that cannot be vectorized,
// such as a drag law's).
template <bool Simd, class Body>
FLUIDBED_INLINE void for_batch(int n, Body&& body) {
  if constexpr (Simd) {
#pragma omp simd
    for (int k = 0; k < n; ++k) body(k);
  } else {
    for (int k = 0; k < n; ++k) body(k);
  }
}

// Blocks of rows dealt to `threads` threads in turn (block b on thread b mod threads, in
// ascending order on each), for work whose results are kept per block, so that they do not
// depend on the thread count (the neighbour list's rows, the contact sweeps' partial sums).
// One thread: the blocks in order on the calling thread.
template <class Body>
inline void for_each_block(int blocks, int threads, Body&& body) {
  if (threads <= 1) {
    for (int b = 0; b < blocks; ++b) body(b);
    return;
  }
#pragma omp parallel num_threads(threads)
  for (int b = thread_index(); b < blocks; b += team_size()) body(b);
}

// The same in two passes: first(b) for every block, then, once all of them are done, second(b)
// for every block (the sweeps: the pairs that reach into a later block, then the rows). Here a
// thread takes the next block when it is free: the blocks' contacts, and so their costs, differ
// (a frictional bed's dense blocks cost most), and their results do not depend on the thread.
// One thread runs the same region (if-clause), as the sweeps ran before they used this loop, so
// that their one-thread code is the region's function it was measured as (benchmarks/README.md).
template <class First, class Second>
inline void for_each_block_twice(int blocks, int threads, First&& first, Second&& second) {
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
#pragma omp for schedule(dynamic, 1)
    for (int b = 0; b < blocks; ++b) first(b);
#pragma omp for schedule(dynamic, 1) nowait
    for (int b = 0; b < blocks; ++b) second(b);
  }
}

}  // namespace fluidbed
