// libFuzzer target: the UDP multicast bus's datagram decoder (python-can's msgpack map; what any
// host on the group can send to plantd and ecud). Outcome: a frame, ignored, an error frame or
// malformed; a decoded frame is a Classical CAN frame (11-bit id, DLC <= 8) and encodes back to a
// datagram that decodes to the same frame. Seed corpus: test/fuzz/corpus/udp_datagram.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "hil/bridge/udp_can_bus.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  hil::bridge::CanFrame frame{};
  double ts = 0.0;
  if (hil::bridge::decode_udp_frame(data, size, frame, &ts) != hil::bridge::UdpDecode::kFrame) return 0;
  if (!hil::bridge::is_valid(frame)) std::abort();
  hil::bridge::UdpDatagram out;
  hil::bridge::encode_udp_frame(frame, ts, "fuzz", out);
  hil::bridge::CanFrame again{};
  if (hil::bridge::decode_udp_frame(out.bytes.data(), out.size, again) != hil::bridge::UdpDecode::kFrame) std::abort();
  if (again.id != frame.id || again.dlc != frame.dlc || std::memcmp(again.data, frame.data, frame.dlc) != 0) {
    std::abort();
  }
  return 0;
}
