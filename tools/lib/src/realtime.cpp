#include "hil/tools/realtime.hpp"

#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <sstream>

#include "hil/config/toml_reader.hpp"

namespace hil::tools {

std::int64_t monotonic_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

double process_cpu_seconds() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void sleep_until_ns(std::int64_t deadline_ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(deadline_ns % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

void apply_realtime_setup(const RealtimeSetup& s, const char* who, std::FILE* log) {
  if (s.lock_memory && mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    std::fprintf(log, "%s: warning: mlockall refused (%s): page faults may add latency\n", who, std::strerror(errno));
  }
  if (s.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<unsigned>(s.cpu), &set);
    if (sched_setaffinity(0, sizeof set, &set) != 0) {
      std::fprintf(log, "%s: warning: CPU affinity %d refused (%s)\n", who, s.cpu, std::strerror(errno));
    }
  }
  if (s.fifo_priority > 0) {
    sched_param p{};
    p.sched_priority = s.fifo_priority;
    if (sched_setscheduler(0, SCHED_FIFO, &p) != 0) {
      std::fprintf(log, "%s: warning: SCHED_FIFO priority %d refused (%s): running with the normal scheduler\n",
                   who, s.fifo_priority, std::strerror(errno));
    }
  }
}

void DurationStats::add(std::int64_t ns) noexcept {
  if (ns < 0) ns = 0;
  if (n_ == 0 || ns < min_) min_ = ns;
  if (n_ == 0 || ns > max_) max_ = ns;
  ++n_;
  sum_ += ns;
  const auto bin = static_cast<std::size_t>(ns / kBin_ns);
  ++hist_[bin < kBins ? bin : kBins];
}

double DurationStats::percentile_us(double p) const noexcept {
  if (n_ == 0) return 0.0;
  const auto want = static_cast<std::uint64_t>(p / 100.0 * static_cast<double>(n_));
  std::uint64_t seen = 0;
  for (std::size_t i = 0; i <= kBins; ++i) {
    seen += hist_[i];
    if (seen > want) return i == kBins ? max_us() : static_cast<double>((static_cast<std::int64_t>(i) + 1) * kBin_ns) / 1e3;
  }
  return max_us();
}

OverrunSettings parse_overrun_policy(const std::string& text) {
  if (text == "abort") return {OverrunPolicy::kAbort, 0};
  if (text == "log") return {OverrunPolicy::kLog, 0};
  if (text.rfind("tolerate:", 0) == 0) {
    try {
      std::size_t used = 0;
      const auto n = std::stoull(text.substr(9), &used);
      if (used == text.size() - 9) return {OverrunPolicy::kTolerate, n};
    } catch (const std::exception&) {
    }
  }
  throw config::ConfigError("overrun policy \"" + text + "\": expected abort, log or tolerate:N");
}

bool TickTiming::record(std::int64_t deadline_ns, std::int64_t wake_ns, std::int64_t end_ns, std::int64_t period_ns,
                        const OverrunSettings& policy) noexcept {
  latency.add(wake_ns - deadline_ns);
  execution.add(end_ns - wake_ns);
  const std::int64_t left = deadline_ns + period_ns - end_ns;
  slack.add(left > 0 ? left : 0);
  if (left < 0) {
    ++overruns;
    if (policy.policy == OverrunPolicy::kAbort) return false;
    if (policy.policy == OverrunPolicy::kTolerate && overruns > policy.tolerate) return false;
  }
  return true;
}

void TickTiming::print(std::FILE* f, const char* who, double period_ms) const {
  std::fprintf(f, "%s: timing over %llu ticks of %.3f ms (real time, CLOCK_MONOTONIC):\n", who,
               static_cast<unsigned long long>(execution.count()), period_ms);
  const auto row = [&](const char* name, const DurationStats& s) {
    std::fprintf(f, "  %-10s min %8.1f  mean %8.1f  p99 %8.1f  max %8.1f us\n", name, s.min_us(), s.mean_us(),
                 s.percentile_us(99.0), s.max_us());
  };
  row("execution", execution);
  row("latency", latency);
  row("slack", slack);
  std::fprintf(f, "  overruns   %llu\n", static_cast<unsigned long long>(overruns));
}

std::string TickTiming::json() const {
  std::ostringstream o;
  const auto s = [&](const char* name, const DurationStats& d) {
    o << "\"" << name << "_us\": {\"min\": " << d.min_us() << ", \"mean\": " << d.mean_us()
      << ", \"p99\": " << d.percentile_us(99.0) << ", \"max\": " << d.max_us() << "}, ";
  };
  o << "{";
  s("execution", execution);
  s("latency", latency);
  s("slack", slack);
  o << "\"ticks\": " << execution.count() << ", \"overruns\": " << overruns << "}";
  return o.str();
}

}  // namespace hil::tools
