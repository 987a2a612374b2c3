// candump's text forms of a frame, written in one place for every tool that prints or logs frames
// (hil can-encode, hil can-log, hil test's offline bus log):
//   "200#0102030405060708"                          cansend's argument, candump's frame
//   "(1797324770.500000) vcan0 200#0102030405060708" a line of candump -l's log
// Not for the real-time path (allocates).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "hil/bridge/can_frame.hpp"

namespace hil::bridge {

[[nodiscard]] std::string frame_text(const CanFrame& frame);
// `t_ns`: the frame's time (candump: CLOCK_REALTIME); ends with a newline.
[[nodiscard]] std::string candump_log_line(std::int64_t t_ns, std::string_view iface, const CanFrame& frame);

}  // namespace hil::bridge
