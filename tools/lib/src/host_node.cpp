#include "hil/tools/host_node.hpp"

#include <cmath>
#include <string>

#include "hil/bridge/frame_codec.hpp"
#include "hil/config/toml_reader.hpp"

namespace hil::tools {

bool HostNode::update(double target) noexcept {
  const long raw = std::lround(target / 1e-4);  // the DBC's resolution of TargetSlip
  if (raw == last_raw_) return false;
  bridge::db::HostCommand cmd;
  cmd.target_slip = target;
  cmd.controller_select = controller_;
  cmd.enable = enable_;
  bridge::CanFrame f{};
  bridge::encode_frame(cmd, counter_.next(), f);
  if (bus_.send(f) != bridge::BusStatus::kOk) return false;  // retried on the next call
  last_raw_ = raw;
  ++sent_;
  return true;
}

bridge::db::ControllerId controller_id(const std::string& name) {
  if (name == "smc") return bridge::db::ControllerId::kSmc;
  if (name == "fuzzy-pid") return bridge::db::ControllerId::kFuzzyPid;
  if (name == "pid") return bridge::db::ControllerId::kPid;
  throw config::ConfigError("unknown controller \"" + name + "\" (smc, fuzzy-pid, pid)");
}

}  // namespace hil::tools
