// The only code that links SUNDIALS CVODE. Advances the plant tick by tick: BDF, dense direct linear
// solver, our own difference-quotient Jacobian. CVODE stops only where the input may change: at
// the tick up to which the caller promises to hold the valve voltage (hold_until; by default the
// next tick, so every tick is a stop), at the soil signal's breakpoints (re-initialised there) and
// at the end of a step_ticks() call that holds the input; between stops it takes the steps the
// dynamics need and the state at each tick comes from its interpolating polynomial (dense
// output). A voltage that changes before the promised tick (a broken promise) is still exact: the
// integrator restarts at the present tick from the interpolated state (counted, input_restarts).
// All SUNDIALS objects are created once in the constructor; stepping allocates nothing and never
// throws.
#pragma once

#include <array>
#include <cstdint>
#include <memory>

#include "hil/plant/integrator_settings.hpp"
#include "hil/plant/model.hpp"
#include "hil/plant/signal.hpp"

namespace hil::plant {

struct WorkCounters {
  std::int64_t steps = 0;
  std::int64_t rhs_evals = 0;  // including those for the difference-quotient Jacobian
  std::int64_t jacobian_evals = 0;
  std::int64_t reinits = 0;
  std::int64_t input_restarts = 0;  // re-initialisations because a held input changed early
  WorkCounters& operator+=(const WorkCounters& o) noexcept {
    steps += o.steps;
    rhs_evals += o.rhs_evals;
    jacobian_evals += o.jacobian_evals;
    reinits += o.reinits;
    input_restarts += o.input_restarts;
    return *this;
  }
};

enum class StepStatus : int {
  kOk = 0,
  kTooMuchWork = 1,    // the per-tick bound on internal steps was hit
  kSolverFailure = 2,  // CVODE error or convergence failure; state left at the last good point
};

const char* to_string(StepStatus s) noexcept;

class PlantIntegrator {
 public:
  // `plant`, `soil` and `cone_index` (the factor on the cone index) must outlive the integrator.
  // Throws std::runtime_error if SUNDIALS set-up fails or the settings are invalid.
  PlantIntegrator(const TractorPlant& plant, const Signal& soil, const Signal& cone_index,
                  const IntegratorSettings& settings, const State& x0, double valve_voltage_V);
  ~PlantIntegrator();
  PlantIntegrator(const PlantIntegrator&) = delete;
  PlantIntegrator& operator=(const PlantIntegrator&) = delete;

  // Zero-order hold of the valve command from the present tick on.
  void set_valve_voltage(double voltage_V) noexcept;
  // A promise: the valve voltage stays as it is at least until `tick` (exclusive), so CVODE may
  // integrate up to that tick without stopping. Kept until the voltage changes or the tick is
  // reached; a value at or below the present tick + 1 means "no promise" (a stop every tick).
  void hold_until(std::int64_t tick) noexcept { hold_until_tick_ = tick; }
  // Advance one tick. Real-time safe.
  [[nodiscard]] StepStatus step_tick() noexcept { return step_ticks(1); }
  // Advance `n` >= 1 ticks in one go with the input held (the real-time loop's skipped ticks);
  // the bound on internal steps scales with n. Real-time safe.
  [[nodiscard]] StepStatus step_ticks(std::int64_t n) noexcept;

  double time_s() const noexcept { return static_cast<double>(tick_) * settings_.tick_s; }
  std::int64_t tick() const noexcept { return tick_; }
  const State& state() const noexcept { return x_; }
  double valve_voltage_V() const noexcept { return valve_voltage_V_; }
  double soil_k_N_per_m2() const noexcept;
  double cone_index_factor() const noexcept;
  PlantOutputs outputs() const noexcept;
  [[nodiscard]] SensedSignals sensed() const noexcept;
  const WorkCounters& last_tick_work() const noexcept { return last_; }
  const WorkCounters& total_work() const noexcept { return total_; }
  const IntegratorSettings& settings() const noexcept { return settings_; }
  const TractorPlant& model() const noexcept { return plant_; }

  // Called by the CVODE right-hand side trampoline.
  int rhs(double t, const double* y, double* ydot) const noexcept;
  // Called by the CVODE Jacobian trampoline: forward differences, column-major output.
  int jacobian(double t, const double* y, const double* fy, double* jac_col_major, double* y_work,
               double* f_work) const noexcept;

 private:
  void reinit(double t) noexcept;
  // The first time > t_s where an input signal (soil, cone index) jumps or kinks.
  [[nodiscard]] double next_breakpoint(double t_s) const noexcept;
  [[nodiscard]] double integrated_to_s() const noexcept;
  void set_step_bound(std::int64_t ticks) noexcept;
  std::int64_t new_steps() noexcept;  // CVODE steps since the last call

  struct Sundials;
  const TractorPlant& plant_;
  const Signal& soil_;
  const Signal& cone_;
  IntegratorSettings settings_;
  std::unique_ptr<Sundials> s_;
  State x_;
  std::int64_t tick_ = 0;
  double valve_voltage_V_;
  bool reinit_pending_ = false;
  WorkCounters last_{}, total_{};
  std::int64_t reinits_ = 0;
  State typical_;
  mutable std::int64_t rhs_evals_ = 0;       // ours, not reset by CVodeReInit (CVODE's are)
  mutable std::int64_t jacobian_evals_ = 0;  // (the Jacobian's RHS evaluations included in rhs_evals_)
  std::int64_t cvode_steps_seen_ = 0;        // CVODE's step counter at the last look
  StepStatus status_ = StepStatus::kOk;
  std::int64_t step_bound_ticks_ = 1;  // ticks the current CVODE step bound is set for
  std::int64_t hold_until_tick_ = 0;   // the input stays unchanged before this tick
  std::int64_t input_restarts_ = 0, input_restarts_reported_ = 0;
};

}  // namespace hil::plant
