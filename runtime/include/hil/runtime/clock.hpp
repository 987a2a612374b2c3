// The bench's one monotonic clock, behind a small interface so that pacing can be driven by a
// manual clock in tests (the NASA Trick executive's swappable Clock). CPU time for cost figures.
// Real-time safe: no allocation, no exceptions.
#pragma once

#include <cstdint>

namespace hil::runtime {

inline constexpr std::int64_t kNsPerS = 1'000'000'000;

// CLOCK_MONOTONIC [ns].
[[nodiscard]] std::int64_t monotonic_ns() noexcept;
// CPU time of this process so far [s] (CLOCK_PROCESS_CPUTIME_ID), for cost figures.
[[nodiscard]] double process_cpu_seconds() noexcept;
// CPU time of the calling thread [ns] (CLOCK_THREAD_CPUTIME_ID): what a piece of code cost,
// without the time the thread was preempted (the ECU's controller step budget).
[[nodiscard]] std::int64_t thread_cpu_ns() noexcept;

class Clock {
 public:
  virtual ~Clock() = default;
  [[nodiscard]] virtual std::int64_t now_ns() noexcept = 0;
  // Returns at or after the absolute time `deadline_ns` (at once if it has passed).
  virtual void sleep_until_ns(std::int64_t deadline_ns) noexcept = 0;
};

// CLOCK_MONOTONIC; clock_nanosleep(TIMER_ABSTIME), EINTR retried.
class MonotonicClock final : public Clock {
 public:
  [[nodiscard]] std::int64_t now_ns() noexcept override { return monotonic_ns(); }
  void sleep_until_ns(std::int64_t deadline_ns) noexcept override;
};

// Time moves only when told: sleep_until_ns() jumps to the deadline, advance_ns() adds work time.
class ManualClock : public Clock {
 public:
  explicit ManualClock(std::int64_t start_ns = 0) noexcept : now_(start_ns) {}
  [[nodiscard]] std::int64_t now_ns() noexcept override { return now_; }
  void sleep_until_ns(std::int64_t deadline_ns) noexcept override {
    if (deadline_ns > now_) now_ = deadline_ns;
  }
  void advance_ns(std::int64_t dt_ns) noexcept { now_ += dt_ns; }

 private:
  std::int64_t now_;
};

}  // namespace hil::runtime
