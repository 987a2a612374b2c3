#include "hil/console/operator_log.hpp"

#include <cmath>
#include <stdexcept>

#include <lcm/lcm-cpp.hpp>

#include "hil/bridge/telemetry.hpp"

namespace hil::console {

OperatorLog::OperatorLog(const std::string& lcm_url) : lcm_(std::make_unique<lcm::LCM>(lcm_url)) {
  if (!lcm_->good()) {
    throw std::runtime_error("LCM could not start on " + lcm_url +
                             " (UDP multicast needs a multicast route, e.g. ip route add 224.0.0.0/4 dev lo)");
  }
}

OperatorLog::~OperatorLog() = default;

bool OperatorLog::record(double t_s, const std::string& text, double value) {
  hil_lcm::run_event_t e{};
  e.t_s = t_s;
  e.utime = std::isfinite(t_s) ? static_cast<std::int64_t>(std::llround(t_s * 1e6)) : 0;  // NaN: not known
  e.kind = hil_lcm::run_event_t::OPERATOR_ACTION;
  e.value = value;
  e.text = text;
  return lcm_->publish(bridge::kChannelEvents, &e) == 0;
}

std::vector<hil_lcm::run_event_t> operator_actions(const std::vector<hil_lcm::run_event_t>& events) {
  std::vector<hil_lcm::run_event_t> out;
  for (const auto& e : events) {
    if (e.kind == hil_lcm::run_event_t::OPERATOR_ACTION) out.push_back(e);
  }
  return out;
}

}  // namespace hil::console
