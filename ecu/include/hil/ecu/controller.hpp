// The ECU's slip controllers: one interface, called once per control period with the decoded
// sensor signals and the target slip, returning the valve drive voltage (0..5 V).
// Firmware-style: single precision, no heap after construction, bounded loops, never throws in
// update().
#pragma once

#include "hil/ecu/param_ids.hpp"

namespace hil::ecu {

// Sensor signals as the ECU decodes them from the bus each control period (SI units).
struct SensorSignals {
  float slip;  // 1
  float ground_speed_mps;
  float theoretical_speed_mps;  // wheel speed times rolling radius
  float depth_m;
  float stroke_m;
  float pressure_Pa;
  float draft_N;            // R_H
  float vertical_force_N;   // R_V
  float drive_force_N;      // F_K
  float rear_axle_load_N;   // Y_K
  float front_axle_load_N;  // Y_K1
};

// What a controller exposes for telemetry after each update.
struct ControllerTelemetry {
  float error;             // slip - target
  float sliding_variable;  // s (SMC), 0 for the PID types
  float kp, ki, kd;        // active gains (PID types), 0 for SMC
  float command;           // controller output before the valve output stage (V beyond the
                           // dead band for the PID types, pressure demand in Pa for SMC)
  float valve_V;           // the drive voltage returned
};

class SlipController {
 public:
  virtual ~SlipController() = default;
  // Back to the initial state (integrators, previous errors, adapted gains).
  virtual void reset() noexcept = 0;
  // One control period. Returns the valve drive voltage in [min_V, max_V].
  virtual float update(const SensorSignals& in, float target_slip) noexcept = 0;
  virtual ControllerTelemetry telemetry() const noexcept = 0;
  virtual const char* name() const noexcept = 0;
  // The live value of one of its gains (param_ids.hpp), which the node reads and writes between two
  // periods (ParamSet); nullptr if the gain is not this controller's.
  virtual float* tunable(ParamId id) noexcept {
    (void)id;
    return nullptr;
  }
};

// Output stage of the PID-type controllers: a command u in volts beyond the valve's dead band
// (u > 0 lifts, u < 0 lowers) becomes a drive voltage: lift_open_V + u, lower_open_V + u, or
// neutral_V when |u| <= zero_band_V; clamped to [min_V, max_V].
// Defaults mirror config/plant.toml [valve] (the ECU does not link the plant); zero_band_V is an
// engineering choice [E] that keeps the output at neutral while |u| is below DAC-resolution size.
// Valid stage: min_V < lower_open_V <= neutral_V <= lift_open_V < max_V, zero_band_V >= 0.
struct ValveOutputStage {
  float lift_open_V = 3.87f;   // V, lift (poppet) valve starts to open above this
  float lower_open_V = 1.73f;  // V, lower (drop) valve starts to open below this
  float neutral_V = 2.8f;      // V, inside the dead band: hold the hitch
  float min_V = 0.0f;          // V, drive range
  float max_V = 5.0f;          // V, drive range
  float zero_band_V = 0.01f;   // V, |u| at or below this gives neutral_V
};

// Real-time safe, pure. A non-finite u gives neutral_V.
float voltage_beyond_dead_band(float u_V, const ValveOutputStage& stage) noexcept;

}  // namespace hil::ecu
