// Linux SocketCAN transport (CAN_RAW) for vcan0 or a real can0.
//
// One non-blocking CAN_RAW socket bound to one interface, with kernel receive timestamps
// (SO_TIMESTAMPNS, read from the recvmsg control data), the socket's receive-queue drop counter
// (SO_RXQ_OVFL), optional identifier filters (CAN_RAW_FILTER) and CAN error frames counted
// (CAN_RAW_ERR_FILTER). Frames sent here reach the other sockets on the same interface (kernel
// loopback), as on a real bus; the socket does not receive its own frames unless asked to.
// The kernel reports SO_RXQ_OVFL drops with the next frame it queues after them, so
// counters().rx_overflow_drops lags until such a frame has been received.
// EINTR is retried; ENOBUFS/EAGAIN on send count as a dropped frame; ENETDOWN is reported as
// BusStatus::kInterfaceDown.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "hil/bridge/can_bus.hpp"

namespace hil::bridge {

struct SocketCanOptions {
  // Receive only these 11-bit data-frame identifiers; empty: every standard data frame.
  std::vector<std::uint32_t> filter_ids{};
  // Also receive the frames this socket sent (CAN_RAW_RECV_OWN_MSGS).
  bool receive_own_frames = false;
  // SO_RCVBUF in bytes; 0 keeps the kernel default.
  int receive_buffer_bytes = 0;
};

class SocketCanBus final : public CanBus {
 public:
  // Opens and binds the socket. Throws std::runtime_error with the cause and the fix when the
  // kernel has no SocketCAN, the interface does not exist or is not a CAN interface, or a
  // socket option is refused; std::invalid_argument for a filter id > 0x7FF.
  explicit SocketCanBus(const std::string& interface_name, const SocketCanOptions& options = {});
  ~SocketCanBus() override;

  BusStatus send(const CanFrame& frame) noexcept override;
  BusStatus receive(CanFrame& frame, RxTimestamp& timestamp) noexcept override;
  bool wait(std::chrono::nanoseconds timeout) noexcept override;
  bool has_wall_clock_timestamps() const noexcept override { return true; }
  int poll_fd() const noexcept override { return fd_; }
  BusCounters counters() const noexcept override { return counters_; }
  const char* name() const noexcept override { return interface_name_.c_str(); }

  int fd() const noexcept { return fd_; }
  // IFF_UP of the interface now (an ioctl; diagnostics, not for the real-time path).
  bool interface_up() const noexcept;

  // Whether a SocketCanBus on `interface_name` can be opened; if not and `reason` is given, the
  // message the constructor would throw. Never throws.
  static bool is_available(const std::string& interface_name, std::string* reason = nullptr);

  // The set-up hint included in the constructor's messages.
  static constexpr const char* kSetupHint =
      "for a virtual bus, as root: modprobe vcan; ip link add dev vcan0 type vcan; "
      "ip link set up vcan0";

 private:
  void close_fd() noexcept;

  std::string interface_name_;
  int fd_ = -1;
  int ifindex_ = 0;
  std::uint32_t last_overflow_count_ = 0;  // SO_RXQ_OVFL reports a wrapping uint32 total
  BusCounters counters_{};
};

}  // namespace hil::bridge
