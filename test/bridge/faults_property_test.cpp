// The bus fault injector's invariants (faults.hpp, docs/testing.md "What each bus fault
// guarantees") over random schedules: every bus fault kind, overlapping windows, windows at the
// run's edges (from 0, to or past the end, of zero length), frames of several ids from both
// sides at random times, advance() before every frame as the gateway calls it. Each frame
// carries a sequence number in bytes 0..1 (no fault of a schedule here writes them), so every
// frame out is traced to the frame in.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <initializer_list>
#include <iterator>
#include <map>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "hil/bridge/can_db.hpp"
#include "hil/bridge/e2e.hpp"
#include "hil/bridge/faults.hpp"

namespace hil::bridge {
namespace {

namespace db = bridge::db;
constexpr std::int64_t kMs = 1'000'000;

// Signals for flip_bits / force_raw, above the sequence number (bytes 0..1) and below the
// counter and CRC of an 8-byte frame.
constexpr codec::SignalInfo kSignals[] = {
    {"A", "a", "", "", 16, 8, true, false, codec::SignalKind::kInteger, 1.0, 0.0, 0.0, 255.0, 1.0, 0.0},
    {"B", "b", "", "", 20, 16, true, false, codec::SignalKind::kInteger, 1.0, 0.0, 0.0, 65535.0, 1.0, 0.0},
    {"C", "c", "", "", 40, 5, true, false, codec::SignalKind::kInteger, 1.0, 0.0, 0.0, 31.0, 1.0, 0.0},
};

struct Out {
  Side to;
  CanFrame frame;
  std::int64_t at_ns;
};

struct Recorder final : FaultSink {
  std::vector<Out> out;
  std::int64_t now = 0;
  void emit(Side to, const CanFrame& frame) noexcept override { out.push_back({to, frame, now}); }
};

struct In {
  Side to;
  CanFrame frame;
  std::int64_t at_ns;
};

struct Schedule {
  std::vector<FaultSpec> faults;
  std::vector<In> frames;              // in the order they arrive (times non-decreasing)
  std::vector<std::int64_t> advances;  // every time advance() is called, in order
  bool delay_only = false;
};

std::uint16_t seq_of(const CanFrame& f) { return static_cast<std::uint16_t>(f.data[0] | (f.data[1] << 8U)); }

int pick(std::mt19937_64& g, int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(g); }
std::int64_t pick64(std::mt19937_64& g, std::int64_t lo, std::int64_t hi) {
  return std::uniform_int_distribution<std::int64_t>(lo, hi)(g);
}

constexpr FaultKind kBusKinds[] = {
    FaultKind::kDrop,          FaultKind::kDelay,       FaultKind::kDuplicate, FaultKind::kCorruptCrc,
    FaultKind::kFreezeCounter, FaultKind::kJumpCounter, FaultKind::kStop,      FaultKind::kWrongDlc,
    FaultKind::kCycleTime,     FaultKind::kFlipBits,    FaultKind::kForceRaw,  FaultKind::kFlood,
};

Schedule make_schedule(std::mt19937_64& g) {
  Schedule s;
  s.delay_only = pick(g, 0, 3) == 0;
  // The senders: 3-5 (id, side) streams; an id now and then on both sides, now and then the
  // lockstep clock.
  std::vector<std::pair<Side, std::uint32_t>> senders;
  const int n_senders = pick(g, 3, 5);
  while (static_cast<int>(senders.size()) < n_senders) {
    const Side to = pick(g, 0, 1) == 0 ? Side::kToEcu : Side::kToPlant;
    std::uint32_t id = static_cast<std::uint32_t>(pick(g, 0x080, 0x6FF));
    if (pick(g, 0, 9) == 0) id = db::LockstepSync::kId;
    if (!senders.empty() && pick(g, 0, 5) == 0) {  // the other side's id
      id = senders[static_cast<std::size_t>(pick(g, 0, static_cast<int>(senders.size()) - 1))].second;
    }
    const std::pair<Side, std::uint32_t> sender{to, id};
    if (std::find(senders.begin(), senders.end(), sender) == senders.end()) senders.push_back(sender);
  }
  // The frames: random gaps (some 0: two frames at one time), advance() before each and on
  // some idle ticks between them.
  const int n_frames = pick(g, 200, 400);
  std::int64_t t = 0;
  for (int k = 0; k < n_frames; ++k) {
    const std::int64_t gap = pick(g, 0, 4) == 0 ? 0 : pick64(g, 1, 12 * kMs);
    if (pick(g, 0, 3) == 0) s.advances.push_back(t + gap / 2);
    t += gap;
    const auto& [to, id] = senders[static_cast<std::size_t>(pick(g, 0, n_senders - 1))];
    CanFrame f{};
    f.id = id;
    f.dlc = 8;
    f.data[0] = static_cast<std::uint8_t>(k & 0xFF);
    f.data[1] = static_cast<std::uint8_t>(k >> 8);
    for (int b = 2; b < 6; ++b) f.data[b] = static_cast<std::uint8_t>(pick(g, 0, 255));
    (void)e2e::protect(f, static_cast<std::uint8_t>(k & 0x0F));
    s.advances.push_back(t);
    s.frames.push_back({to, f, t});
  }
  const std::int64_t run_end = t;
  // The faults: 1-6, on the senders' ids (sometimes another one), windows anywhere in the run
  // and at its edges.
  const int n_faults = pick(g, 1, 6);
  std::int64_t delay_sum = 0;
  for (int i = 0; i < n_faults; ++i) {
    FaultSpec f;
    f.kind = s.delay_only ? FaultKind::kDelay : kBusKinds[pick(g, 0, static_cast<int>(std::size(kBusKinds)) - 1)];
    f.label = std::to_string(i + 1) + ": " + to_string(f.kind);
    f.frame_id = pick(g, 0, 7) == 0 ? static_cast<std::uint32_t>(pick(g, 0x080, 0x6FF))
                                    : senders[static_cast<std::size_t>(pick(g, 0, n_senders - 1))].second;
    switch (pick(g, 0, 5)) {
      case 0:
        f.start_ns = 0;
        break;
      case 1:
        f.start_ns = run_end + pick64(g, 0, 10 * kMs);  // at or after the last frame
        break;
      default:
        f.start_ns = pick64(g, 0, run_end);
    }
    switch (pick(g, 0, 5)) {
      case 0:
        f.end_ns = kForever;
        break;
      case 1:
        f.end_ns = f.start_ns;  // zero length: never active
        break;
      case 2:
        f.end_ns = std::max(f.start_ns, run_end) + pick64(g, 0, 5 * kMs);  // at or after the run's end
        break;
      default:
        f.end_ns = f.start_ns + pick64(g, 1, 600 * kMs);
    }
    switch (f.kind) {
      case FaultKind::kDrop:
        if (pick(g, 0, 1) == 0) {
          f.burst = pick(g, 1, 20);
          f.probability = 0.0;
        } else {
          f.probability = std::uniform_real_distribution<double>(0.0, 1.0)(g);
        }
        break;
      case FaultKind::kDelay:
        f.delay_ns = pick(g, 0, 5) == 0 ? 0 : pick64(g, 1, 60 * kMs);
        f.jitter_ns = pick(g, 0, 2) == 0 ? 0 : pick64(g, 1, 40 * kMs);
        delay_sum += f.delay_ns + f.jitter_ns;
        break;
      case FaultKind::kDuplicate:
        f.copies = pick(g, 1, 3);
        break;
      case FaultKind::kJumpCounter:
        f.counter_jump = pick(g, 2, 15);
        break;
      case FaultKind::kWrongDlc:
        f.dlc = static_cast<std::uint8_t>(pick(g, 4, 7));  // keeps bytes 0..1 and any counter byte above them
        break;
      case FaultKind::kCycleTime:
        f.cycle_ns = pick64(g, 5 * kMs, 80 * kMs);
        break;
      case FaultKind::kFlipBits:
      case FaultKind::kForceRaw: {
        f.signal = &kSignals[pick(g, 0, static_cast<int>(std::size(kSignals)) - 1)];
        const std::uint64_t full = (std::uint64_t{1} << f.signal->length_bits) - 1;
        f.raw_mask = static_cast<std::uint64_t>(pick64(g, 1, static_cast<std::int64_t>(full)));
        f.raw_value = pick64(g, 0, static_cast<std::int64_t>(full));
        f.recompute_crc = pick(g, 0, 1) == 0;
        break;
      }
      case FaultKind::kFlood:
        // Its own id (below or above the senders'), so its frames are told from theirs.
        f.frame_id = static_cast<std::uint32_t>(pick(g, 0, 1) == 0 ? 0x000 + i : 0x7F8 + i);
        f.rate_Hz = std::uniform_real_distribution<double>(100.0, 20000.0)(g);
        f.dlc = static_cast<std::uint8_t>(pick(g, 0, 8));
        break;
      default:
        break;
    }
    s.faults.push_back(f);
  }
  // Drain: every delayed frame is due by then (a frame held behind older ones is due with the
  // last of them, which is within the same bound).
  s.advances.push_back(run_end + delay_sum + kMs);
  return s;
}

// Runs `s` through a fresh injector with `seed`: advance() at every time of s.advances, each
// frame after the advance of its time.
std::vector<Out> drive(const Schedule& s, std::uint64_t seed, InjectorCounters* counters = nullptr) {
  BusFaultInjector inj(s.faults, seed);
  Recorder r;
  std::size_t next = 0;
  for (const std::int64_t at : s.advances) {
    r.now = at;
    inj.advance(at, r);
    while (next < s.frames.size() && s.frames[next].at_ns == at) {
      inj.on_frame(s.frames[next].to, s.frames[next].frame, at, r);
      ++next;
    }
  }
  if (counters != nullptr) *counters = inj.counters();
  return r.out;
}

bool is_a(const FaultSpec& f, std::initializer_list<FaultKind> kinds) {
  return std::find(kinds.begin(), kinds.end(), f.kind) != kinds.end();
}

// The invariants of `out` (what `s` gave); failures name the schedule.
void check(const Schedule& s, const std::vector<Out>& out, const InjectorCounters& counters, int index) {
  SCOPED_TRACE("schedule " + std::to_string(index));
  std::map<std::uint16_t, std::vector<std::size_t>> outputs_of;  // sequence number -> indices in `out`
  std::map<std::uint32_t, std::int64_t> flood_next;              // flood id -> next payload counter
  for (std::size_t i = 0; i < out.size(); ++i) {
    const Out& o = out[i];
    const FaultSpec* flood = nullptr;
    for (const auto& f : s.faults) {
      if (f.kind == FaultKind::kFlood && f.frame_id == o.frame.id) flood = &f;
    }
    if (flood != nullptr) {
      // A flood frame: to both sides, of its id and DLC, counting up, only from its start.
      ASSERT_EQ(o.to, Side::kBoth);
      ASSERT_EQ(o.frame.dlc, flood->dlc);
      ASSERT_GE(o.at_ns, flood->start_ns);
      ASSERT_GT(flood->end_ns, flood->start_ns);
      if (o.frame.dlc > 0) {
        ASSERT_EQ(o.frame.data[0], flood_next[o.frame.id] & 0xFF) << "flood frames out of order";
      }
      ++flood_next[o.frame.id];
      continue;
    }
    ASSERT_NE(o.to, Side::kBoth) << "a frame of 0x" << std::hex << o.frame.id << " to both sides";
    const std::uint16_t seq = seq_of(o.frame);
    ASSERT_LT(seq, s.frames.size()) << "a frame nobody sent";
    const In& in = s.frames[seq];
    ASSERT_EQ(o.frame.id, in.frame.id) << "seq " << seq;
    ASSERT_EQ(o.to, in.to) << "seq " << seq;
    outputs_of[seq].push_back(i);
  }
  // A flood adds no more frames than its rate over its window gives.
  const std::int64_t last = s.advances.back();
  for (const auto& f : s.faults) {
    if (f.kind != FaultKind::kFlood) continue;
    const std::int64_t until = std::min(f.end_ns, last + 1);
    const double bound = until <= f.start_ns ? 0.0 : static_cast<double>(until - f.start_ns) * 1e-9 * f.rate_Hz + 1.0;
    EXPECT_LE(static_cast<double>(flood_next[f.frame_id]), bound) << f.label;
  }

  // Order: per id and direction, no frame after a newer one; a frame's copies next to each other.
  std::map<std::pair<Side, std::uint32_t>, std::size_t> last_of;  // key -> index in `out` of its last frame
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (out[i].to == Side::kBoth) continue;
    const auto key = std::make_pair(out[i].to, out[i].frame.id);
    const auto it = last_of.find(key);
    if (it != last_of.end()) {
      const std::uint16_t prev = seq_of(out[it->second].frame), cur = seq_of(out[i].frame);
      ASSERT_LE(prev, cur) << "0x" << std::hex << key.second << std::dec << " (to " << static_cast<int>(key.first)
                           << "): frame " << cur << " out at " << out[i].at_ns << " ns after the newer frame " << prev
                           << " at " << out[it->second].at_ns << " ns";
      if (prev == cur) {
        ASSERT_EQ(it->second + 1, i) << "copies of frame " << cur << " not adjacent";
      }
    }
    last_of[key] = i;
  }

  // Each frame in: what the faults active at its arrival allow.
  std::uint64_t lost = 0;
  std::map<std::pair<Side, std::uint32_t>, std::int64_t> prev_out_at;  // key -> when its last frame went out
  for (std::size_t seq = 0; seq < s.frames.size(); ++seq) {
    const In& in = s.frames[seq];
    const auto it = outputs_of.find(static_cast<std::uint16_t>(seq));
    const std::size_t n_out = it == outputs_of.end() ? 0 : it->second.size();
    const auto key = std::make_pair(in.to, in.frame.id);
    if (in.frame.id == db::LockstepSync::kId) {  // never touched: out once, unchanged, at once
      ASSERT_EQ(n_out, 1u) << "LockstepSync seq " << seq;
      EXPECT_EQ(out[it->second[0]].frame, in.frame);
      EXPECT_EQ(out[it->second[0]].at_ns, in.at_ns);
      prev_out_at[key] = in.at_ns;
      continue;
    }
    bool may_remove = false, may_modify = false;
    std::size_t copies = 1;
    std::int64_t min_delay = 0, max_delay = 0;
    for (const auto& f : s.faults) {
      if (!f.active(in.at_ns)) continue;
      if (f.kind == FaultKind::kFlood) {
        may_remove = may_remove || f.frame_id < in.frame.id;  // arbitration lost to a saturating flood
        continue;
      }
      if (f.frame_id != in.frame.id) continue;
      if (is_a(f, {FaultKind::kDrop, FaultKind::kStop, FaultKind::kCycleTime})) may_remove = true;
      if (is_a(f, {FaultKind::kCorruptCrc, FaultKind::kFreezeCounter, FaultKind::kJumpCounter, FaultKind::kWrongDlc,
                   FaultKind::kFlipBits, FaultKind::kForceRaw})) {
        may_modify = true;
      }
      if (f.kind == FaultKind::kDuplicate) copies += static_cast<std::size_t>(f.copies);
      if (f.kind == FaultKind::kDelay) {
        min_delay += f.delay_ns;
        max_delay += f.delay_ns + f.jitter_ns;
      }
    }
    if (s.delay_only) {
      ASSERT_EQ(n_out, 1u) << "seq " << seq << ": a delay delivers every frame exactly once";
    }
    if (n_out == 0) {
      ASSERT_TRUE(may_remove) << "seq " << seq << " (0x" << std::hex << in.frame.id << ") lost without a fault";
      ++lost;
      continue;
    }
    ASSERT_EQ(n_out, copies) << "seq " << seq;
    const std::int64_t prev = prev_out_at.count(key) != 0 ? prev_out_at[key] : in.at_ns;
    // Out no earlier than its delay, and no later than the first advance() once both its delay
    // and the older frames of its id it waits behind are out.
    const std::int64_t ready = std::max(in.at_ns + max_delay, prev);
    const std::int64_t latest = *std::lower_bound(s.advances.begin(), s.advances.end(), ready);
    for (const std::size_t i : it->second) {
      const Out& o = out[i];
      EXPECT_GE(o.at_ns, in.at_ns + min_delay) << "seq " << seq;
      EXPECT_LE(o.at_ns, latest) << "seq " << seq << " held longer than its delay and the frames before it";
      if (!may_modify) {
        EXPECT_EQ(o.frame, in.frame) << "seq " << seq << " changed without a fault";
      }
      EXPECT_EQ(o.frame, out[it->second[0]].frame) << "seq " << seq << ": copies differ";
      prev_out_at[key] = o.at_ns;
    }
  }
  EXPECT_EQ(counters.frames_in, s.frames.size());
  EXPECT_EQ(counters.queue_full, 0u);  // at most 400 frames of 4 copies: the queue never fills here
  EXPECT_EQ(counters.dropped, lost);
}

TEST(BusFaultProperties, RandomSchedulesKeepEveryKindsInvariants) {
  constexpr int kSchedules = 2000;
  std::mt19937_64 g(20240611);
  int tried = 0, delay_only = 0;
  std::size_t frames = 0;
  for (int n = 0; n < kSchedules; ++n) {
    const Schedule s = make_schedule(g);
    const std::uint64_t seed = g();
    InjectorCounters counters;
    const std::vector<Out> out = drive(s, seed, &counters);
    check(s, out, counters, n);
    // Deterministic: the same schedule and seed give the same frames at the same times.
    if (n % 10 == 0) {
      const std::vector<Out> again = drive(s, seed);
      ASSERT_EQ(again.size(), out.size()) << "schedule " << n;
      for (std::size_t i = 0; i < out.size(); ++i) {
        ASSERT_TRUE(again[i].frame == out[i].frame && again[i].to == out[i].to && again[i].at_ns == out[i].at_ns)
            << "schedule " << n << " frame " << i;
      }
    }
    if (HasFatalFailure() || HasNonfatalFailure()) break;
    ++tried;
    delay_only += s.delay_only ? 1 : 0;
    frames += s.frames.size();
  }
  RecordProperty("schedules", tried);
  RecordProperty("delay_only_schedules", delay_only);
  std::printf("%d schedules (%d delay/jitter only), %zu frames\n", tried, delay_only, frames);
  EXPECT_EQ(tried, kSchedules);
}

}  // namespace
}  // namespace hil::bridge
