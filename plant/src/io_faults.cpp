#include "hil/plant/io_faults.hpp"

#include <cmath>

#include "hil/plant/seed.hpp"

namespace hil::plant {
namespace {

using bridge::FaultKind;
using bridge::IoTarget;

double& field(MeasuredSignals& m, IoTarget t) noexcept {
  switch (t) {
    case IoTarget::kGroundSpeed:
      return m.ground_speed_mps;
    case IoTarget::kWheelSpeed:
      return m.wheel_speed_rad_s;
    case IoTarget::kHitchPosition:
      return m.stroke_m;
    case IoTarget::kPressure:
      return m.pressure_Pa;
    case IoTarget::kDraft:
      return m.draft_N;
    case IoTarget::kEngineSpeed:
      return m.engine_speed_rpm;
    default:
      return m.engine_torque_pct;
  }
}

}  // namespace

IoFaults::IoFaults(const std::vector<bridge::FaultSpec>& faults, double tick_s, std::uint64_t run_seed)
    : tick_s_(tick_s), run_seed_(run_seed) {
  faults_.reserve(bridge::faults_of(faults, bridge::FaultLayer::kIo).size() + kLiveCapacity);
  std::uint64_t i = 0;
  for (const auto& f : faults) {
    ++i;
    if (f.layer() != bridge::FaultLayer::kIo) continue;
    faults_.push_back({f, std::mt19937_64(derive_seed(run_seed ^ (i * 0x9E3779B97F4A7C15ULL), SeedStream::kFaults))});
    valve_faults_ = valve_faults_ || f.io == IoTarget::kValve;
  }
}

bool IoFaults::add(const bridge::FaultSpec& fault) noexcept {
  if (fault.layer() != bridge::FaultLayer::kIo || added_ == kLiveCapacity) return false;
  ++added_;
  // Streams of their own: numbered past any scenario's table (read_faults numbers them from 1).
  const std::uint64_t i = (std::uint64_t{1} << 32) + added_;
  faults_.push_back(
      {fault, std::mt19937_64(derive_seed(run_seed_ ^ (i * 0x9E3779B97F4A7C15ULL), SeedStream::kFaults))});
  valve_faults_ = valve_faults_ || fault.io == IoTarget::kValve;
  return true;
}

MeasuredSignals IoFaults::apply_sensors(std::int64_t now_ns, const MeasuredSignals& in) noexcept {
  MeasuredSignals m = in;
  for (auto& s : faults_) {
    const auto& f = s.spec;
    if (f.io == IoTarget::kValve) continue;
    if (!f.active(now_ns)) {
      s.held = false;
      continue;
    }
    double& v = field(m, f.io);
    switch (f.kind) {
      case FaultKind::kStuck:
        if (!s.held) {
          s.held = true;
          s.held_value = f.hold ? v : f.value;
        }
        v = s.held_value;
        break;
      case FaultKind::kOffset:
        v += f.value;
        break;
      case FaultKind::kGain:
        v *= f.value;
        break;
      case FaultKind::kNoise:
        v += f.value * normal_(s.rng);
        break;
      case FaultKind::kDropout:
        // A pulse input without pulses reports no measurement; an analogue input reads 0.
        v = 0.0;
        if (f.io == IoTarget::kGroundSpeed) m.ground_speed_valid = false;
        if (f.io == IoTarget::kWheelSpeed) m.wheel_speed_valid = false;
        break;
      default:
        break;
    }
  }
  return m;
}

double IoFaults::apply_valve(std::int64_t now_ns, double valve_V) noexcept {
  double v = valve_V;
  for (auto& s : faults_) {
    const auto& f = s.spec;
    if (f.io != IoTarget::kValve) continue;
    if (f.kind == FaultKind::kValveSlow) {
      // The lag runs from the fault's start on and hands back once it ends.
      if (!f.active(now_ns)) {
        s.lag_started = false;
        continue;
      }
      if (!s.lag_started) {
        s.lag_started = true;
        s.lag_V = v;
      }
      s.lag_V += (v - s.lag_V) * (1.0 - std::exp(-tick_s_ / f.time_constant_s));
      v = s.lag_V;
    } else {  // stuck: the spool stays where it was when the fault started
      if (!f.active(now_ns)) {
        s.held = false;
        continue;
      }
      if (!s.held) {
        s.held = true;
        s.held_value = v;
      }
      v = s.held_value;
    }
  }
  return v;
}

}  // namespace hil::plant
