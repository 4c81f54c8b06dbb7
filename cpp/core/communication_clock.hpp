// Wall time this process spends inside the grid's MPI calls (halo fills and folds, the line
// redistributions of implicit solves, the FFT's transposes, global sums), waits for slower ranks
// included: the time in communication that the benchmarks report beside the particles' own
// exchange time (ExchangeTraffic). hypre's messages inside its solver are not counted.
#pragma once
#include <chrono>

namespace fluidbed {

inline double& grid_communication_seconds() {
  static double seconds = 0.0;
  return seconds;
}

// Adds the time from its construction to its end of scope to grid_communication_seconds().
class CommunicationTimer {
 public:
  CommunicationTimer() : start_(std::chrono::steady_clock::now()) {}
  ~CommunicationTimer() {
    grid_communication_seconds() += std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  CommunicationTimer(const CommunicationTimer&) = delete;
  CommunicationTimer& operator=(const CommunicationTimer&) = delete;

 private:
  std::chrono::steady_clock::time_point start_;
};

}  // namespace fluidbed
