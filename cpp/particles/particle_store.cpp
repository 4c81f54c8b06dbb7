#include "particles/particle_store.hpp"

namespace fluidbed {

void ParticleStore::resize(index_t n) {
  count = n;
  const auto n3 = static_cast<std::size_t>(3 * n);
  for (auto* v : {&position, &velocity, &force, &position_stage, &velocity_stage}) v->assign(n3, 0.0);
  radius.assign(static_cast<std::size_t>(n), 0.0);
  inverse_mass.assign(static_cast<std::size_t>(n), 0.0);
  id.assign(static_cast<std::size_t>(n), 0);
}

void ParticleStore::enable_fluid() {
  const auto n = static_cast<std::size_t>(count);
  fluid.velocity.assign(3 * n, 0.0);
  fluid.volume_fraction.assign(n, 1.0);
  fluid.stress_force.assign(3 * n, 0.0);
  fluid.exchange_force.assign(3 * n, 0.0);
  fluid.drag_coefficient.assign(n, 0.0);
  fluid.drag_coefficient_now.assign(n, 0.0);
}

void ParticleStore::release_position_stage() {
  position_stage.clear();
  position_stage.shrink_to_fit();
}

ParticleView ParticleStore::view() {
  return {count,          count,          position.data(),       velocity.data(), force.data(),
          position_stage.data(), velocity_stage.data(), radius.data(), inverse_mass.data()};
}

namespace {
template <class T>
void permute_rows(std::vector<T>& data, const std::vector<std::int32_t>& order, index_t n,
                  int components, std::vector<T>& scratch) {
  if (data.empty()) return;  // an array the integrator does not use (position_stage for Verlet)
  scratch.resize(data.size());
  for (int c = 0; c < components; ++c) {
    const T* src = data.data() + c * n;
    T* dst = scratch.data() + c * n;
    for_each(n, [=, &order](index_t r) { dst[r] = src[order[static_cast<std::size_t>(r)]]; });
  }
  // Copy back rather than swap: the buffers keep their addresses, so numpy views stay valid.
  const T* src = scratch.data();
  T* dst = data.data();
  for_each(static_cast<index_t>(data.size()), [=](index_t r) { dst[r] = src[r]; });
}
}  // namespace

void ParticleStore::permute(const std::vector<std::int32_t>& order) {
  std::vector<double> scratch;
  for (auto* v : {&position, &velocity, &force, &position_stage, &velocity_stage})
    permute_rows(*v, order, count, 3, scratch);
  permute_rows(radius, order, count, 1, scratch);
  permute_rows(inverse_mass, order, count, 1, scratch);
  std::vector<std::int64_t> id_scratch;
  permute_rows(id, order, count, 1, id_scratch);
  if (has_fluid()) {
    for (auto* v : {&fluid.velocity, &fluid.stress_force, &fluid.exchange_force}) permute_rows(*v, order, count, 3, scratch);
    for (auto* v : {&fluid.volume_fraction, &fluid.drag_coefficient, &fluid.drag_coefficient_now})
      permute_rows(*v, order, count, 1, scratch);
  }
}

std::size_t ParticleStore::memory_bytes() const {
  std::size_t bytes = 0;
  for (const auto* v : {&position, &velocity, &force, &position_stage, &velocity_stage, &radius,
                        &inverse_mass})
    bytes += v->capacity() * sizeof(double);
  for (const auto* v : {&fluid.velocity, &fluid.volume_fraction, &fluid.stress_force, &fluid.exchange_force,
                        &fluid.drag_coefficient, &fluid.drag_coefficient_now})
    bytes += v->capacity() * sizeof(double);
  return bytes + id.capacity() * sizeof(std::int64_t);
}

}  // namespace fluidbed
