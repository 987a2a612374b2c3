#include "hil/bridge/candump.hpp"

#include <cstdio>

namespace hil::bridge {

std::string frame_text(const CanFrame& frame) {
  char text[4 + 1 + 2 * kMaxDlc + 1];
  int n = std::snprintf(text, sizeof text, "%03X#", static_cast<unsigned>(frame.id & kMaxStandardId));
  for (std::uint8_t i = 0; i < frame.dlc && i < kMaxDlc; ++i) {
    n += std::snprintf(text + n, sizeof text - static_cast<std::size_t>(n), "%02X",
                       static_cast<unsigned>(frame.data[i]));
  }
  return text;
}

std::string candump_log_line(std::int64_t t_ns, std::string_view iface, const CanFrame& frame) {
  char stamp[48];
  std::snprintf(stamp, sizeof stamp, "(%lld.%06lld) ", static_cast<long long>(t_ns / 1'000'000'000),
                static_cast<long long>((t_ns % 1'000'000'000) / 1000));
  std::string line = stamp;
  line.append(iface);
  line += ' ';
  line += frame_text(frame);
  line += '\n';
  return line;
}

}  // namespace hil::bridge
