// A CAN bus in userspace: Classical CAN frames as UDP multicast datagrams, wire-compatible with
// python-can's `udp_multicast` interface (python-can 4.x, can/interfaces/udp_multicast). For hosts
// without kernel CAN: containers, WSL2, CI runners, this project's own CI.
//
// Wire format (python-can's pack_message): one msgpack map per datagram with the eleven keys
// timestamp (float64, s since the epoch), arbitration_id, is_extended_id, is_remote_frame,
// is_error_frame, channel, dlc, data (bin), is_fd, bitrate_switch, error_state_indicator. Groups
// and port: python-can's defaults (IPv4 239.74.163.2, IPv6 ff15:7079:7468:6f6e:6465:6d6f:6d63:6173,
// port 43113), hop limit (TTL) 1: datagrams stay on the local link and are never routed.
//
// Every process on the group receives every frame of the others, as on a CAN bus; a bus never
// receives its own frames (it sends from its own socket, whose port is unique on the host, and
// drops datagrams from that port and one of this host's addresses). Datagrams that are not such a
// map, or whose dlc and data disagree, are counted in counters().rx_malformed and skipped;
// extended, remote and CAN FD frames are counted in rx_ignored, error frames in rx_error_frames.
// No arbitration, no delivery guarantee: a full socket buffer drops datagrams (counted in
// tx_dropped on the sender; the receiver cannot see them).
//
// Real time: send(), receive(), wait() and counters() never allocate (the decoder works on the
// datagram in place; msgpack-c's packer writes into a fixed buffer).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include <netinet/in.h>

#include "hil/bridge/can_bus.hpp"

namespace hil::bridge {

inline constexpr const char* kUdpDefaultGroupIPv4 = "239.74.163.2";
inline constexpr const char* kUdpDefaultGroupIPv6 = "ff15:7079:7468:6f6e:6465:6d6f:6d63:6173";
inline constexpr std::uint16_t kUdpDefaultPort = 43113;

struct UdpMulticastOptions {
  // Multicast group: an IPv4 address in 224.0.0.0/4 or an IPv6 address in ff00::/8.
  std::string group = kUdpDefaultGroupIPv4;
  std::uint16_t port = kUdpDefaultPort;
  // IP_MULTICAST_TTL / IPV6_MULTICAST_HOPS. 1: the local link only.
  int hop_limit = 1;
  // Network interface to send on and join the group on (e.g. "lo"); empty: the one the kernel's
  // routing table picks for the group, as python-can does.
  std::string interface_name{};
  // SO_RCVBUF in bytes; 0 keeps the kernel default.
  int receive_buffer_bytes = 0;
};

// Parses a bus specification "udp" (the defaults) or "udp://GROUP[:PORT][?ttl=N&if=NAME]", GROUP
// an IPv4 address or an IPv6 one in brackets. Throws std::invalid_argument naming what is wrong.
UdpMulticastOptions parse_udp_bus_spec(const std::string& spec);
bool is_udp_bus_spec(const std::string& spec) noexcept;

// The largest datagram the encoder writes (the eleven keys, a channel string up to 63 bytes).
inline constexpr std::size_t kUdpMaxDatagram = 256;

struct UdpDatagram {
  std::array<std::uint8_t, kUdpMaxDatagram> bytes{};
  std::size_t size = 0;
};

// python-can's map for `frame`, with `timestamp_s` and `channel` (truncated to 63 bytes).
void encode_udp_frame(const CanFrame& frame, double timestamp_s, const char* channel, UdpDatagram& out) noexcept;

enum class UdpDecode : std::uint8_t {
  kFrame,       // a Classical CAN data frame with an 11-bit id: `frame` filled
  kIgnored,     // a well-formed frame this bus does not carry: extended id, remote, CAN FD
  kErrorFrame,  // is_error_frame
  kMalformed,   // not msgpack, not a map, a key missing or of the wrong type, dlc != size of data
};

// Decodes one datagram without allocating. Unknown keys are skipped (any msgpack value, nested
// up to 8 levels); missing flags read as false; arbitration_id, dlc and data are required.
UdpDecode decode_udp_frame(const std::uint8_t* data, std::size_t size, CanFrame& frame,
                           double* timestamp_s = nullptr) noexcept;

class UdpMulticastBus final : public CanBus {
 public:
  // Opens the receive socket (SO_REUSEADDR, bound to the port, joined to the group) and the send
  // socket (own ephemeral port, hop limit, multicast loop on so that the other processes on this
  // host receive). Throws std::runtime_error with the cause when the group is not multicast, there
  // is no route for it (on a host without network: `ip link set lo multicast on; ip route add
  // 224.0.0.0/4 dev lo`), the interface does not exist, or a socket call fails.
  explicit UdpMulticastBus(const UdpMulticastOptions& options = {});
  ~UdpMulticastBus() override;

  BusStatus send(const CanFrame& frame) noexcept override;
  BusStatus receive(CanFrame& frame, RxTimestamp& timestamp) noexcept override;
  bool wait(std::chrono::nanoseconds timeout) noexcept override;
  bool has_wall_clock_timestamps() const noexcept override { return true; }
  int poll_fd() const noexcept override { return rx_fd_; }
  BusCounters counters() const noexcept override { return counters_; }
  // "udp://239.74.163.2:43113", as parse_udp_bus_spec reads it.
  const char* name() const noexcept override { return name_.c_str(); }

  // The interface datagrams leave through: the one asked for, or the one whose address the kernel
  // chose as the source; empty when the route has no preferred source (chosen per datagram).
  const std::string& outgoing_interface() const noexcept { return outgoing_interface_; }
  std::uint16_t send_port() const noexcept { return send_port_; }

  static bool is_available(const UdpMulticastOptions& options, std::string* reason = nullptr);

 private:
  void close_fds() noexcept;
  bool is_own(const sockaddr_storage& from) const noexcept;

  int rx_fd_ = -1;
  int tx_fd_ = -1;
  int family_ = 0;
  std::uint16_t send_port_ = 0;
  std::uint32_t last_overflow_count_ = 0;
  // This host's addresses of the group's family (getifaddrs at construction), for the own-frame
  // filter; 16 bytes each (IPv4 in the first 4).
  std::array<std::array<std::uint8_t, 16>, 32> local_addresses_{};
  std::size_t local_address_count_ = 0;
  std::string name_;
  std::string channel_;
  std::string outgoing_interface_;
  BusCounters counters_{};
};

}  // namespace hil::bridge
