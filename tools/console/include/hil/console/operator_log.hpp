// Operator actions into the bench's telemetry: each one a run_event_t OPERATOR_ACTION on the
// HIL_EVENTS channel, so the run's lcm-logger records it with the run and `hil report` lists it.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "hil_lcm/run_event_t.hpp"

namespace lcm {
class LCM;
}

namespace hil::console {

// How the actions of `hil set` begin: the console lists them live among its own.
inline constexpr const char* kHilSetActionPrefix = "hil set: ";

class OperatorLog {
 public:
  // Throws std::runtime_error if LCM cannot start on `lcm_url`.
  explicit OperatorLog(const std::string& lcm_url);
  ~OperatorLog();
  OperatorLog(const OperatorLog&) = delete;
  OperatorLog& operator=(const OperatorLog&) = delete;
  // `t_s`: the bench's simulated time when it happened (the latest sample's; NaN if the tool does
  // not know it, as hil set), `value` the value
  // in effect afterwards (NaN if none). False if LCM could not send it.
  bool record(double t_s, const std::string& text, double value);

 private:
  std::unique_ptr<lcm::LCM> lcm_;
};

// The operator actions of a recorded run, in order.
[[nodiscard]] std::vector<hil_lcm::run_event_t> operator_actions(const std::vector<hil_lcm::run_event_t>& events);

}  // namespace hil::console
