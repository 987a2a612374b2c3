// The bench at the control period, driven from outside: the offline closed loop of run_offline
// (same plant, sensors, latency, bus, faults, seeds and clock), where the ECU's controller is
// the caller. The ECU runs as always (validity, state machine, input processing, output checks,
// its safe state); where it would call its controller's step(), the run pauses and the caller
// gets exactly that step's inputs (hil_controller_inputs: what a C++ controller sees); step(V)
// gives the valve voltage and runs on to the controller's next step. The Python package's step
// API and its Gymnasium environment are this class.
//
// The run lives on its own stack in this thread (a ucontext fiber): no second thread, no lock;
// pausing and resuming cost two context switches (about a microsecond). The ECU's step-time
// guard is off here (the caller's time between two steps is not the controller's).
// Configure time and every call may throw (ConfigError from the files; what the run threw).
#pragma once

#include <cstdint>
#include <exception>
#include <memory>
#include <optional>

#include <hil/controller_abi.h>

#include "hil/tools/offline.hpp"

namespace hil::tools {

struct StepInfo {
  // Control periods since the previous step (1 while the ECU controls; more when it skipped its
  // controller: Init, the safe state, control disabled).
  std::int64_t periods = 0;
  bool controller_reset = false;  // the ECU reset its controller before this step (a start, after Safe)
  // The plant's truth: its record of the newest period run, the one the previous step's voltage
  // acted in (t_s one period before the inputs' time; that row of hil offline's series). Null
  // before the first period's record.
  const hil_lcm::plant_state_t* plant = nullptr;
};

class ControlStepper {
 public:
  ControlStepper(plant::PlantConfig plant_cfg, ecu::EcuConfig ecu_cfg, plant::Scenario scenario,
                 plant::Profile profile);
  ~ControlStepper();
  ControlStepper(const ControlStepper&) = delete;
  ControlStepper& operator=(const ControlStepper&) = delete;

  // Starts the run afresh with `seed` (a run in progress is ended first). Returns the inputs of
  // the controller's first step, or null if the run ended before the ECU called it.
  const hil_controller_inputs* reset(std::uint64_t seed);
  // The valve voltage of the pending step (the ECU checks it as any controller's: NaN or outside
  // its drive range is a ControllerFault, the safe state). Runs to the controller's next step;
  // null: the run ended (result() has it). Throws std::logic_error if no step is pending.
  const hil_controller_inputs* step(double valve_V);

  [[nodiscard]] bool pending() const noexcept { return state_ == State::kPaused; }
  [[nodiscard]] const StepInfo& info() const noexcept { return info_; }
  // After the run ended: the whole run as run_offline returns it (null before).
  [[nodiscard]] const OfflineRun* result() const noexcept { return result_ ? &*result_ : nullptr; }
  [[nodiscard]] const plant::Scenario& scenario() const noexcept { return scenario_; }
  [[nodiscard]] const ecu::EcuConfig& ecu_config() const noexcept { return ecu_cfg_; }
  // The calibration the ECU gives its controllers (what a controller's create() would get).
  [[nodiscard]] const hil_calibration& calibration() const noexcept { return calibration_; }

  // The run's stack and the step-api controller's calls into it (stepper.cpp).
  struct Impl;
  friend struct Impl;

 private:
  enum class State { kIdle, kPaused, kDone };
  void resume();
  void finish_run();

  plant::PlantConfig plant_cfg_;
  ecu::EcuConfig ecu_cfg_;
  plant::Scenario scenario_;
  plant::Profile profile_;
  hil_calibration calibration_{};
  std::uint64_t seed_ = 0;
  std::unique_ptr<Impl> impl_;
  State state_ = State::kIdle;
  bool stop_ = false;
  hil_controller_inputs inputs_{};
  double action_V_ = 0.0;
  std::uint32_t last_period_ = 0;
  bool reset_seen_ = false;
  StepInfo info_;
  OfflineObserver observer_;
  std::optional<OfflineRun> result_;
  std::exception_ptr error_;
};

}  // namespace hil::tools
