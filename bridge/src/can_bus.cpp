#include "hil/bridge/can_bus.hpp"

namespace hil::bridge {

const char* to_string(BusStatus status) noexcept {
  switch (status) {
    case BusStatus::kOk:
      return "ok";
    case BusStatus::kNoData:
      return "no data";
    case BusStatus::kTxDropped:
      return "tx dropped (queue full)";
    case BusStatus::kInterfaceDown:
      return "interface down";
    case BusStatus::kInvalidFrame:
      return "invalid frame";
    case BusStatus::kError:
      return "error";
  }
  return "?";
}

}  // namespace hil::bridge
