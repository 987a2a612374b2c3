#include "hil/ecu/node.hpp"

#include <algorithm>
#include <climits>
#include <cmath>

#include "hil/bridge/frame_codec.hpp"
#include "hil/ecu/params.hpp"
#include "hil/runtime/clock.hpp"

namespace hil::ecu {
namespace {

namespace db = bridge::db;
using bridge::e2e::RxStatus;

// Host frames are event-driven: no timeout (a day), any counter step accepted.
constexpr std::int64_t kEventTimeout_ns = 86'400'000'000'000;

std::array<bridge::e2e::RxConfig, 5> rx_configs(const EcuNodeSettings& s) {
  bridge::e2e::LeakyBucketConfig bucket{};
  bucket.recovery_frames = s.recovery_frames;
  bridge::e2e::LeakyBucketConfig host_bucket{};
  host_bucket.recovery_frames = 1;
  return {bridge::e2e::rx_config_for<db::SpeedSensors>(s.sensor_timeout_ns, 1, bucket),
          bridge::e2e::rx_config_for<db::HitchSensors>(s.sensor_timeout_ns, 1, bucket),
          bridge::e2e::rx_config_for<db::EngineStatus>(s.sensor_timeout_ns, 1, bucket),
          bridge::e2e::rx_config_for<db::HostCommand>(kEventTimeout_ns, 15, host_bucket),
          bridge::e2e::rx_config_for<db::ParamSet>(kEventTimeout_ns, 15, host_bucket)};
}

// The sensor frames the ECU needs for control.
constexpr std::array<std::uint32_t, 3> kSensorIds = {db::SpeedSensors::kId, db::HitchSensors::kId,
                                                     db::EngineStatus::kId};

float f(double v) { return static_cast<float>(v); }

}  // namespace

EcuNode::EcuNode(bridge::CanBus& bus, const std::array<ControllerInstance*, kControllerSlots>& controllers,
                 const ParamTable& params, const EcuNodeSettings& settings, std::int64_t start_ns)
    : bus_(bus),
      controllers_(controllers),
      params_(params),
      settings_(settings),
      checker_(rx_configs(settings), start_ns),
      inputs_(settings.inputs),
      selected_(settings.controller_initial),
      target_(settings.target_slip_initial),
      enabled_(settings.enabled_initial),
      last_valve_V_(settings.neutral_V) {}

ControllerInstance* EcuNode::active() const noexcept {
  const auto i = static_cast<std::size_t>(selected_);
  return i < controllers_.size() ? controllers_[i] : nullptr;
}

void EcuNode::clear_controller_fault() noexcept {
  fault_cause_ = ControllerFaultCause::kNone;
  controller_needs_reset_ = true;
}

void EcuNode::send(const bridge::CanFrame& fr) noexcept {
  if (bus_.send(fr) != bridge::BusStatus::kOk) ++counters_.tx_dropped;
}

// The one decode path of the four sensor frames: E2E and content check, then `apply` the values.
template <class Msg, class Apply>
void EcuNode::handle_sensor(const bridge::CanFrame& fr, std::int64_t now_ns, Apply&& apply) noexcept {
  Msg m;
  const RxStatus st = bridge::receive_checked(checker_, fr, now_ns, m);
  if (st != RxStatus::kOk) {
    ++counters_.sensor_frames_rejected;
    if (st == RxStatus::kOutOfRange) ++counters_.sensor_frames_out_of_range;
    return;
  }
  apply(m);
  ++counters_.sensor_frames_ok;
}

void EcuNode::handle(const bridge::CanFrame& fr, std::int64_t now_ns) noexcept {
  switch (fr.id) {
    case db::HostCommand::kId:
      handle_host(fr, now_ns);
      break;
    case db::ParamSet::kId:
      handle_param(fr, now_ns);
      break;
    case db::SpeedSensors::kId:
      handle_sensor<db::SpeedSensors>(fr, now_ns, [this](const db::SpeedSensors& m) {
        raw_.ground_speed_mps = f(m.ground_speed_mps);
        raw_.wheel_speed_rad_s = f(m.wheel_speed_radps);
        raw_.ground_speed_valid = m.ground_speed_valid;
        raw_.wheel_speed_valid = m.wheel_speed_valid;
        slip_counter_ = m.alive_counter;
      });
      break;
    case db::HitchSensors::kId:
      handle_sensor<db::HitchSensors>(fr, now_ns, [this](const db::HitchSensors& m) {
        raw_.stroke_m = f(m.hitch_position_m);
        raw_.pressure_Pa = f(m.cylinder_pressure_Pa);
        raw_.draft_N = f(m.draft_force_N);
      });
      break;
    case db::EngineStatus::kId:
      handle_sensor<db::EngineStatus>(fr, now_ns, [this](const db::EngineStatus& m) {
        raw_.engine_speed_rpm = f(m.engine_speed_rpm);
        raw_.engine_torque_pct = f(m.actual_torque_pct);
      });
      break;
    default:
      break;  // our own or other nodes' frames
  }
}

void EcuNode::receive(std::int64_t now_ns) noexcept {
  bridge::CanFrame fr{};
  bridge::RxTimestamp ts{};
  while (bus_.receive(fr, ts) == bridge::BusStatus::kOk) handle(fr, now_ns);
}

void EcuNode::handle_host(const bridge::CanFrame& fr, std::int64_t now_ns) noexcept {
  db::HostCommand m;
  if (bridge::receive_checked(checker_, fr, now_ns, m) != RxStatus::kOk || !db::is_known(m.controller_select) ||
      controllers_[static_cast<std::size_t>(m.controller_select)] == nullptr) {
    ++counters_.host_commands_rejected;
    return;
  }
  ++counters_.host_commands;
  target_ = f(m.target_slip);
  if (m.controller_select != selected_ || m.enable != enabled_) controller_needs_reset_ = true;
  // A new controller, or control enabled again: the operator's acknowledgement of a ControllerFault.
  if (m.controller_select != selected_ || (m.enable && !enabled_)) clear_controller_fault();
  selected_ = m.controller_select;
  enabled_ = m.enable;
}

void EcuNode::handle_param(const bridge::CanFrame& fr, std::int64_t now_ns) noexcept {
  db::ParamSet req;
  if (bridge::receive_checked(checker_, fr, now_ns, req) != RxStatus::kOk) return;
  ++counters_.param_requests;
  db::ParamAck ack;
  ack.param_id = req.param_id;
  ack.param_status = db::ParamStatus::kAccepted;
  const bool write = req.param_operation == db::ParamOperation::kWrite;
  const float v = req.param_value;
  const ParamInfo* info = params_.find(req.param_id);
  if (info == nullptr) {
    ack.param_status = db::ParamStatus::kUnknownId;
  } else if (write && !info->live) {
    ack.param_status = db::ParamStatus::kReadOnly;  // set at configure time (ecu.toml) only
  } else if (write && !in_range(*info, v)) {
    ack.param_status = db::ParamStatus::kOutOfRange;  // the value in effect is answered
  }
  const bool apply = write && ack.param_status == db::ParamStatus::kAccepted;
  switch (info != nullptr && info->owner == kNodeOwner ? static_cast<ParamId>(info->id) : ParamId{}) {
    case ParamId::kTargetSlip:
      if (apply) target_ = v;
      ack.param_value = target_;
      break;
    case ParamId::kEnable:
      if (apply) {
        const bool en = v != 0.0f;
        if (en != enabled_) controller_needs_reset_ = true;
        if (en && !enabled_) clear_controller_fault();
        enabled_ = en;
      }
      ack.param_value = enabled_ ? 1.0f : 0.0f;
      break;
    case ParamId::kControllerSelect: {
      // A controller number is a whole number (1.5 is out of range, not truncated).
      const bool whole = std::floor(v) == v;
      const auto id = static_cast<db::ControllerId>(whole && apply ? static_cast<std::uint8_t>(v) : std::uint8_t{0xFF});
      if (apply && (!db::is_known(id) || controllers_[static_cast<std::size_t>(id)] == nullptr)) {
        ack.param_status = db::ParamStatus::kOutOfRange;
      } else if (apply && id != selected_) {
        selected_ = id;
        clear_controller_fault();
      }
      ack.param_value = static_cast<float>(static_cast<std::uint8_t>(selected_));
      break;
    }
    default:
      if (info != nullptr) {
        // A controller's parameter: its value in effect, a live one changed between two periods.
        ControllerInstance* c = info->owner < controllers_.size() ? controllers_[info->owner] : nullptr;
        double now = 0.0;
        if (c == nullptr || !c->get(info->index, now)) {
          ack.param_status = db::ParamStatus::kUnknownId;  // that controller is not built in this ECU
        } else {
          if (apply && (!c->set(info->index, static_cast<double>(v)) || !c->get(info->index, now))) {
            ack.param_status = db::ParamStatus::kOutOfRange;  // the controller refused the value
          }
          ack.param_value = static_cast<float>(now);
        }
      }
      break;
  }
  bridge::CanFrame out{};
  (void)bridge::encode_frame(ack, ack_counter_.next(), out);
  send(out);
}

namespace {
constexpr int kFirstOctave = 6;  // 64 ns
int step_time_bin(std::int64_t ns) noexcept {
  if (ns < (std::int64_t{1} << kFirstOctave)) return 0;
  const auto v = static_cast<std::uint64_t>(ns);
  const int octave = 63 - __builtin_clzll(v);
  const int sub = static_cast<int>((v >> (octave - 3)) & 7U);
  return std::min(ControllerStepTiming::kBins - 1, 8 * (octave - kFirstOctave) + sub);
}
}  // namespace

void ControllerStepTiming::add(std::int64_t ns) noexcept {
  last_ns = ns;
  max_ns = std::max(max_ns, ns);
  total_ns += ns;
  ++steps;
  ++histogram[static_cast<std::size_t>(step_time_bin(ns))];
}

double ControllerStepTiming::percentile_ns(double p) const noexcept {
  if (steps == 0) return 0.0;
  const double rank = std::clamp(p, 0.0, 100.0) / 100.0 * static_cast<double>(steps);
  std::uint64_t seen = 0;
  for (int b = 0; b < kBins; ++b) {
    seen += histogram[static_cast<std::size_t>(b)];
    if (static_cast<double>(seen) >= rank && histogram[static_cast<std::size_t>(b)] > 0) {
      if (b == kBins - 1) return static_cast<double>(max_ns);
      const int octave = kFirstOctave + b / 8;
      const int sub = b % 8;
      return std::min(static_cast<double>(max_ns), std::ldexp(8.0 + sub + 1.0, octave - 3));
    }
  }
  return static_cast<double>(max_ns);
}

void EcuNode::run_period(std::int64_t now_ns, std::uint8_t echo) noexcept {
  ++counters_.periods;
  checker_.supervise(now_ns);
  bool sensors_valid = true;
  for (const auto id : kSensorIds) sensors_valid = sensors_valid && checker_.valid(id);
  std::uint8_t faults = 0;
  using Bit = db::EcuStatus::FaultFlagsBit;
  for (const auto id : kSensorIds) {
    const auto st = checker_.last_status(id);
    if (st == RxStatus::kTimeout) faults |= Bit::kSensorTimeout;
    if (st == RxStatus::kCrcError) faults |= Bit::kCrcError;
    if (st == RxStatus::kRepeated || st == RxStatus::kCounterJump) faults |= Bit::kCounterError;
    if (st == RxStatus::kOutOfRange) faults |= Bit::kSignalOutOfRange;
    if (!checker_.valid(id)) faults |= Bit::kSensorInvalid;
  }
  // A speed sensor that reports no measurement (the radar's or the wheel's valid bit clear): slip
  // cannot be computed, the ECU does not control on it.
  const bool speed_frames_valid = checker_.valid(db::SpeedSensors::kId);
  const bool speeds_measured = raw_.ground_speed_valid && raw_.wheel_speed_valid;
  if (speed_frames_valid && !speeds_measured) {
    faults |= Bit::kSensorInvalid;
    sensors_valid = false;
  }
  // The inputs are processed every period, controlling or not: the slip filter runs on valid
  // speeds, holds without them and starts afresh from the first valid ones (inputs.hpp).
  const SensorSignals& signals = inputs_.update(raw_, speed_frames_valid && speeds_measured);
  ControllerInstance* ctrl = active();
  const auto previous = state_;
  if (!sensors_valid) {
    state_ = state_ == db::EcuState::kInit ? db::EcuState::kInit : db::EcuState::kSafe;
  } else {
    state_ = fault_cause_ != ControllerFaultCause::kNone ? db::EcuState::kSafe : db::EcuState::kRun;
  }
  if (state_ == db::EcuState::kSafe && previous != db::EcuState::kSafe) ++counters_.safe_entries;
  if (state_ == db::EcuState::kSafe) ++counters_.periods_in_safe;
  float u = settings_.neutral_V;
  if (state_ == db::EcuState::kRun && enabled_ && ctrl != nullptr) {
    if (controller_needs_reset_ || previous != db::EcuState::kRun) {
      ctrl->reset();
      controller_needs_reset_ = false;
      over_budget_streak_ = 0;
    }
    hil_controller_inputs& in = step_in_;
    in.time_s = static_cast<double>(now_ns) * 1e-9;
    in.period_s = static_cast<float>(static_cast<double>(settings_.period_ns) * 1e-9);
    in.target_slip = target_;
    in.ecu_state = static_cast<std::int32_t>(state_);
    in.period = static_cast<std::uint32_t>(counters_.periods);
    in.slip = signals.slip;
    in.ground_speed_mps = signals.ground_speed_mps;
    in.theoretical_speed_mps = signals.theoretical_speed_mps;
    in.depth_m = signals.depth_m;
    in.stroke_m = signals.stroke_m;
    in.pressure_Pa = signals.pressure_Pa;
    in.draft_N = signals.draft_N;
    in.vertical_force_N = signals.vertical_force_N;
    in.drive_force_N = signals.drive_force_N;
    in.rear_axle_load_N = signals.rear_axle_load_N;
    in.front_axle_load_N = signals.front_axle_load_N;
    const std::int64_t t0 = runtime::thread_cpu_ns();
    const std::int32_t rc = ctrl->step(in, outputs_);
    const std::int64_t cost = runtime::thread_cpu_ns() - t0;
    step_timing_.add(cost);
    u = outputs_.valve_V;
    ControllerFaultCause cause = ControllerFaultCause::kNone;
    if (!std::isfinite(u)) {
      cause = ControllerFaultCause::kNonFiniteOutput;
    } else if (u < settings_.valve_min_V || u > settings_.valve_max_V) {
      cause = ControllerFaultCause::kOutputOutOfRange;
    } else if (rc != 0) {
      cause = ControllerFaultCause::kStepFailed;
    } else if (cost > settings_.step_budget_ns) {
      // Over budget in kOverBudgetSteps periods in a row: one step inflated by the host (a
      // preemption of a virtual CPU counts as the thread's CPU time) is not a slow controller, and
      // a run must not depend on the machine's load.
      if (++over_budget_streak_ >= kOverBudgetSteps) cause = ControllerFaultCause::kOverBudget;
    } else {
      over_budget_streak_ = 0;
    }
    if (cause != ControllerFaultCause::kNone) {
      // The guard: this period's command is already neutral, the safe state from now on.
      fault_cause_ = cause;
      ++counters_.controller_faults;
      state_ = db::EcuState::kSafe;
      ++counters_.safe_entries;
      ++counters_.periods_in_safe;
      controller_needs_reset_ = true;
      u = settings_.neutral_V;
    }
  } else {
    controller_needs_reset_ = true;
    outputs_ = {};
  }
  last_valve_V_ = u;
  fault_flags_ = faults;

  db::ValveCommand cmd;
  cmd.valve_voltage_V = u;
  cmd.ecu_state = state_;
  cmd.sensor_counter_echo = echo;
  bridge::CanFrame fr{};
  (void)bridge::encode_frame(cmd, valve_counter_.next(), fr);
  send(fr);
  if (counters_.periods % settings_.status_every_periods == 1 || settings_.status_every_periods == 1) {
    db::EcuStatus st;
    st.controller_id = selected_;
    st.ecu_state = state_;
    st.fault_flags = faults;
    st.active_target_slip = target_;
    st.enabled = enabled_;
    st.controller_fault = fault_cause_ != ControllerFaultCause::kNone;
    (void)bridge::encode_frame(st, status_counter_.next(), fr);
    send(fr);
  }
}

hil_lcm::ecu_state_t EcuNode::telemetry_sample(std::int64_t now_ns) const noexcept {
  hil_lcm::ecu_state_t m{};
  m.utime = now_ns / 1000;
  m.period = static_cast<std::int64_t>(counters_.periods);
  m.target_slip = target_;
  const SensorSignals& s = inputs_.signals();
  m.slip = s.slip;
  m.slip_unfiltered = inputs_.unfiltered_slip();
  m.ground_speed_mps = s.ground_speed_mps;
  m.theoretical_speed_mps = s.theoretical_speed_mps;
  m.depth_estimate_m = s.depth_m;
  m.stroke_m = s.stroke_m;
  m.draft_N = s.draft_N;
  m.drive_force_estimate_N = s.drive_force_N;
  const auto& t = outputs_.telemetry;
  m.error = t[HIL_TEL_ERROR];
  m.sliding_variable = t[HIL_TEL_SLIDING];
  m.kp = t[HIL_TEL_KP];
  m.ki = t[HIL_TEL_KI];
  m.kd = t[HIL_TEL_KD];
  m.command = t[HIL_TEL_COMMAND];
  m.aux0 = t[HIL_TEL_AUX0];
  m.aux1 = t[HIL_TEL_AUX1];
  m.aux2 = t[HIL_TEL_AUX2];
  m.aux3 = t[HIL_TEL_AUX3];
  m.controller_fault = static_cast<std::int8_t>(fault_cause_);
  m.controller_faults = static_cast<std::int64_t>(counters_.controller_faults);
  m.step_time_ns = static_cast<std::int32_t>(std::min<std::int64_t>(step_timing_.last_ns, INT32_MAX));
  m.valve_V = last_valve_V_;
  m.state = static_cast<std::int8_t>(state_);
  m.controller_id = static_cast<std::int8_t>(selected_);
  m.enabled = enabled_ ? 1 : 0;
  m.fault_flags = static_cast<std::int8_t>(fault_flags_);
  m.periods_in_safe = static_cast<std::int64_t>(counters_.periods_in_safe);
  m.sensor_frames_rejected = static_cast<std::int64_t>(counters_.sensor_frames_rejected);
  m.host_commands = static_cast<std::int64_t>(counters_.host_commands);
  return m;
}

}  // namespace hil::ecu
