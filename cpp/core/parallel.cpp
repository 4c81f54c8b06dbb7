#include "core/parallel.hpp"

#include <omp.h>

namespace fluidbed {

int max_threads() { return omp_get_max_threads(); }
void set_threads(int n) { omp_set_num_threads(n > 0 ? n : 1); }
int thread_index() { return omp_get_thread_num(); }
int team_size() { return omp_get_num_threads(); }

}  // namespace fluidbed
