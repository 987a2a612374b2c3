// Real-time helpers for the daemons: absolute-deadline pacing on CLOCK_MONOTONIC, per-tick timing
// statistics (no allocation after construction), the overrun policy, and the optional
// mlockall / SCHED_FIFO / CPU affinity set-up (warnings, not errors, where refused).
#pragma once

#include <array>
#include <cstdint>
#include <cstdio>
#include <string>

namespace hil::tools {

std::int64_t monotonic_ns() noexcept;
// CPU time of this process so far [s] (CLOCK_PROCESS_CPUTIME_ID), for cost figures.
double process_cpu_seconds() noexcept;
// Sleeps until the absolute CLOCK_MONOTONIC time (EINTR is retried).
void sleep_until_ns(std::int64_t deadline_ns) noexcept;

struct RealtimeSetup {
  bool lock_memory = false;
  int fifo_priority = 0;  // 0: leave the scheduler alone
  int cpu = -1;           // -1: no affinity
};
// Applies what it can; prints one warning line per refused request to `log`.
void apply_realtime_setup(const RealtimeSetup& s, const char* who, std::FILE* log);

// Min / mean / max and a fixed-bin histogram (10 us bins up to 20 ms) of a duration in ns.
class DurationStats {
 public:
  void add(std::int64_t ns) noexcept;
  std::uint64_t count() const noexcept { return n_; }
  double mean_us() const noexcept { return n_ ? static_cast<double>(sum_) / static_cast<double>(n_) / 1e3 : 0.0; }
  double min_us() const noexcept { return n_ ? static_cast<double>(min_) / 1e3 : 0.0; }
  double max_us() const noexcept { return n_ ? static_cast<double>(max_) / 1e3 : 0.0; }
  double percentile_us(double p) const noexcept;  // from the histogram (bin upper edge)

 private:
  static constexpr std::int64_t kBin_ns = 10'000;
  static constexpr std::size_t kBins = 2000;
  std::array<std::uint32_t, kBins + 1> hist_{};
  std::uint64_t n_ = 0;
  std::int64_t sum_ = 0, min_ = 0, max_ = 0;
};

enum class OverrunPolicy { kAbort, kTolerate, kLog };

struct OverrunSettings {
  OverrunPolicy policy = OverrunPolicy::kLog;
  std::uint64_t tolerate = 0;  // kTolerate: abort after more than this many overruns
};
// "abort", "log" or "tolerate:N"; throws ConfigError otherwise.
OverrunSettings parse_overrun_policy(const std::string& text);

struct TickTiming {
  DurationStats execution;   // work inside a tick
  DurationStats latency;     // wake-up after the deadline
  DurationStats slack;       // time left before the next deadline (0 when overrun)
  std::uint64_t overruns = 0;
  // Records one tick; returns false when the policy says stop.
  bool record(std::int64_t deadline_ns, std::int64_t wake_ns, std::int64_t end_ns, std::int64_t period_ns,
              const OverrunSettings& policy) noexcept;
  void print(std::FILE* f, const char* who, double period_ms) const;
  std::string json() const;
};

}  // namespace hil::tools
