#include "hil/bridge/fault_bus.hpp"

#include <poll.h>

#include <algorithm>
#include <array>

#include "hil/runtime/stop.hpp"

namespace hil::bridge {

// A node's view of the bus: sends go through the injector, receives come from its endpoint.
class FaultyBus::Endpoint final : public CanBus {
 public:
  Endpoint(FaultyBus& owner, CanBus& inner, Side to) noexcept : owner_(owner), inner_(inner), to_(to) {}
  BusStatus send(const CanFrame& frame) noexcept override {
    if (!is_valid(frame)) return BusStatus::kInvalidFrame;
    return owner_.on_send(to_, frame);
  }
  BusStatus receive(CanFrame& frame, RxTimestamp& timestamp) noexcept override {
    return inner_.receive(frame, timestamp);
  }
  bool wait(std::chrono::nanoseconds timeout) noexcept override { return inner_.wait(timeout); }
  BusCounters counters() const noexcept override { return inner_.counters(); }
  const char* name() const noexcept override { return inner_.name(); }

 private:
  FaultyBus& owner_;
  CanBus& inner_;
  Side to_;
};

FaultyBus::FaultyBus(CanBus& plant_side, CanBus& ecu_side, CanBus& third, BusFaultInjector& injector,
                     std::vector<TappedFrame>* tap)
    : plant_side_(plant_side),
      ecu_side_(ecu_side),
      third_(third),
      injector_(injector),
      tap_(tap),
      plant_ep_(std::make_unique<Endpoint>(*this, plant_side, Side::kToEcu)),
      ecu_ep_(std::make_unique<Endpoint>(*this, ecu_side, Side::kToPlant)) {}

FaultyBus::~FaultyBus() = default;

CanBus& FaultyBus::plant_endpoint() noexcept { return *plant_ep_; }
CanBus& FaultyBus::ecu_endpoint() noexcept { return *ecu_ep_; }

BusStatus FaultyBus::on_send(Side to, const CanFrame& frame) noexcept {
  const std::int64_t now = clock_.observe(frame);
  now_ns_ = now;
  injector_.advance(now, *this);
  injector_.on_frame(to, frame, now, *this);
  return BusStatus::kOk;  // a sender does not learn what happened on the wire
}

void FaultyBus::emit(Side to, const CanFrame& frame) noexcept {
  // The plant's endpoint delivers to the ECU (and the third), the ECU's to the plant.
  CanBus& via = to == Side::kToEcu ? plant_side_ : to == Side::kToPlant ? ecu_side_ : third_;
  (void)via.send(frame);
  if (tap_ != nullptr) tap_->push_back({now_ns_, to, frame});
}

namespace {

class GatewaySink final : public FaultSink {
 public:
  GatewaySink(CanBus& plant_bus, CanBus& ecu_bus, GatewayRun& run, std::vector<TappedFrame>* tap) noexcept
      : plant_(plant_bus), ecu_(ecu_bus), run_(run), tap_(tap) {}
  void emit(Side to, const CanFrame& frame) noexcept override {
    if (to != Side::kToPlant) {
      if (ecu_.send(frame) == BusStatus::kOk) {
        ++(to == Side::kBoth ? run_.flood : run_.to_ecu);
      } else {
        ++run_.send_failures;
      }
    }
    if (to != Side::kToEcu) {
      if (plant_.send(frame) == BusStatus::kOk) {
        if (to == Side::kToPlant) ++run_.to_plant;
      } else {
        ++run_.send_failures;
      }
    }
    if (tap_ != nullptr) tap_->push_back({now_ns, to, frame});
  }
  std::int64_t now_ns = 0;

 private:
  CanBus& plant_;
  CanBus& ecu_;
  GatewayRun& run_;
  std::vector<TappedFrame>* tap_;
};

}  // namespace

GatewayRun run_gateway(CanBus& plant_bus, CanBus& ecu_bus, BusFaultInjector& injector, runtime::Clock& wall,
                       const GatewaySettings& settings, std::vector<TappedFrame>* tap) noexcept {
  GatewayRun r;
  GatewaySink sink(plant_bus, ecu_bus, r, tap);
  SyncClock sync;
  const std::int64_t start = wall.now_ns();
  const std::int64_t end = settings.max_run_ns > 0 ? start + settings.max_run_ns : kForever;
  std::int64_t first_frame_wall = -1, last_frame_wall = start;
  const auto bench_time = [&](const CanFrame* f) -> std::int64_t {
    if (settings.lockstep) return f != nullptr ? sync.observe(*f) : sync.now_ns();
    return first_frame_wall < 0 ? 0 : wall.now_ns() - first_frame_wall;
  };
  std::array<pollfd, 3> fds{{{plant_bus.poll_fd(), POLLIN, 0},
                             {ecu_bus.poll_fd(), POLLIN, 0},
                             {settings.control != nullptr ? settings.control->fd() : -1, POLLIN, 0}}};
  const bool pollable = fds[0].fd >= 0 && fds[1].fd >= 0;
  while (!runtime::stop_requested()) {
    const std::int64_t now_wall = wall.now_ns();
    if (now_wall >= end) break;
    if (settings.idle_stop_ns > 0 && first_frame_wall >= 0 && now_wall - last_frame_wall > settings.idle_stop_ns) break;
    // Sleep until a frame arrives or, in real time, the next delayed frame is due (at most 50 ms).
    std::int64_t timeout_ns = 50'000'000;
    if (!settings.lockstep && first_frame_wall >= 0) {
      const std::int64_t due = injector.next_due_ns();
      if (due != kForever) timeout_ns = std::clamp<std::int64_t>(due - bench_time(nullptr), 0, timeout_ns);
    }
    if (pollable) {
      fds[0].revents = fds[1].revents = fds[2].revents = 0;
      (void)::poll(fds.data(), fds.size(), static_cast<int>((timeout_ns + 999'999) / 1'000'000));
      if ((fds[2].revents & POLLIN) != 0) settings.control->on_readable(injector, bench_time(nullptr));
    } else if (!plant_bus.wait(std::chrono::nanoseconds(timeout_ns / 2))) {
      (void)ecu_bus.wait(std::chrono::nanoseconds(timeout_ns / 2));
    }
    // Both sides drained, the plant's first: in lockstep its frames of a period precede the
    // ECU's answer to them.
    for (int side = 0; side < 2; ++side) {
      CanBus& from = side == 0 ? plant_bus : ecu_bus;
      CanFrame f{};
      RxTimestamp ts{};
      while (from.receive(f, ts) == BusStatus::kOk) {
        if (first_frame_wall < 0) first_frame_wall = wall.now_ns();
        last_frame_wall = wall.now_ns();
        const std::int64_t now = bench_time(&f);
        sink.now_ns = now;
        injector.advance(now, sink);
        injector.on_frame(side == 0 ? Side::kToEcu : Side::kToPlant, f, now, sink);
        r.last_time_ns = now;
      }
    }
    if (!settings.lockstep && first_frame_wall >= 0) {
      sink.now_ns = bench_time(nullptr);
      injector.advance(sink.now_ns, sink);
    }
  }
  r.injector = injector.counters();
  return r;
}

}  // namespace hil::bridge
