#include "hil/bridge/faults.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <optional>
#include <span>

#include "hil/bridge/bus_load.hpp"
#include "hil/bridge/can_db.hpp"
#include "hil/bridge/e2e.hpp"
#include "hil/bridge/frame_codec.hpp"
#include "hil/runtime/toml_reader.hpp"

namespace hil::bridge {
namespace {

using runtime::ConfigError;
using runtime::TomlReader;

// An identifier as written ("0x200", "512"); nullopt if it is not an 11-bit one.
std::optional<std::uint32_t> parse_can_id(const std::string& text) {
  char* end = nullptr;
  const unsigned long v = std::strtoul(text.c_str(), &end, 0);
  if (end == text.c_str() || *end != '\0' || v > kMaxStandardId) return std::nullopt;
  return static_cast<std::uint32_t>(v);
}

std::uint64_t field_mask(const codec::SignalInfo& s) noexcept {
  return s.length_bits >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << s.length_bits) - 1;
}

struct KindName {
  FaultKind kind;
  const char* name;
};
constexpr KindName kKinds[] = {
    {FaultKind::kDrop, "drop"},
    {FaultKind::kDelay, "delay"},
    {FaultKind::kDuplicate, "duplicate"},
    {FaultKind::kCorruptCrc, "corrupt_crc"},
    {FaultKind::kFreezeCounter, "freeze_counter"},
    {FaultKind::kJumpCounter, "jump_counter"},
    {FaultKind::kStop, "stop"},
    {FaultKind::kWrongDlc, "wrong_dlc"},
    {FaultKind::kCycleTime, "cycle_time"},
    {FaultKind::kFlipBits, "flip_bits"},
    {FaultKind::kForceRaw, "force_raw"},
    {FaultKind::kFlood, "flood"},
    {FaultKind::kStuck, "stuck"},
    {FaultKind::kOffset, "offset"},
    {FaultKind::kGain, "gain"},
    {FaultKind::kNoise, "noise"},
    {FaultKind::kDropout, "dropout"},
    {FaultKind::kValveStuck, "valve_stuck"},
    {FaultKind::kValveSlow, "valve_slow"},
    {FaultKind::kKill, "kill"},
    {FaultKind::kRestart, "restart"},
};

struct IoName {
  IoTarget target;
  const char* name;
  const char* unit;
};
constexpr IoName kSensors[] = {
    {IoTarget::kGroundSpeed, "ground_speed", "m/s"},
    {IoTarget::kWheelSpeed, "wheel_speed", "rad/s"},
    {IoTarget::kHitchPosition, "hitch_position", "m"},
    {IoTarget::kPressure, "pressure", "Pa"},
    {IoTarget::kDraft, "draft", "N"},
    {IoTarget::kEngineSpeed, "engine_speed", "rpm"},
    {IoTarget::kEngineTorque, "engine_torque", "%"},
};

std::vector<std::string> kind_names() {
  std::vector<std::string> v;
  for (const auto& k : kKinds) v.emplace_back(k.name);
  return v;
}

const codec::MessageInfo& read_frame(TomlReader& t, const std::string& key) {
  const std::string name = t.any_string(key, "frame: a DBC message name (SpeedSensors) or id (0x200)");
  for (const auto& m : db::kMessages) {
    if (name == m.name) return m;
  }
  if (const auto id = parse_can_id(name)) {
    if (const auto* m = db::find_message(*id)) return *m;
  }
  std::string list;
  for (const auto& m : db::kMessages) list += std::string(list.empty() ? "" : ", ") + m.name;
  throw ConfigError(t.where(key) + " = \"" + name + "\" is not a frame of the DBC: " + list);
}

std::int64_t to_ns(double s) { return std::llround(s * 1e9); }

}  // namespace

FaultLayer FaultSpec::layer() const noexcept {
  if (kind <= FaultKind::kFlood) return FaultLayer::kBus;
  if (kind <= FaultKind::kValveSlow) return FaultLayer::kIo;
  return FaultLayer::kProcess;
}

const char* to_string(FaultKind kind) noexcept {
  for (const auto& k : kKinds) {
    if (k.kind == kind) return k.name;
  }
  return "?";
}

const char* to_string(IoTarget target) noexcept {
  if (target == IoTarget::kValve) return "valve";
  for (const auto& s : kSensors) {
    if (s.target == target) return s.name;
  }
  return "?";
}

const char* to_string(ProcessTarget target) noexcept { return target == ProcessTarget::kEcud ? "ecud" : "plantd"; }

std::vector<FaultSpec> read_faults(TomlReader& root, double duration_s) {
  std::vector<FaultSpec> out;
  std::size_t index = 0;
  for (TomlReader& t : root.tables("faults")) {
    ++index;
    FaultSpec f;
    const std::string kind = t.string("kind", kind_names(), "what goes wrong");
    for (const auto& k : kKinds) {
      if (kind == k.name) f.kind = k.kind;
    }
    const double start = t.number("start_s", "s", 0.0, duration_s, "when the fault starts (simulated time)");
    f.start_ns = to_ns(start);
    if (t.has("duration_s")) {
      f.end_ns = f.start_ns + to_ns(t.number("duration_s", "s", 1e-3, 1e6, "how long it lasts (default: to the end)"));
    }
    std::string target;
    switch (f.layer()) {
      case FaultLayer::kBus: {
        if (f.kind == FaultKind::kFlood) {  // a third sender: any identifier, in the DBC or not
          const std::string id = t.any_string("id", "the flooding sender's 11-bit identifier, e.g. \"0x000\"");
          const auto v = parse_can_id(id);
          if (!v) throw ConfigError(t.where("id") + " = \"" + id + "\" is not an 11-bit identifier (0x000..0x7FF)");
          f.frame_id = *v;
          f.rate_Hz = t.number("rate_Hz", "Hz", 1.0, 20000.0, "frames per second of the third sender");
          f.dlc = static_cast<std::uint8_t>(t.has("dlc") ? t.integer("dlc", 0, 8, "DLC of its frames") : 8);
          target = id;
          break;
        }
        const codec::MessageInfo& m = read_frame(t, "frame");
        f.frame_id = m.id;
        target = m.name;
        switch (f.kind) {
          case FaultKind::kDrop:
            if (t.has("burst")) {
              f.burst = t.integer("burst", 1, 1'000'000, "drop this many frames in a row from the start");
              f.probability = 0.0;
            } else {
              f.probability = t.number("probability", "1", 0.0, 1.0, "share of the frames dropped (seeded)");
            }
            break;
          case FaultKind::kDelay:
            f.delay_ns = to_ns(t.number("delay_s", "s", 0.0, 10.0, "added to every frame's transit"));
            if (t.has("jitter_s")) {
              f.jitter_ns = to_ns(t.number("jitter_s", "s", 0.0, 10.0, "plus a uniform random delay up to this"));
            }
            break;
          case FaultKind::kDuplicate:
            f.copies = t.has("copies") ? static_cast<int>(t.integer("copies", 1, 16, "extra copies of each frame")) : 1;
            break;
          case FaultKind::kJumpCounter:
            f.counter_jump = static_cast<int>(t.integer("jump", 2, 15, "added to the alive counter (mod 16)"));
            break;
          case FaultKind::kWrongDlc: {
            f.dlc = static_cast<std::uint8_t>(t.integer("dlc", 0, 8, "the DLC the frame is sent with"));
            if (f.dlc == m.dlc) {
              throw ConfigError(t.where("dlc") + " = " + std::to_string(f.dlc) + " is the frame's own DLC");
            }
            break;
          }
          case FaultKind::kCycleTime: {
            const double cycle = t.number("cycle_s", "s", 1e-3, 10.0, "the sender's cycle time during the fault");
            if (m.cycle_time_ms == 0 || cycle * 1000.0 <= static_cast<double>(m.cycle_time_ms)) {
              throw ConfigError(t.where("cycle_s") + " = " + std::to_string(cycle) + " s: must be longer than " +
                                m.name + "'s cycle of " + std::to_string(m.cycle_time_ms) + " ms (a cyclic frame)");
            }
            f.cycle_ns = to_ns(cycle);
            break;
          }
          case FaultKind::kFlipBits:
          case FaultKind::kForceRaw: {
            const std::string sig = t.any_string("signal", "the signal of the frame (DBC name)");
            for (const auto& s : m.signals) {
              if (sig == s.name) f.signal = &s;
            }
            if (f.signal == nullptr || sig == "Crc" || sig == "AliveCounter") {
              std::string list;
              for (const auto& s : m.signals) {
                if (std::strcmp(s.name, "Crc") != 0 && std::strcmp(s.name, "AliveCounter") != 0) {
                  list += std::string(list.empty() ? "" : ", ") + s.name;
                }
              }
              throw ConfigError(t.where("signal") + " = \"" + sig + "\" is not a data signal of " + m.name + ": " +
                                list);
            }
            if (!f.signal->little_endian) {
              throw ConfigError(t.where("signal") + ": big-endian signals are not supported");
            }
            const std::int64_t full =
                f.signal->length_bits >= 63 ? INT64_MAX : (std::int64_t{1} << f.signal->length_bits) - 1;
            if (f.kind == FaultKind::kFlipBits) {
              f.raw_mask = static_cast<std::uint64_t>(t.integer("mask", 1, full, "raw bits of the signal to invert"));
            } else {
              f.raw_value = t.integer("raw", 0, full, "the raw value the signal is forced to");
            }
            if (t.has("recompute_crc")) {
              f.recompute_crc = t.boolean("recompute_crc", "true: the sender's data is wrong (E2E intact)");
            }
            break;
          }
          default:
            break;
        }
        break;
      }
      case FaultLayer::kIo: {
        if (f.kind == FaultKind::kValveStuck || f.kind == FaultKind::kValveSlow) {
          f.io = IoTarget::kValve;
          target = "valve";
          if (f.kind == FaultKind::kValveSlow) {
            f.time_constant_s = t.number("time_constant_s", "s", 1e-3, 100.0, "first-order lag of the spool");
          }
          break;
        }
        std::vector<std::string> names;
        for (const auto& s : kSensors) names.emplace_back(s.name);
        target = t.string("sensor", names, "the sensor");
        const IoName* io = nullptr;
        for (const auto& s : kSensors) {
          if (target == s.name) io = &s;
        }
        f.io = io->target;
        const std::string unit = io->unit;
        switch (f.kind) {
          case FaultKind::kStuck:
            f.hold = !t.has("value");
            if (!f.hold) f.value = t.number("value", unit, -1e9, 1e9, "the value it is stuck at (default: held)");
            break;
          case FaultKind::kOffset:
            f.value = t.number("offset", unit, -1e9, 1e9, "added to the measurement");
            break;
          case FaultKind::kGain:
            f.value = t.number("gain", "1", -100.0, 100.0, "the measurement is multiplied by it");
            break;
          case FaultKind::kNoise:
            f.value = t.number("sd", unit, 0.0, 1e9, "standard deviation of added white noise (seeded)");
            break;
          default:  // dropout
            break;
        }
        break;
      }
      case FaultLayer::kProcess: {
        target = t.string("process", {"ecud", "plantd"}, "the daemon");
        f.process = target == "ecud" ? ProcessTarget::kEcud : ProcessTarget::kPlantd;
        if (f.kind == FaultKind::kRestart) {
          if (f.process != ProcessTarget::kEcud) throw ConfigError(t.where("process") + ": only ecud can be restarted");
          if (f.end_ns == kForever) {
            throw ConfigError(t.where("duration_s") + ": missing key (a restart needs the time the ECU is down)");
          }
        } else if (f.end_ns != kForever) {
          throw ConfigError(t.where("duration_s") + ": a kill lasts to the end (use kind = \"restart\")");
        }
        break;
      }
    }
    f.label = std::to_string(index) + ": " + kind + " " + target;
    if (t.has("label")) f.label = t.any_string("label", "name of the fault in reports");
    t.finish();
    out.push_back(f);
  }
  return out;
}

std::vector<FaultSpec> read_live_faults(std::string_view toml) {
  auto root = TomlReader::parse(toml, "live fault");
  auto faults = read_faults(root, 1e9);
  root.finish();
  if (faults.empty()) throw ConfigError("live fault: no [[faults]] table");
  return faults;
}

std::string live_label(const std::string& label, const char* who, int n) {
  const auto colon = label.find(": ");
  return "live" + std::string(who) + " " + std::to_string(n) + ": " +
         (colon == std::string::npos ? label : label.substr(colon + 2));
}

std::string live_answer(const std::string& label, std::int64_t start_ns, std::int64_t end_ns) {
  char line[256];
  if (end_ns != kForever) {
    std::snprintf(line, sizeof line, "ok: %s from %.3f s to %.3f s (bench time)", label.c_str(),
                  static_cast<double>(start_ns) * 1e-9, static_cast<double>(end_ns) * 1e-9);
  } else {
    std::snprintf(line, sizeof line, "ok: %s from %.3f s to the end (bench time)", label.c_str(),
                  static_cast<double>(start_ns) * 1e-9);
  }
  return line;
}

std::vector<FaultSpec> faults_of(const std::vector<FaultSpec>& all, FaultLayer layer) {
  std::vector<FaultSpec> v;
  for (const auto& f : all) {
    if (f.layer() == layer) v.push_back(f);
  }
  return v;
}

std::uint64_t get_raw_bits(const CanFrame& f, const codec::SignalInfo& s) noexcept {
  return (codec::load_le64(std::span<const std::uint8_t, 8>(f.data)) >> s.start_bit) & field_mask(s);
}

void set_raw_bits(CanFrame& f, const codec::SignalInfo& s, std::uint64_t raw) noexcept {
  const std::uint64_t mask = field_mask(s);
  const std::uint64_t word = codec::load_le64(std::span<const std::uint8_t, 8>(f.data));
  codec::store((word & ~(mask << s.start_bit)) | ((raw & mask) << s.start_bit), 0, std::span<std::uint8_t, 8>(f.data));
}

std::int64_t SyncClock::observe(const CanFrame& frame) noexcept {
  if (frame.id == db::LockstepSync::kId && e2e::crc_ok(frame)) {
    db::LockstepSync sync;
    if (decode_frame(frame, sync).status == codec::DecodeStatus::kOk) {
      const std::int64_t period = static_cast<std::int64_t>(sync.period_us) * 1000;
      const std::int64_t at = static_cast<std::int64_t>(sync.period_index) * period;
      sync_ns_ = at;
      now_ns_ = at + period;  // the frames after it
      synced_ = true;
      return at;
    }
  }
  return now_ns_;
}

BusFaultInjector::BusFaultInjector(const std::vector<FaultSpec>& faults, std::uint64_t seed) {
  std::uint64_t i = 0;
  for (const auto& f : faults) {
    ++i;
    if (f.layer() != FaultLayer::kBus) continue;
    add(f, seed * 0x9E3779B97F4A7C15ULL + i * 0xD1B54A32D192ED03ULL + 0x5FA17ULL);
  }
  queue_.reserve(kQueueCapacity);
  held_.resize(kSides * kIds);
}

BusFaultInjector::Held& BusFaultInjector::held(Side to, std::uint32_t id) noexcept {
  return held_[static_cast<std::size_t>(to) * kIds + id];
}

void BusFaultInjector::add(const FaultSpec& f, std::uint64_t seed) {
  if (f.layer() != FaultLayer::kBus) return;
  State s{f, std::mt19937_64(seed)};
  if (f.kind == FaultKind::kFlood) {
    s.flood_load = f.rate_Hz * worst_case_frame_bits(f.dlc) / static_cast<double>(db::kBusBitrate_bps);
  }
  faults_.push_back(s);
}

std::int64_t BusFaultInjector::next_due_ns() const noexcept {
  std::int64_t due = kForever;
  for (const auto& d : queue_) due = std::min(due, d.due_ns);
  for (const auto& s : faults_) {
    if (s.spec.kind != FaultKind::kFlood || s.spec.end_ns <= s.spec.start_ns) continue;
    const std::int64_t next = s.spec.start_ns + std::llround(static_cast<double>(s.flood_sent) * 1e9 / s.spec.rate_Hz);
    if (next < s.spec.end_ns) due = std::min(due, next);
  }
  return due;
}

void BusFaultInjector::advance(std::int64_t now_ns, FaultSink& out) noexcept {
  // Delayed frames in the order they are due (equal times: in the order they came).
  while (!queue_.empty()) {
    auto it = std::min_element(queue_.begin(), queue_.end(), [](const Delayed& a, const Delayed& b) {
      return a.due_ns != b.due_ns ? a.due_ns < b.due_ns : a.seq < b.seq;
    });
    if (it->due_ns > now_ns) break;
    const Delayed d = *it;
    queue_.erase(it);
    --held(d.to, d.frame.id).count;
    out.emit(d.to, d.frame);
  }
  // The third sender: its frames up to now, at its rate (id, DLC, a counting payload).
  for (auto& s : faults_) {
    if (s.spec.kind != FaultKind::kFlood || now_ns < s.spec.start_ns) continue;
    const std::int64_t until = std::min(now_ns, s.spec.end_ns - 1);
    const auto due =
        static_cast<std::int64_t>(std::floor(static_cast<double>(until - s.spec.start_ns) * 1e-9 * s.spec.rate_Hz)) + 1;
    for (; s.flood_sent < due; ++s.flood_sent) {
      CanFrame f{};
      f.id = s.spec.frame_id;
      f.dlc = std::min<std::uint8_t>(s.spec.dlc, sizeof f.data);  // validated <= 8; never past the array
      for (std::uint8_t b = 0; b < f.dlc; ++b) f.data[b] = static_cast<std::uint8_t>(s.flood_sent >> (8U * b));
      ++counters_.flood_frames;
      out.emit(Side::kBoth, f);
    }
  }
}

void BusFaultInjector::on_frame(Side to, const CanFrame& frame, std::int64_t now_ns, FaultSink& out) noexcept {
  ++counters_.frames_in;
  // The lockstep clock is the bench's, not the system under test's: no fault touches it (a
  // blocked sync would stop the ECU's time instead of starving it of frames). A frame no bus
  // carries (not 11-bit: every CanBus refuses to deliver one) is passed on for the sink's bus to
  // refuse (the gateway counts a send failure), not faulted.
  if (frame.id == db::LockstepSync::kId || !is_valid(frame)) {
    out.emit(to, frame);
    return;
  }
  CanFrame f = frame;
  bool drop = false, modified = false, reprotect = false;
  int copies = 1;
  std::int64_t delay = 0;
  for (auto& s : faults_) {
    const FaultSpec& spec = s.spec;
    if (!spec.active(now_ns)) continue;
    if (spec.kind == FaultKind::kFlood) {
      // Arbitration: a third sender that fills the bus with a higher-priority id wins every
      // arbitration; a lower-priority frame never gets on the bus (its sender's queue overflows).
      if (s.flood_load >= 1.0 && spec.frame_id < f.id) {
        drop = true;
        ++counters_.blocked_by_flood;
      }
      continue;
    }
    if (spec.frame_id != f.id) continue;
    ++s.seen;
    switch (spec.kind) {
      case FaultKind::kDrop:
        if (spec.burst > 0) {
          drop = drop || s.seen <= spec.burst;
        } else if (spec.probability >= 1.0 ||
                   std::uniform_real_distribution<double>(0.0, 1.0)(s.rng) < spec.probability) {
          drop = true;
        }
        break;
      case FaultKind::kStop:
        drop = true;
        break;
      case FaultKind::kDelay: {
        std::int64_t d = spec.delay_ns;
        if (spec.jitter_ns > 0) {
          d += static_cast<std::int64_t>(std::uniform_int_distribution<std::int64_t>(0, spec.jitter_ns)(s.rng));
        }
        delay += d;
        break;
      }
      case FaultKind::kDuplicate:
        copies += spec.copies;
        break;
      case FaultKind::kCorruptCrc:
        if (f.dlc > 0) f.data[f.dlc - 1] ^= 0xA5U;
        modified = true;
        break;
      case FaultKind::kFreezeCounter:
        if (e2e::is_protectable(f)) {
          if (s.frozen_counter < 0) s.frozen_counter = e2e::alive_counter(f);
          (void)e2e::protect(f, static_cast<std::uint8_t>(s.frozen_counter));
          modified = true;
        }
        break;
      case FaultKind::kJumpCounter:
        if (e2e::is_protectable(f)) {
          (void)e2e::protect(
              f, static_cast<std::uint8_t>(static_cast<unsigned>(e2e::alive_counter(f) + spec.counter_jump) & 0x0FU));
          modified = true;
        }
        break;
      case FaultKind::kWrongDlc:
        for (std::uint8_t b = spec.dlc; b < 8; ++b) f.data[b] = 0;
        f.dlc = spec.dlc;
        modified = true;
        break;
      case FaultKind::kCycleTime:
        if (s.last_forward_ns >= 0 && now_ns - s.last_forward_ns < spec.cycle_ns - spec.cycle_ns / 20) {
          drop = true;
        } else {
          s.last_forward_ns = now_ns;
        }
        break;
      case FaultKind::kFlipBits:
      case FaultKind::kForceRaw:
        if (spec.signal != nullptr) {
          const std::uint64_t raw = get_raw_bits(f, *spec.signal);
          set_raw_bits(
              f, *spec.signal,
              spec.kind == FaultKind::kFlipBits ? raw ^ spec.raw_mask : static_cast<std::uint64_t>(spec.raw_value));
          reprotect = reprotect || spec.recompute_crc;
          modified = true;
        }
        break;
      default:
        break;
    }
  }
  if (reprotect && e2e::is_protectable(f)) (void)e2e::protect(f, e2e::alive_counter(f));
  if (drop) {
    ++counters_.dropped;
    return;
  }
  if (modified) ++counters_.modified;
  if (copies > 1) counters_.duplicated += static_cast<std::uint64_t>(copies - 1);
  // One sender's frames of one id never overtake each other on a bus: while older frames of this
  // id and direction are held (a delay that has just ended, a shorter jitter draw), this one
  // queues behind them, due no earlier than the last of them (equal times go out in the order
  // they came). Its copies share its due time and queue one after the other: adjacent.
  Held& h = held(to, f.id);
  const std::int64_t due = h.count > 0 ? std::max(now_ns + delay, h.last_due_ns) : now_ns + delay;
  for (int c = 0; c < copies; ++c) {
    if (delay <= 0 && h.count == 0) {
      out.emit(to, f);
    } else if (queue_.size() < kQueueCapacity) {
      queue_.push_back({due, seq_++, to, f});
      ++h.count;
      h.last_due_ns = due;
      ++counters_.delayed;
    } else {
      ++counters_.queue_full;  // lost; what follows still waits behind the frames held
    }
  }
}

}  // namespace hil::bridge
