// The transport interface between the plant/ECU code and a CAN bus: SocketCAN for the daemons
// (socket_can_bus.hpp), UDP multicast where the kernel has no CAN (udp_can_bus.hpp; python-can's
// udp_multicast), an in-process bus for the offline mode and tests (in_memory_can_bus.hpp).
// open_bus.hpp opens the first two from one specification string ("vcan0", "udp").
//
// Real time: send(), receive() and counters() never throw, never allocate and never block;
// wait() blocks for at most its timeout. Construction (configure) may allocate and throw.
#pragma once

#include <chrono>
#include <cstdint>

#include "hil/bridge/can_frame.hpp"

namespace hil::bridge {

enum class BusStatus : std::uint8_t {
  kOk,             // send: frame queued for transmission; receive: one frame returned
  kNoData,         // receive: nothing pending (non-blocking)
  kTxDropped,      // send: transmit queue full (ENOBUFS/EAGAIN): frame dropped and counted
  kInterfaceDown,  // the interface is down (ENETDOWN); `ip link set up <if>`
  kInvalidFrame,   // send: id > 0x7FF or dlc > 8, nothing sent
  kError,          // any other failure; errno in counters().last_errno, counted in errors
};

const char* to_string(BusStatus status) noexcept;

// Receive time of a frame. SocketCAN: the kernel's software receive timestamp (SO_TIMESTAMPNS,
// CLOCK_REALTIME). In-memory bus: the bus clock at send time. 0: not available.
struct RxTimestamp {
  std::int64_t ns = 0;
};

// Monotonic counters since construction.
struct BusCounters {
  std::uint64_t tx_frames = 0;          // frames accepted by send()
  std::uint64_t rx_frames = 0;          // frames returned by receive()
  std::uint64_t tx_dropped = 0;         // sends refused for lack of queue space (not fatal)
  std::uint64_t rx_overflow_drops = 0;  // frames the receive queue dropped (SO_RXQ_OVFL / ring)
  std::uint64_t rx_error_frames = 0;    // CAN error frames seen (bus-off, controller problems)
  std::uint64_t rx_ignored = 0;         // extended/RTR/unexpected frames received and discarded
  std::uint64_t rx_malformed = 0;       // UDP bus: datagrams that were not a CAN frame's map
  std::uint64_t interface_down = 0;     // calls that met ENETDOWN
  std::uint64_t errors = 0;             // other failed calls
  int last_errno = 0;                   // errno of the last failure, 0 if none
};

class CanBus {
 public:
  virtual ~CanBus() = default;
  CanBus(const CanBus&) = delete;
  CanBus& operator=(const CanBus&) = delete;

  // Queues one frame. Never blocks: a full queue gives kTxDropped.
  [[nodiscard]] virtual BusStatus send(const CanFrame& frame) noexcept = 0;

  // Returns one pending frame (kOk) or kNoData; never blocks. Bytes beyond dlc are 0.
  [[nodiscard]] virtual BusStatus receive(CanFrame& frame, RxTimestamp& timestamp) noexcept = 0;

  // Waits up to `timeout` (<= 0: just checks) until receive() has something to report: a frame
  // or an error. Returns true if so, false on timeout.
  [[nodiscard]] virtual bool wait(std::chrono::nanoseconds timeout) noexcept = 0;

  virtual BusCounters counters() const noexcept = 0;

  // Whether receive() stamps frames with the wall clock (CLOCK_REALTIME) at their arrival.
  virtual bool has_wall_clock_timestamps() const noexcept { return false; }

  // A file descriptor that poll() reports readable when receive() has something (-1: none; use
  // wait()). For programs that serve several buses at once (the fault gateway).
  virtual int poll_fd() const noexcept { return -1; }

  // For messages and logs, e.g. "vcan0" or "memory[1]".
  virtual const char* name() const noexcept = 0;

 protected:
  CanBus() = default;
};

}  // namespace hil::bridge
