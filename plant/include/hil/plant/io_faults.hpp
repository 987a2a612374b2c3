// I/O faults (bridge/faults.hpp, layer io) on the plant's sensor and valve models: what a broken
// sensor or a jammed valve does to the signals the ECU receives and to the valve's spool. Applied
// by the executive in every mode (the same code offline, in lockstep and in real time): to the
// measured signals of each sample, and to the voltage the valve map sees at each tick.
// Construction allocates; apply_* and add are real-time safe. Seeded (a stream per fault).
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "hil/bridge/faults.hpp"
#include "hil/plant/io.hpp"

namespace hil::plant {

class IoFaults {
 public:
  // Room for the faults added during a run (live faults, plant/live_faults.hpp), reserved at
  // construction.
  static constexpr std::size_t kLiveCapacity = 32;

  IoFaults(const std::vector<bridge::FaultSpec>& faults, double tick_s, std::uint64_t run_seed);

  // Adds an I/O fault during the run (times on the executive's clock), from the next sample on;
  // its random stream from the run's seed and its number. False when the room is used up.
  // Real-time safe when `fault`'s label is empty (a copy of a longer one would allocate).
  [[nodiscard]] bool add(const bridge::FaultSpec& fault) noexcept;

  // The measured signals of the sample at `now_ns` (simulated time) after the active faults.
  [[nodiscard]] MeasuredSignals apply_sensors(std::int64_t now_ns, const MeasuredSignals& m) noexcept;
  // The valve voltage at the tick at `now_ns` after a stuck or slow valve.
  [[nodiscard]] double apply_valve(std::int64_t now_ns, double valve_V) noexcept;

  [[nodiscard]] bool empty() const noexcept { return faults_.empty(); }
  [[nodiscard]] bool has_valve_faults() const noexcept { return valve_faults_; }

 private:
  struct State {
    bridge::FaultSpec spec;
    std::mt19937_64 rng;
    bool held = false;  // stuck: the value taken at the start
    double held_value = 0.0;
    bool lag_started = false;
    double lag_V = 0.0;
  };
  std::vector<State> faults_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  double tick_s_;
  std::uint64_t run_seed_;
  std::size_t added_ = 0;
  bool valve_faults_ = false;
};

}  // namespace hil::plant
