#include "hil/ecu/node.hpp"

#include <cmath>

#include "hil/bridge/frame_codec.hpp"
#include "hil/ecu/params.hpp"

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

EcuNode::EcuNode(bridge::CanBus& bus, const std::array<SlipController*, 3>& controllers,
                 const EcuNodeSettings& settings, std::int64_t start_ns)
    : bus_(bus),
      controllers_(controllers),
      settings_(settings),
      checker_(rx_configs(settings), start_ns),
      inputs_(settings.inputs),
      selected_(settings.controller_initial),
      target_(settings.target_slip_initial),
      enabled_(settings.enabled_initial),
      last_valve_V_(settings.neutral_V) {}

SlipController* EcuNode::active() const noexcept {
  const auto i = static_cast<std::size_t>(selected_);
  return i < controllers_.size() ? controllers_[i] : nullptr;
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
  if (bridge::receive_checked(checker_, fr, now_ns, m) != RxStatus::kOk || !db::is_known(m.controller_select)) {
    ++counters_.host_commands_rejected;
    return;
  }
  ++counters_.host_commands;
  target_ = f(m.target_slip);
  if (m.controller_select != selected_ || m.enable != enabled_) controller_needs_reset_ = true;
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
  const ParamInfo* info = find_param(req.param_id);
  if (info == nullptr) {
    ack.param_status = db::ParamStatus::kUnknownId;
  } else if (write && !in_range(*info, v)) {
    ack.param_status = db::ParamStatus::kOutOfRange;  // the value in effect is answered
  }
  const bool apply = write && ack.param_status == db::ParamStatus::kAccepted;
  switch (info != nullptr ? info->id : ParamId{}) {
    case ParamId::kTargetSlip:
      if (apply) target_ = v;
      ack.param_value = target_;
      break;
    case ParamId::kEnable:
      if (apply) {
        const bool en = v != 0.0f;
        if (en != enabled_) controller_needs_reset_ = true;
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
        controller_needs_reset_ = true;
      }
      ack.param_value = static_cast<float>(static_cast<std::uint8_t>(selected_));
      break;
    }
    default:
      if (info != nullptr) {
        // A controller gain: the controller's live value, changed between two periods.
        SlipController* c = info->owner < controllers_.size() ? controllers_[info->owner] : nullptr;
        float* gain = c != nullptr ? c->tunable(info->id) : nullptr;
        if (gain == nullptr) {
          ack.param_status = db::ParamStatus::kUnknownId;  // that controller is not built in this ECU
        } else {
          if (apply) *gain = v;
          ack.param_value = *gain;
        }
      }
      break;
  }
  bridge::CanFrame out{};
  (void)bridge::encode_frame(ack, ack_counter_.next(), out);
  send(out);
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
  if (checker_.valid(db::SpeedSensors::kId) && (!raw_.ground_speed_valid || !raw_.wheel_speed_valid)) {
    faults |= Bit::kSensorInvalid;
    sensors_valid = false;
  }
  // The inputs are processed every period (the slip filter runs on), controlling or not.
  const SensorSignals& signals = inputs_.update(raw_);
  SlipController* ctrl = active();
  const auto previous = state_;
  if (!sensors_valid) {
    state_ = state_ == db::EcuState::kInit ? db::EcuState::kInit : db::EcuState::kSafe;
  } else {
    state_ = db::EcuState::kRun;
  }
  if (state_ == db::EcuState::kSafe && previous != db::EcuState::kSafe) ++counters_.safe_entries;
  if (state_ == db::EcuState::kSafe) ++counters_.periods_in_safe;
  float u = settings_.neutral_V;
  if (state_ == db::EcuState::kRun && enabled_ && ctrl != nullptr) {
    if (controller_needs_reset_ || previous != db::EcuState::kRun) {
      ctrl->reset();
      controller_needs_reset_ = false;
    }
    u = ctrl->update(signals, target_);
    telemetry_ = ctrl->telemetry();
  } else {
    controller_needs_reset_ = true;
    telemetry_ = {};
    telemetry_.valve_V = u;
  }
  if (!std::isfinite(u)) u = settings_.neutral_V;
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
  m.error = telemetry_.error;
  m.sliding_variable = telemetry_.sliding_variable;
  m.kp = telemetry_.kp;
  m.ki = telemetry_.ki;
  m.kd = telemetry_.kd;
  m.command = telemetry_.command;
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
