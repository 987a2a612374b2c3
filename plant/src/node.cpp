#include "hil/plant/node.hpp"

#include <array>
#include <cmath>

#include "hil/bridge/frame_codec.hpp"

namespace hil::plant {
namespace {

std::array<bridge::e2e::RxConfig, 1> command_rx(const PlantNodeSettings& s) {
  bridge::e2e::LeakyBucketConfig bucket{};
  bucket.recovery_frames = s.recovery_frames;
  return {bridge::e2e::rx_config_for<bridge::db::ValveCommand>(s.command_timeout_ns, 1, bucket)};
}

}  // namespace

PlantNode::PlantNode(PlantIntegrator& integrator, bridge::CanBus& bus, const PlantNodeSettings& settings,
                     std::int64_t start_ns)
    : integ_(integrator),
      bus_(bus),
      settings_(settings),
      checker_(command_rx(settings), start_ns),
      command_V_(integrator.valve_voltage_V()) {}

bool PlantNode::receive(std::int64_t now_ns, int answering) noexcept {
  bool answered = false;
  bridge::CanFrame frame{};
  bridge::RxTimestamp ts{};
  while (bus_.receive(frame, ts) == bridge::BusStatus::kOk) {
    if (frame.id != bridge::db::ValveCommand::kId) {
      ++counters_.foreign_frames;
      continue;
    }
    const auto status = checker_.check(frame, now_ns);
    bridge::db::ValveCommand cmd;
    const auto decoded = bridge::decode_frame(frame, cmd);
    if (status != bridge::e2e::RxStatus::kOk || decoded.status != bridge::codec::DecodeStatus::kOk ||
        decoded.out_of_range_signals != 0 || !std::isfinite(cmd.valve_voltage_V)) {
      ++counters_.commands_rejected;
      continue;
    }
    // An intact command answers its period even while the channel is still in its recovery run
    // (it is then not applied yet).
    if (answering >= 0 && cmd.sensor_counter_echo == answering) answered = true;
    if (!checker_.valid(frame.id)) continue;
    command_V_ = cmd.valve_voltage_V;
    last_echo_ = cmd.sensor_counter_echo;
    ++counters_.commands_applied;
  }
  return answered;
}

void PlantNode::apply(std::int64_t now_ns) noexcept {
  checker_.supervise(now_ns);
  forced_neutral_ = !checker_.valid(bridge::db::ValveCommand::kId);
  const double neutral = integ_.model().params().valve.neutral_V;
  integ_.set_valve_voltage(forced_neutral_ ? neutral : command_V_);
  if (forced_neutral_) ++counters_.neutral_ticks;
}

StepStatus PlantNode::step() noexcept {
  const StepStatus s = integ_.step_tick();
  last_step_failed_ = s != StepStatus::kOk;
  if (last_step_failed_) ++counters_.integrator_failures;
  return s;
}

bool PlantNode::sensor_due() const noexcept { return integ_.tick() % settings_.sensor_period_ticks == 0; }

std::uint8_t PlantNode::send_sensors() noexcept {
  namespace db = bridge::db;
  const PlantOutputs o = integ_.outputs();
  const auto send = [&](const auto& msg, bridge::e2e::AliveCounter& counter) {
    bridge::CanFrame f{};
    bridge::encode_frame(msg, counter.next(), f);
    if (bus_.send(f) == bridge::BusStatus::kOk) {
      ++counters_.sensor_frames_sent;
    } else {
      ++counters_.sensor_frames_dropped;
    }
  };
  db::WheelSlip slip;
  slip.slip = o.slip;
  slip.ground_speed_mps = o.ground_speed_mps;
  slip.theoretical_speed_mps = o.theoretical_speed_mps;
  const std::uint8_t echo = slip_counter_.peek();
  send(slip, slip_counter_);
  db::Hitch hitch;
  hitch.tillage_depth_m = o.depth_m;
  hitch.piston_stroke_m = o.stroke_m;
  hitch.cylinder_pressure_Pa = o.pressure_Pa;
  send(hitch, hitch_counter_);
  db::SoilForces forces;
  forces.draft_force_N = o.draft_N;
  forces.vertical_force_N = o.vertical_force_N;
  forces.drive_force_N = o.drive_force_N;
  send(forces, forces_counter_);
  db::AxleLoads loads;
  loads.rear_axle_load_N = o.rear_axle_load_N;
  loads.front_axle_load_N = o.front_axle_load_N;
  using Bit = db::AxleLoads::PlantFlagsBit;
  std::uint8_t flags = 0;
  if (forced_neutral_) flags |= Bit::kValveForcedNeutral;
  if (o.front_wheels_unloaded) flags |= Bit::kFrontWheelsUnloaded;
  if (last_step_failed_) flags |= Bit::kIntegratorFault;
  if (o.end_stop_force_N != 0.0) flags |= Bit::kEndStopContact;
  loads.plant_flags = flags;
  send(loads, loads_counter_);
  return echo;
}

hil_lcm::plant_state_t PlantNode::telemetry_sample(double target_slip) const noexcept {
  const PlantOutputs o = integ_.outputs();
  hil_lcm::plant_state_t m{};
  const double t = integ_.time_s();
  m.utime = static_cast<std::int64_t>(t * 1e6 + 0.5);
  m.tick = integ_.tick();
  m.t_s = t;
  m.slip = o.slip;
  m.target_slip = target_slip;
  m.ground_speed_mps = o.ground_speed_mps;
  m.theoretical_speed_mps = o.theoretical_speed_mps;
  m.engine_speed_rad_s = o.engine_speed_rad_s;
  m.depth_m = o.depth_m;
  m.stroke_m = o.stroke_m;
  m.piston_velocity_mps = o.piston_velocity_mps;
  m.pressure_Pa = o.pressure_Pa;
  m.valve_ratio = o.valve_ratio;
  m.valve_flow_m3_s = o.valve_flow_m3_s;
  m.valve_V = integ_.valve_voltage_V();
  m.soil_k_N_per_m2 = integ_.soil_k_N_per_m2();
  m.draft_N = o.draft_N;
  m.vertical_force_N = o.vertical_force_N;
  m.drive_force_N = o.drive_force_N;
  m.rear_rolling_resistance_N = o.rear_rolling_resistance_N;
  m.front_rolling_resistance_N = o.front_rolling_resistance_N;
  m.rear_axle_load_N = o.rear_axle_load_N;
  m.front_axle_load_N = o.front_axle_load_N;
  m.engine_torque_Nm = o.engine_torque_Nm;
  m.tractive_efficiency = o.tractive_efficiency;
  m.drawbar_power_W = o.drawbar_power_W;
  m.rear_axle_drop_m = o.rear_axle_drop_m;
  m.front_axle_drop_m = o.front_axle_drop_m;
  m.valve_forced_neutral = forced_neutral_ ? 1 : 0;
  m.front_wheels_unloaded = o.front_wheels_unloaded ? 1 : 0;
  return m;
}

hil_lcm::rt_stats_t PlantNode::work_sample(const WorkCounters& since) const noexcept {
  const WorkCounters& w = integ_.total_work();
  hil_lcm::rt_stats_t st{};
  st.utime = static_cast<std::int64_t>(integ_.time_s() * 1e6 + 0.5);
  st.source = 0;
  st.ticks = integ_.tick();
  st.cvode_steps = static_cast<std::int32_t>(w.steps - since.steps);
  st.cvode_rhs_evals = static_cast<std::int32_t>(w.rhs_evals - since.rhs_evals);
  st.cvode_jacobian_evals = static_cast<std::int32_t>(w.jacobian_evals - since.jacobian_evals);
  return st;
}

}  // namespace hil::plant
