#include "particles/particle_store.hpp"

#include <bit>

namespace fluidbed {

void ParticleStore::resize(index_t n) {
  count = n;
  const auto n3 = static_cast<std::size_t>(3 * n);
  for (auto* v : {&position, &velocity, &force, &velocity_stage}) v->assign(n3, 0.0);
  if (position_stage_kept) position_stage.assign(n3, 0.0);
  radius.assign(static_cast<std::size_t>(n), 0.0);
  inverse_mass.assign(static_cast<std::size_t>(n), 0.0);
  id.assign(static_cast<std::size_t>(n), 0);
  if (keyed) order_key.assign(static_cast<std::size_t>(n), 0);
  if (rotation_enabled) enable_rotation();
  if (rolling_enabled) enable_rolling();
  if (fluid_enabled) enable_fluid();
}

void ParticleStore::keep_layout_of(const ParticleStore& like) {
  keyed = like.keyed;
  rotation_enabled = like.rotation_enabled;
  rolling_enabled = like.rolling_enabled;
  spring_stages = like.spring_stages;
  fluid.polydisperse = like.fluid.polydisperse;
  const auto n = static_cast<std::size_t>(count);
  if (!like.position_stage_kept) release_position_stage();
  else if ((position_stage_kept = true, position_stage.size() != 3 * n)) position_stage.assign(3 * n, 0.0);
  if (keyed && order_key.size() != n) order_key.assign(n, 0);
  if (rotation_enabled && angular_velocity.size() != 3 * n) enable_rotation();
  if (rolling_enabled && wall_roll.size() != wall_springs * n) enable_rolling();
  if (like.fluid_enabled && !(fluid_enabled && fluid.volume_fraction.size() == n)) enable_fluid();
}

void ParticleStore::enable_rolling() {
  rolling_enabled = true;
  wall_roll.assign(wall_springs * static_cast<std::size_t>(count), 0.0);
  if (spring_stages) wall_roll_stage.assign(wall_springs * static_cast<std::size_t>(count), 0.0);
}

void ParticleStore::enable_rotation() {
  rotation_enabled = true;
  const auto n = static_cast<std::size_t>(count);
  for (auto* v : {&angular_velocity, &angular_velocity_stage, &torque}) v->assign(3 * n, 0.0);
  wall_shear.assign(wall_springs * n, 0.0);
  if (spring_stages) wall_shear_stage.assign(wall_springs * n, 0.0);
  wall_contacts.assign(n, 0);
}

void ParticleStore::enable_fluid() {
  fluid_enabled = true;
  const auto n = static_cast<std::size_t>(count);
  fluid.velocity.assign(3 * n, 0.0);
  fluid.volume_fraction.assign(n, 1.0);
  fluid.stress_force.assign(3 * n, 0.0);
  fluid.exchange_force.assign(3 * n, 0.0);
  fluid.drag_coefficient.assign(n, 0.0);
  fluid.drag_coefficient_now.assign(n, 0.0);
  if (fluid.polydisperse) fluid.mean_diameter.assign(n, 0.0);
}

void ParticleStore::release_position_stage() {
  position_stage_kept = false;
  position_stage.clear();
  position_stage.shrink_to_fit();
}

ParticleView ParticleStore::view() {
  auto or_null = [](std::vector<double>& v) { return v.empty() ? nullptr : v.data(); };
  return {count,          count,          position.data(),       velocity.data(), force.data(),
          position_stage.data(), velocity_stage.data(), radius.data(), inverse_mass.data(),
          ghost.empty() ? nullptr : ghost.data(), or_null(angular_velocity), or_null(angular_velocity_stage),
          or_null(torque), or_null(wall_shear), or_null(wall_shear_stage),
          wall_contacts.empty() ? nullptr : wall_contacts.data(), or_null(wall_roll), or_null(wall_roll_stage)};
}

index_t ParticleStore::owned_count() const {
  index_t ghosts = 0;
  for (std::uint8_t g : ghost) ghosts += g;
  return count - ghosts;
}

namespace {
// Gather rows into scratch (at least as long as data), then copy back: the buffers keep their
// addresses, so numpy views stay valid. Eight-byte values, moved as doubles.
template <class T>
void permute_rows(std::vector<T>& data, const std::vector<std::int32_t>& order, index_t n, int components,
                  double* scratch) {
  static_assert(sizeof(T) == sizeof(double));
  if (data.empty()) return;  // an array the integrator does not use (position_stage for Verlet)
  const std::int32_t* from = order.data();
  for (int c = 0; c < components; ++c) {
    const T* src = data.data() + c * n;
    double* dst = scratch + c * n;
    for_each(n, [=](index_t r) { dst[r] = std::bit_cast<double>(src[from[r]]); });
  }
  T* out = data.data();
  for_each(static_cast<index_t>(data.size()), [=](index_t r) { out[r] = std::bit_cast<T>(scratch[r]); });
}
}  // namespace

void ParticleStore::permute(const std::vector<std::int32_t>& order, const PermuteSkip& skip) {
  std::vector<double> own_scratch;
  double* scratch = nullptr;
  if (skip.velocity_dead) scratch = velocity.data();
  else if (skip.stages_dead && !velocity_stage.empty()) scratch = velocity_stage.data();
  else scratch = (own_scratch.resize(static_cast<std::size_t>(3 * count)), own_scratch.data());
  permute_rows(position, order, count, 3, scratch);
  if (!skip.velocity_dead) permute_rows(velocity, order, count, 3, scratch);
  if (!skip.force_dead_or_zero) permute_rows(force, order, count, 3, scratch);
  if (!skip.stages_dead)
    for (auto* v : {&position_stage, &velocity_stage}) permute_rows(*v, order, count, 3, scratch);
  if (!skip.radius_uniform) permute_rows(radius, order, count, 1, scratch);
  if (!skip.inverse_mass_uniform) permute_rows(inverse_mass, order, count, 1, scratch);
  permute_rows(id, order, count, 1, scratch);
  permute_rows(order_key, order, count, 1, scratch);
  if (!ghost.empty()) {
    const std::vector<std::uint8_t> old = ghost;
    for (index_t r = 0; r < count; ++r) ghost[static_cast<std::size_t>(r)] = old[static_cast<std::size_t>(order[static_cast<std::size_t>(r)])];
  }
  if (has_rotation()) {
    std::vector<double> wide(static_cast<std::size_t>(wall_springs * count));  // the wall springs' scratch
    permute_rows(angular_velocity, order, count, 3, scratch);
    permute_rows(wall_shear, order, count, wall_springs, wide.data());
    permute_rows(wall_roll, order, count, wall_springs, wide.data());  // empty without rolling resistance
    const std::vector<std::uint8_t> touched = wall_contacts;
    for (index_t r = 0; r < count; ++r) wall_contacts[static_cast<std::size_t>(r)] = touched[static_cast<std::size_t>(order[static_cast<std::size_t>(r)])];
    if (!skip.force_dead_or_zero) permute_rows(torque, order, count, 3, scratch);
    if (!skip.stages_dead) {
      permute_rows(angular_velocity_stage, order, count, 3, scratch);
      permute_rows(wall_shear_stage, order, count, wall_springs, wide.data());
      permute_rows(wall_roll_stage, order, count, wall_springs, wide.data());
    }
  }
  if (has_fluid()) {
    for (auto* v : {&fluid.velocity, &fluid.stress_force, &fluid.exchange_force}) permute_rows(*v, order, count, 3, scratch);
    for (auto* v : {&fluid.volume_fraction, &fluid.drag_coefficient, &fluid.drag_coefficient_now})
      permute_rows(*v, order, count, 1, scratch);
    if (fluid.polydisperse) permute_rows(fluid.mean_diameter, order, count, 1, scratch);
  }
}

std::size_t ParticleStore::memory_bytes() const {
  std::size_t bytes = 0;
  for (const auto* v : {&position, &velocity, &force, &position_stage, &velocity_stage, &radius,
                        &inverse_mass, &angular_velocity, &angular_velocity_stage, &torque, &wall_shear,
                        &wall_shear_stage, &wall_roll, &wall_roll_stage})
    bytes += v->capacity() * sizeof(double);
  for (const auto* v : {&fluid.velocity, &fluid.volume_fraction, &fluid.stress_force, &fluid.exchange_force,
                        &fluid.drag_coefficient, &fluid.drag_coefficient_now, &fluid.mean_diameter})
    bytes += v->capacity() * sizeof(double);
  return bytes + (id.capacity() + order_key.capacity()) * sizeof(std::int64_t) + ghost.capacity() +
         wall_contacts.capacity();
}

}  // namespace fluidbed
