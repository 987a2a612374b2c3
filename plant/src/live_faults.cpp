#include "hil/plant/live_faults.hpp"

#include <cstring>
#include <thread>

namespace hil::plant {

LiveFaultSlot::Outcome LiveFaultSlot::offer(const bridge::FaultSpec& fault, std::chrono::milliseconds timeout) {
  Outcome out;
  if (!open_.load(std::memory_order_acquire)) {
    out.reason = "plantd's real-time loop is not running (not started yet, or the run has ended)";
    return out;
  }
  spec_ = fault;
  spec_.label.clear();
  label_.fill('\0');
  std::strncpy(label_.data(), fault.label.c_str(), label_.size() - 1);
  state_.store(kOffered, std::memory_order_release);
  const auto give_up = std::chrono::steady_clock::now() + timeout;
  while (state_.load(std::memory_order_acquire) != kDone) {
    if (std::chrono::steady_clock::now() >= give_up) {
      int expected = kOffered;
      if (state_.compare_exchange_strong(expected, kEmpty, std::memory_order_acq_rel)) {
        out.reason = "plantd's real-time loop did not take it within " + std::to_string(timeout.count()) +
                     " ms (stalled, or between runs): not applied";
        return out;
      }
      // Taken meanwhile: its answer is a tick away.
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  out.accepted = reason_ == nullptr;
  if (!out.accepted) out.reason = reason_;
  out.start_ns = spec_.start_ns;
  out.end_ns = spec_.end_ns;
  state_.store(kEmpty, std::memory_order_release);
  return out;
}

const char* LiveFaultSlot::label() const noexcept { return label_.data(); }

bridge::FaultSpec* LiveFaultSlot::take() noexcept {
  int expected = kOffered;
  if (state_.load(std::memory_order_relaxed) != kOffered ||
      !state_.compare_exchange_strong(expected, kTaking, std::memory_order_acq_rel)) {
    return nullptr;
  }
  return &spec_;
}

void LiveFaultSlot::done(const char* reason) noexcept {
  reason_ = reason;
  state_.store(kDone, std::memory_order_release);
}

}  // namespace hil::plant
