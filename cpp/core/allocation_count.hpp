// How many times the core has allocated from the heap with operator new (std::vector growth
// included): a time step is meant to allocate nothing (its workspaces are kept between steps),
// and a test checks it by reading this count around a chunk of gas steps. The count is of this
// module's own allocations only (FFTW's and hypre's go through malloc).
#pragma once
#include <cstdint>

namespace fluidbed {

std::int64_t heap_allocations();

}  // namespace fluidbed
