// Live I/O faults into a running plant executive (plantd --control-socket, from `hil fault` via
// `hil run`): a thread of plantd reads the request and offers the parsed fault here, one at a
// time; the executive takes it at a tick boundary, puts its times on the plant's clock (start_s
// counted from that tick) and applies it from there, as a scenario's fault. One slot, lock-free:
// the executive never waits, locks or allocates on it (one atomic load per tick when nothing is
// offered); the offering thread waits for the answer.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>

#include "hil/bridge/faults.hpp"

namespace hil::plant {

class LiveFaultSlot {
 public:
  struct Outcome {
    bool accepted = false;
    std::int64_t start_ns = 0, end_ns = 0;  // accepted: on the plant's clock (end kForever: to the end)
    std::string reason;                     // refused: why
  };

  // The offering side (not real-time). `fault`: times relative to the tick that takes it. Waits up
  // to `timeout` for the executive; refused at once when no executive runs (before its run or after
  // it), refused when it does not take the fault in time (the fault is then withdrawn, never
  // applied).
  [[nodiscard]] Outcome offer(const bridge::FaultSpec& fault, std::chrono::milliseconds timeout);

  // The executive's side (real-time safe). Whether it runs and takes faults.
  void set_open(bool open) noexcept { open_.store(open, std::memory_order_release); }
  // The fault offered, now the executive's to edit (its label empty: copies of it do not
  // allocate), or null when none is.
  [[nodiscard]] bridge::FaultSpec* take() noexcept;
  // Its label (the first 47 characters, what a run event's text holds).
  [[nodiscard]] const char* label() const noexcept;
  // Ends a take(): `reason` null when accepted (a string literal otherwise).
  void done(const char* reason) noexcept;

 private:
  enum State : int { kEmpty, kOffered, kTaking, kDone };
  std::atomic<int> state_{kEmpty};
  std::atomic<bool> open_{false};
  // Written by the offering side while kEmpty, by the executive while kTaking, read back at kDone.
  bridge::FaultSpec spec_;
  std::array<char, 48> label_{};
  const char* reason_ = nullptr;
};

}  // namespace hil::plant
