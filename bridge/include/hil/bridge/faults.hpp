// The bench's one fault model. A fault schedule (the `[[faults]]` tables of a scenario, validated
// like every config) lists faults with a start, a duration and parameters, each on one layer:
//   bus      per frame id: drop (a rate or a burst), delay (+ seeded jitter), duplicate, corrupt the
//            CRC, freeze or jump the alive counter, stop, wrong DLC, a longer cycle time, flip or
//            force a signal's raw bits, and a flooding third sender. Applied by BusFaultInjector,
//            the same code in the offline run (FaultyBus, in-process) and in the gateway daemon
//            between two buses (hil-gatewayd), so a case reacts the same in both.
//   io       the plant's sensors and valve (plant/io_faults.hpp): stuck, offset, gain, noise burst,
//            dropout; valve stuck or slow.
//   process  kill -9 of ecud or plantd, a restart of ecud (hil run / hil test; offline the ECU task
//            stops and a new one starts).
// Configure-time code (read_faults) allocates and throws; the injector is real-time safe after
// construction (fixed queues, no exceptions).
#pragma once

#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "hil/bridge/can_frame.hpp"
#include "hil/bridge/codec_support.hpp"

namespace hil::runtime {
class TomlReader;
}

namespace hil::bridge {

enum class FaultLayer : std::uint8_t { kBus, kIo, kProcess };

enum class FaultKind : std::uint8_t {
  // bus
  kDrop,
  kDelay,
  kDuplicate,
  kCorruptCrc,
  kFreezeCounter,
  kJumpCounter,
  kStop,
  kWrongDlc,
  kCycleTime,
  kFlipBits,
  kForceRaw,
  kFlood,
  // io
  kStuck,
  kOffset,
  kGain,
  kNoise,
  kDropout,
  kValveStuck,
  kValveSlow,
  // process
  kKill,
  kRestart,
};

// The sensors an I/O fault can act on (what the sensor frames carry) and the valve.
enum class IoTarget : std::uint8_t {
  kGroundSpeed,
  kWheelSpeed,
  kHitchPosition,
  kPressure,
  kDraft,
  kEngineSpeed,
  kEngineTorque,
  kValve,
};

enum class ProcessTarget : std::uint8_t { kEcud, kPlantd };

inline constexpr std::int64_t kForever = std::numeric_limits<std::int64_t>::max();

struct FaultSpec {
  std::string label;  // for reports: "[[faults]] 2: stop SpeedSensors"
  FaultKind kind = FaultKind::kDrop;
  std::int64_t start_ns = 0;
  std::int64_t end_ns = kForever;  // exclusive; kForever: to the end of the run
  // bus
  std::uint32_t frame_id = 0;
  const codec::SignalInfo* signal = nullptr;  // flip_bits, force_raw
  double probability = 1.0;                   // drop: per frame
  std::int64_t burst = 0;                     // drop: the first N frames from the start (0: use probability)
  std::int64_t delay_ns = 0, jitter_ns = 0;   // delay
  int copies = 1;                             // duplicate: extra copies of each frame
  int counter_jump = 0;                       // jump_counter: added to the alive counter
  std::uint8_t dlc = 0;                       // wrong_dlc
  std::int64_t cycle_ns = 0;                  // cycle_time: the sender's new (longer) cycle
  std::uint64_t raw_mask = 0;                 // flip_bits: raw bits of the signal to invert
  std::int64_t raw_value = 0;                 // force_raw
  bool recompute_crc = true;                  // flip/force: the sender's data is wrong, its E2E is intact
  double rate_Hz = 0.0;                       // flood: frames per second
  // io
  IoTarget io = IoTarget::kGroundSpeed;
  double value = 0.0;            // stuck: the value (NaN: the one at the fault's start); offset; gain; noise sd
  bool hold = true;              // stuck without a value
  double time_constant_s = 0.0;  // valve_slow
  // process
  ProcessTarget process = ProcessTarget::kEcud;

  [[nodiscard]] FaultLayer layer() const noexcept;
  [[nodiscard]] bool active(std::int64_t now_ns) const noexcept { return now_ns >= start_ns && now_ns < end_ns; }
};

[[nodiscard]] const char* to_string(FaultKind kind) noexcept;
[[nodiscard]] const char* to_string(IoTarget target) noexcept;
[[nodiscard]] const char* to_string(ProcessTarget target) noexcept;

// The [[faults]] tables of `root` (none: empty). `duration_s` bounds the start times. Throws
// ConfigError naming the file, the table, the key and the value.
[[nodiscard]] std::vector<FaultSpec> read_faults(runtime::TomlReader& root, double duration_s);

// A live fault (`hil fault`, the console): the text of [[faults]] tables, read exactly as a
// scenario's (start_s counted from the moment it is taken). ConfigError if it is not, or has none.
[[nodiscard]] std::vector<FaultSpec> read_live_faults(std::string_view toml);
// Its label in the run: "3: stop SpeedSensors" (its table's number) -> "live<who> <n>: stop
// SpeedSensors" (`who`: "" for the gateway's bus faults, " io" for plantd's, " process" for hil
// run's; `n` the count of the one applying it).
[[nodiscard]] std::string live_label(const std::string& label, const char* who, int n);
// The answer to the sender of a taken live fault: "ok: <label> from <start> s to <end> s (bench
// time)" (or "... to the end").
[[nodiscard]] std::string live_answer(const std::string& label, std::int64_t start_ns, std::int64_t end_ns);

// The faults of one layer.
[[nodiscard]] std::vector<FaultSpec> faults_of(const std::vector<FaultSpec>& all, FaultLayer layer);

// Raw bits of a little-endian signal in a frame's payload.
[[nodiscard]] std::uint64_t get_raw_bits(const CanFrame& f, const codec::SignalInfo& s) noexcept;
void set_raw_bits(CanFrame& f, const codec::SignalInfo& s, std::uint64_t raw) noexcept;

// Time of a frame stream whose clock is the plant's LockstepSync (offline and lockstep runs):
// the sync of period k is at k * period, the frames after it belong to period k + 1 (as the ECU
// task stamps them). Before the first sync: 0.
class SyncClock {
 public:
  // The time of `frame`, observing it.
  std::int64_t observe(const CanFrame& frame) noexcept;
  [[nodiscard]] std::int64_t now_ns() const noexcept { return now_ns_; }
  // The time of the last sync (the period the plant has reached).
  [[nodiscard]] std::int64_t last_sync_ns() const noexcept { return sync_ns_; }
  [[nodiscard]] bool synced() const noexcept { return synced_; }

 private:
  std::int64_t now_ns_ = 0, sync_ns_ = 0;
  bool synced_ = false;
};

// Where the injector sends a frame: to the ECU's side (a frame from the plant or the host), to
// the plant's side (a frame from the ECU), or, from the flooding third sender, to both.
enum class Side : std::uint8_t { kToEcu, kToPlant, kBoth };

struct InjectorCounters {
  std::uint64_t frames_in = 0;
  std::uint64_t dropped = 0;
  std::uint64_t delayed = 0;
  std::uint64_t duplicated = 0;
  std::uint64_t modified = 0;
  std::uint64_t flood_frames = 0;
  std::uint64_t blocked_by_flood = 0;  // lost arbitration to a saturating flood
  std::uint64_t queue_full = 0;        // delayed frames dropped: the delay queue was full
};

class FaultSink {
 public:
  virtual ~FaultSink() = default;
  virtual void emit(Side to, const CanFrame& frame) noexcept = 0;
};

// What each bus fault guarantees (docs/testing.md; test/bridge/faults_property_test.cpp checks
// them over random schedules). A fault acts on a frame when the frame arrives inside its window
// [start, end) (a zero-length window never); "its id" is the fault's frame id.
//   every kind      One sender's frames of one id and direction never overtake each other (as on
//                   a bus): a frame that arrives while older frames of its id and direction are
//                   held is held behind them, out no earlier than the last of them. A frame
//                   outside every window, with none of its id held, passes unchanged at once.
//                   No fault invents a frame of a sender's id; flood is the one that adds frames.
//   drop, stop      only remove frames of their id (drop: the first `burst`, or each with its
//                   seeded probability).
//   cycle_time      only removes frames of its id: one passes per new cycle.
//   delay           holds every frame of its id by delay_s plus a seeded uniform draw in
//                   [0, jitter_s] (overlapping delays add up), then delivers it exactly once, in
//                   order; lost only when the queue (kQueueCapacity frames) is full, counted in
//                   queue_full. A jitter draw shorter than the previous frame's does not reorder.
//   duplicate       emits `copies` extra copies right after each frame of its id (adjacent, also
//                   when delayed).
//   corrupt_crc, freeze_counter, jump_counter, wrong_dlc, flip_bits, force_raw
//                   modify frames of their id only (never their id or order).
//   flood           adds frames of its own id to both sides, at its rate, only inside its window
//                   (released by advance()); saturating the bus with a higher priority, it
//                   removes the frames of lower priority (counted in blocked_by_flood).
//   LockstepSync    never touched: out at once, unchanged, whatever the schedule.
// Deterministic: the same schedule and seed give the same frames at the same times.
class BusFaultInjector {
 public:
  static constexpr std::size_t kQueueCapacity = 4096;

  // `faults`: the schedule (faults of other layers are ignored); `seed`: the run's seed (each
  // fault draws from its own stream).
  BusFaultInjector(const std::vector<FaultSpec>& faults, std::uint64_t seed);

  // Adds a fault during the run (a live fault: `hil fault`); its random stream from `seed`.
  // Allocates: outside the frame path's real-time guarantees (the gateway calls it between frames).
  void add(const FaultSpec& fault, std::uint64_t seed);
  // Releases every delayed frame due at `now_ns` and the flood frames up to it.
  void advance(std::int64_t now_ns, FaultSink& out) noexcept;
  // One frame on its way to `to` at `now_ns` (call advance(now_ns) first).
  void on_frame(Side to, const CanFrame& frame, std::int64_t now_ns, FaultSink& out) noexcept;
  // The earliest time something is due (a delayed frame, a flood frame); kForever: nothing.
  [[nodiscard]] std::int64_t next_due_ns() const noexcept;

  [[nodiscard]] bool empty() const noexcept { return faults_.empty(); }
  [[nodiscard]] const InjectorCounters& counters() const noexcept { return counters_; }

 private:
  struct State {
    FaultSpec spec;
    std::mt19937_64 rng;
    std::int64_t seen = 0;              // frames of this id since the start
    std::int64_t last_forward_ns = -1;  // cycle_time
    int frozen_counter = -1;            // freeze_counter
    std::int64_t flood_sent = 0;        // flood
    double flood_load = 0.0;            // flood: share of the bus it takes
  };
  struct Delayed {
    std::int64_t due_ns = 0;
    std::uint64_t seq = 0;
    Side to = Side::kToEcu;
    CanFrame frame{};
  };
  // The frames of one id and direction in the queue, and the due time of the newest of them.
  struct Held {
    std::uint32_t count = 0;
    std::int64_t last_due_ns = 0;
  };
  static constexpr std::size_t kSides = 3;                 // Side's values
  static constexpr std::size_t kIds = kMaxStandardId + 1;  // 11-bit identifiers

  [[nodiscard]] Held& held(Side to, std::uint32_t id) noexcept;

  std::vector<State> faults_;
  std::vector<Delayed> queue_;  // capacity fixed at construction
  std::vector<Held> held_;      // [to * kIds + id], sized at construction (96 KiB)
  std::uint64_t seq_ = 0;
  InjectorCounters counters_{};
};

}  // namespace hil::bridge
