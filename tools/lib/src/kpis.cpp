#include "hil/tools/kpis.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace hil::tools {

const KpiInfo& kpi_info(Kpi k) noexcept {
  static const std::array<KpiInfo, kKpiCount> table{{
      {"mad", "1", false, "mean |slip - target|"},
      {"rms", "1", false, "root mean square of slip - target"},
      {"max_dev", "1", false, "max |slip - target|"},
      {"itae", "s^2", false, "integral of (t - last edge) |slip - target| dt"},
      {"response_time_s", "s", false, "mean response time over the edges"},
      {"settling_time_s", "s", false, "mean settling time over the edges"},
      {"overshoot", "1", false, "mean overshoot over the target edges"},
      {"depth_range_cm", "cm", false, "max - min ploughing depth"},
      {"draft_range_N", "N", false, "max - min draft"},
      {"valve_tv_V_per_s", "V/s", false, "total variation of the valve command per second"},
      {"valve_reversals_per_s", "1/s", false, "direction reversals of the valve command per second"},
      {"valve_at_rails", "1", false, "share of the time the valve command is at a rail"},
      {"drawbar_power_kW", "kW", true, "mean drawbar power"},
      {"tractive_efficiency", "1", true, "mean tractive efficiency"},
      {"travel_reduction", "1", false, "1 - distance / theoretical distance"},
      {"safe_time_s", "s", false, "time the ECU spent in its safe state"},
      {"neutral_periods", "1", false, "control periods with the valve forced neutral by the plant"},
  }};
  return table[static_cast<std::size_t>(k)];
}

KpiValues compute_kpis(std::span<const hil_lcm::plant_state_t> series, const Metrics& m,
                       std::uint64_t ecu_periods_in_safe, const KpiSettings& s) {
  KpiValues v;
  v.fill(std::numeric_limits<double>::quiet_NaN());
  const auto set = [&](Kpi k, double x) { v[static_cast<std::size_t>(k)] = x; };
  set(Kpi::kMad, m.mad);
  set(Kpi::kMaxDev, m.max_dev);
  set(Kpi::kResponseTime, m.response_time_s);
  set(Kpi::kSettlingTime, m.settling_time_s);
  set(Kpi::kOvershoot, m.overshoot);
  set(Kpi::kDepthRange, m.depth_cm_max - m.depth_cm_min);
  set(Kpi::kDraftRange, m.draft_N_max - m.draft_N_min);
  set(Kpi::kSafeTime, static_cast<double>(ecu_periods_in_safe) * s.period_s);
  if (series.size() < 2) return v;

  std::vector<double> edges;
  for (const auto& e : m.edges) edges.push_back(e.t_s);
  std::sort(edges.begin(), edges.end());
  double sq = 0.0, itae = 0.0, tv = 0.0, power = 0.0, eff = 0.0, theoretical_m = 0.0;
  std::size_t rails = 0, neutral = 0, reversals = 0;
  int direction = 0;  // of the valve command since the last extreme: +1 up, -1 down
  double extreme = series.front().valve_command_V;
  std::size_t next_edge = 0;
  double last_edge = series.front().t_s;
  for (std::size_t i = 0; i < series.size(); ++i) {
    const auto& r = series[i];
    const double e = r.slip - r.target_slip;
    sq += e * e;
    while (next_edge < edges.size() && edges[next_edge] <= r.t_s) last_edge = edges[next_edge++];
    itae += (r.t_s - last_edge) * std::abs(e) * s.period_s;
    const double u = r.valve_command_V;
    if (u <= s.valve_min_V + s.rail_margin_V || u >= s.valve_max_V - s.rail_margin_V) ++rails;
    if (r.valve_forced_neutral) ++neutral;
    power += r.drawbar_power_W;
    eff += r.tractive_efficiency;
    if (i > 0) {
      const auto& p = series[i - 1];
      tv += std::abs(u - p.valve_command_V);
      theoretical_m += 0.5 * (r.theoretical_speed_mps + p.theoretical_speed_mps) * (r.t_s - p.t_s);
    }
    // Reversals with a hysteresis: a move of more than it back from the last extreme.
    const double h = s.reversal_hysteresis_V;
    if (direction == 0) {
      if (u > extreme + h || u < extreme - h) {
        direction = u > extreme ? 1 : -1;
        extreme = u;
      }
    } else if ((direction > 0 && u > extreme) || (direction < 0 && u < extreme)) {
      extreme = u;
    } else if ((direction > 0 && u < extreme - h) || (direction < 0 && u > extreme + h)) {
      ++reversals;
      direction = -direction;
      extreme = u;
    }
  }
  const auto n = static_cast<double>(series.size());
  const double duration = series.back().t_s - series.front().t_s;
  set(Kpi::kRms, std::sqrt(sq / n));
  set(Kpi::kItae, itae);
  set(Kpi::kValveTotalVariation, duration > 0 ? tv / duration : 0.0);
  set(Kpi::kValveReversals, duration > 0 ? static_cast<double>(reversals) / duration : 0.0);
  set(Kpi::kValveAtRails, static_cast<double>(rails) / n);
  set(Kpi::kDrawbarPower, power / n * 1e-3);
  set(Kpi::kTractiveEfficiency, eff / n);
  const double distance = series.back().distance_m - series.front().distance_m;
  set(Kpi::kTravelReduction, theoretical_m > 0 ? 1.0 - distance / theoretical_m : 0.0);
  set(Kpi::kNeutralPeriods, static_cast<double>(neutral));
  return v;
}

}  // namespace hil::tools
