// The benchmark's key performance indicators of one run (docs/metrics.md, "Benchmark KPIs"):
// tracking, step response, the hitch's work, the valve's wear, the field outcome, safety. Every
// one is a function of the run's records and counters only, so the same run gives the same bits
// wherever it ran; the controller's step time (compute) is measured and varies, and is kept apart.
#pragma once

#include <array>
#include <span>
#include <string_view>

#include "hil/bridge/telemetry.hpp"
#include "hil/tools/metrics.hpp"

namespace hil::tools {

// The KPIs in the order of every table and file. `higher_better`: the field outcome (drawbar
// power, tractive efficiency); every other one is better lower.
enum class Kpi : int {
  kMad,
  kRms,
  kMaxDev,
  kItae,
  kResponseTime,
  kSettlingTime,
  kOvershoot,
  kDepthRange,
  kDraftRange,
  kValveTotalVariation,
  kValveReversals,
  kValveAtRails,
  kDrawbarPower,
  kTractiveEfficiency,
  kTravelReduction,
  kSafeTime,
  kNeutralPeriods,
  kCount
};
inline constexpr int kKpiCount = static_cast<int>(Kpi::kCount);

struct KpiInfo {
  std::string_view key;   // in score.json and the suite's [score] tables
  std::string_view unit;  // as printed
  bool higher_better;
  std::string_view what;
};
[[nodiscard]] const KpiInfo& kpi_info(Kpi k) noexcept;
[[nodiscard]] inline const KpiInfo& kpi_info(int k) noexcept { return kpi_info(static_cast<Kpi>(k)); }

struct KpiSettings {
  double valve_min_V = 0.0, valve_max_V = 5.0;  // the valve's command range: its rails
  double rail_margin_V = 0.01;                  // within this of a rail counts as at it
  double reversal_hysteresis_V = 0.05;          // a reversal: this far back from the last extreme
  double period_s = 0.01;                       // the control period (the records' spacing)
};

using KpiValues = std::array<double, kKpiCount>;  // NaN where a KPI is undefined (no edge)

// `series`: the plant's records, one per control period; `m`: compute_metrics over them (its
// edges give the ITAE's segments); `ecu_periods_in_safe`: the ECU's count.
[[nodiscard]] KpiValues compute_kpis(std::span<const hil_lcm::plant_state_t> series, const Metrics& m,
                                     std::uint64_t ecu_periods_in_safe, const KpiSettings& settings);

}  // namespace hil::tools
