// Offline closed loop: plant and ECU in one process, lockstep, plant tick (1 ms) inside a control
// period (10 ms), zero-order hold on the valve command. The signals cross between the two through
// the CAN frame codec on an in-memory bus: the same nodes as the daemons.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "hil/config/ecu_config.hpp"
#include "hil/config/plant_config.hpp"
#include "hil/config/scenario.hpp"
#include "hil/bridge/telemetry.hpp"
#include "hil/ecu/node.hpp"
#include "hil/plant/steady_state.hpp"
#include "hil/plant/integrator.hpp"
#include "hil/tools/metrics.hpp"

namespace hil::tools {

struct ClosedLoopResult {
  std::string controller;
  std::string scenario;
  std::vector<RunSample> samples;     // one per control period
  std::vector<double> soil_edges, target_edges;
  plant::WorkCounters work;
  double simulated_s = 0.0;
  double cpu_s = 0.0;
  int failed_ticks = 0;
  int unanswered_periods = 0;          // lockstep periods without the ECU's matching command
  std::uint64_t ecu_periods_in_safe = 0;
  std::uint64_t plant_neutral_ticks = 0;  // command timeout / start-up recovery
};

// All three controllers of the ECU, built at start-up (selectable over the bus).
struct EcuControllers {
  EcuControllers(const config::EcuConfig& ecu, const plant::OperatingState& op);
  std::array<std::unique_ptr<ecu::SlipController>, 3> owned;
  std::array<ecu::SlipController*, 3> raw{};
};

ecu::EcuNodeSettings ecu_node_settings(const config::EcuConfig& ecu, const plant::OperatingState& op,
                                       const std::string& controller, double initial_target);

using ProgressFn = std::function<void(double fraction)>;

// `telemetry`: if given, every period's plant and ECU state, the plant's integrator work and the
// run events (start, scenario edges, end) are written to it, as plantd and ecud publish them.
ClosedLoopResult run_offline(const config::PlantConfig& plant_cfg, const config::EcuConfig& ecu_cfg,
                             const config::Scenario& scenario, const std::string& controller,
                             const ProgressFn& progress = {}, bridge::TelemetrySink* telemetry = nullptr);

// Offers each scenario edge once, as a run event, when the run reaches it.
class EdgeEvents {
 public:
  EdgeEvents(std::vector<double> edges, std::int8_t kind, const plant::Signal& signal)
      : edges_(std::move(edges)), kind_(kind), signal_(signal) {}
  // Offers the edges before `t1` not offered yet.
  void offer_until(bridge::TelemetryPublisher& p, double t1);

 private:
  std::vector<double> edges_;
  std::int8_t kind_;
  const plant::Signal& signal_;
  std::size_t next_ = 0;
};

}  // namespace hil::tools
