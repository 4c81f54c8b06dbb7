// operator new replaced for the module, counting (allocation_count.hpp). Hidden, so that only
// the core's own code reaches it; a relaxed atomic add costs nothing beside an allocation.
#include "core/allocation_count.hpp"

#include <atomic>
#include <cstdlib>
#include <new>

namespace fluidbed {
namespace {
std::atomic<std::int64_t> allocations{0};

void* counted(std::size_t size) {
  allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
}  // namespace

std::int64_t heap_allocations() { return allocations.load(std::memory_order_relaxed); }

}  // namespace fluidbed

#define FLUIDBED_HIDDEN __attribute__((visibility("hidden")))
FLUIDBED_HIDDEN void* operator new(std::size_t size) { return fluidbed::counted(size); }
FLUIDBED_HIDDEN void* operator new[](std::size_t size) { return fluidbed::counted(size); }
FLUIDBED_HIDDEN void operator delete(void* p) noexcept { std::free(p); }
FLUIDBED_HIDDEN void operator delete[](void* p) noexcept { std::free(p); }
FLUIDBED_HIDDEN void operator delete(void* p, std::size_t) noexcept { std::free(p); }
FLUIDBED_HIDDEN void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
