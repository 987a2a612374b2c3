// The fault injector between two nodes, in both of the places a run can have it:
//   FaultyBus    in-process (offline): the plant's and the ECU's endpoints of an in-memory bus are
//                decorated; a frame sent on one goes through the injector before it is delivered.
//                A third endpoint is the flooding sender. Time: the LockstepSync frames (SyncClock).
//   run_gateway  between two buses (SocketCAN interfaces or UDP groups), as `cangw` would sit:
//                plantd on one, ecud on the other (hil-gatewayd). Time: the LockstepSync frames in
//                lockstep, the wall clock since the first frame in real time.
// Both feed the same BusFaultInjector in the same order (the plant's frames of a period, then the
// ECU's answer), so a fault case gives the same reaction offline and in lockstep. Either can also
// tap what was delivered (time, frame, direction) for a test's assertions on bus signals.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "hil/bridge/can_bus.hpp"
#include "hil/bridge/faults.hpp"
#include "hil/runtime/clock.hpp"

namespace hil::bridge {

struct TappedFrame {
  std::int64_t t_ns = 0;
  Side to = Side::kToEcu;
  CanFrame frame{};
};

class FaultyBus final : private FaultSink {
 public:
  // `plant_side`, `ecu_side`, `third`: endpoints of one in-memory bus; `tap` (may be null)
  // collects every delivered frame. All must outlive this object.
  FaultyBus(CanBus& plant_side, CanBus& ecu_side, CanBus& third, BusFaultInjector& injector,
            std::vector<TappedFrame>* tap = nullptr);
  ~FaultyBus() override;
  FaultyBus(const FaultyBus&) = delete;
  FaultyBus& operator=(const FaultyBus&) = delete;

  [[nodiscard]] CanBus& plant_endpoint() noexcept;
  [[nodiscard]] CanBus& ecu_endpoint() noexcept;

 private:
  class Endpoint;
  void emit(Side to, const CanFrame& frame) noexcept override;
  BusStatus on_send(Side to, const CanFrame& frame) noexcept;

  CanBus& plant_side_;
  CanBus& ecu_side_;
  CanBus& third_;
  BusFaultInjector& injector_;
  std::vector<TappedFrame>* tap_;
  SyncClock clock_;
  std::int64_t now_ns_ = 0;  // the time of the frame being sent
  std::unique_ptr<Endpoint> plant_ep_, ecu_ep_;
};

// A control channel of the gateway (live faults, `hil fault`): while `fd()` is readable the
// gateway calls on_readable() between frames with its injector and the present bench time.
class GatewayControl {
 public:
  virtual ~GatewayControl() = default;
  [[nodiscard]] virtual int fd() const noexcept = 0;
  virtual void on_readable(BusFaultInjector& injector, std::int64_t bench_now_ns) noexcept = 0;
};

struct GatewaySettings {
  bool lockstep = false;              // time from LockstepSync, else the wall clock since the first frame
  std::int64_t max_run_ns = 0;        // wall time; 0: until a stop signal
  std::int64_t idle_stop_ns = 0;      // stop after this long with no frame once frames came (0: never)
  GatewayControl* control = nullptr;  // live faults (pollable buses only)
};

struct GatewayRun {
  InjectorCounters injector;
  std::uint64_t to_ecu = 0, to_plant = 0, flood = 0;  // frames sent on each side
  std::uint64_t send_failures = 0;
  std::int64_t last_time_ns = 0;  // the bench time of the last frame
};

// Forwards frames between the plant's bus and the ECU's bus through the injector until a stop
// signal, the wall-time limit or the idle limit. `tap` as for FaultyBus.
[[nodiscard]] GatewayRun run_gateway(CanBus& plant_bus, CanBus& ecu_bus, BusFaultInjector& injector,
                                     runtime::Clock& wall, const GatewaySettings& settings,
                                     std::vector<TappedFrame>* tap = nullptr) noexcept;

}  // namespace hil::bridge
