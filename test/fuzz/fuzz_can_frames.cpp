// libFuzzer target: the receive path of both nodes — frame decoder, E2E checker (CRC, alive
// counter, timeouts), the ECU's input processing, state machine and controllers, and the plant's
// command handling — fed any sequence of frames, as a third node on the bus could send them.
//
// Input: records of 12 bytes, one frame each, 1 ms apart:
//   [0] flags: bit 0 protect (write a valid alive counter (bits 4..7) and CRC, so that the
//       decoded values reach the controllers), bit 1 run an ECU period after it,
//       bit 2 let the plant receive and apply after it
//   [1] [2] id: bit 7 of [1] set -> the bench's ids (kMessages[[2] % count]), else the raw 11 bits
//   [3] DLC (0..15, as a CAN controller's 4-bit field; above 8 is not a Classical CAN frame)
//   [4..11] data
// Every 10 ms the ECU runs its period regardless. What must hold, whatever arrives: every frame
// the ECU sends decodes with its signals in the DBC range (it never commands a NaN or a voltage
// outside the valve's range), and the plant applies a finite voltage.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "hil/bridge/can_db.hpp"
#include "hil/bridge/e2e.hpp"
#include "hil/bridge/frame_codec.hpp"
#include "hil/bridge/in_memory_can_bus.hpp"
#include "hil/ecu/config.hpp"
#include "hil/ecu/design.hpp"
#include "hil/ecu/node.hpp"
#include "hil/plant/assembly.hpp"
#include "hil/plant/config.hpp"
#include "hil/plant/node.hpp"
#include "hil/plant/profile.hpp"
#include "hil/plant/scenario.hpp"
#include "hil/runtime/toml_reader.hpp"

namespace {

namespace db = hil::bridge::db;
constexpr std::int64_t kMs = 1'000'000;
constexpr std::size_t kRecord = 12;

// Loaded once: the repository's own configuration (as `hil` loads it).
struct Setup {
  std::filesystem::path dir = hil::runtime::default_config_dir();
  hil::plant::PlantConfig plant_cfg = hil::plant::load_plant_config(dir / "plant.toml");
  hil::plant::Profile profile = hil::plant::load_profile(dir / "profiles" / "ideal.toml");
  hil::plant::Scenario scenario = hil::plant::load_scenario(dir / "scenarios" / "steady.toml");
  hil::ecu::EcuConfig ecu_cfg = hil::ecu::load_ecu_config(dir / "ecu.toml");
  hil::plant::OperatingState tractor = hil::ecu::nominal_tractor(ecu_cfg);
  hil::plant::PlantAssembly assembly{plant_cfg, scenario, profile, 1};
};

Setup& setup() {
  static Setup s;
  return s;
}

// The ECU's frames must be well-formed whatever it was fed.
void check_sent(const hil::bridge::CanFrame& f) {
  if (!hil::bridge::is_valid(f)) std::abort();
  hil::bridge::codec::DecodeResult r;
  if (f.id == db::ValveCommand::kId) {
    db::ValveCommand m{};
    r = hil::bridge::decode_frame(f, m);
  } else if (f.id == db::EcuStatus::kId) {
    db::EcuStatus m{};
    r = hil::bridge::decode_frame(f, m);
  } else if (f.id == db::ParamAck::kId) {
    db::ParamAck m{};
    r = hil::bridge::decode_frame(f, m);
  } else {
    std::abort();  // the ECU sends nothing else
  }
  if (r.status != hil::bridge::codec::DecodeStatus::kOk || r.out_of_range_signals != 0) std::abort();
  if (hil::bridge::e2e::frame_crc(f) != f.data[f.dlc - 1U]) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Setup& s = setup();
  hil::bridge::InMemoryCanBus bus{3, 1024};
  hil::ecu::EcuControllers controllers{s.ecu_cfg, s.tractor};
  hil::ecu::EcuNode ecu{bus.endpoint(1), controllers.raw, controllers.params,
                        hil::ecu::ecu_node_settings(s.ecu_cfg, s.tractor, db::ControllerId::kSmc, 0.2), 0};
  hil::plant::PlantNode plant{s.assembly.integrator(), bus.endpoint(0), hil::plant::PlantNodeSettings{}, 0};
  hil::bridge::CanBus& tester = bus.endpoint(2);

  std::int64_t tick = 0;
  for (std::size_t at = 0; at + kRecord <= size; at += kRecord, ++tick) {
    const std::uint8_t* r = data + at;
    const std::int64_t now = tick * kMs;
    bus.set_time_ns(now);
    hil::bridge::CanFrame f{};
    f.id = (r[1] & 0x80U) != 0 ? db::kMessages[r[2] % db::kMessages.size()].id
                               : ((static_cast<std::uint32_t>(r[1] & 0x07U) << 8U) | r[2]);
    f.dlc = static_cast<std::uint8_t>(r[3] & 0x0FU);
    for (int i = 0; i < 8; ++i) f.data[i] = r[4 + i];
    if ((r[0] & 0x01U) != 0 && hil::bridge::e2e::is_protectable(f)) {
      hil::bridge::e2e::protect(f, static_cast<std::uint8_t>(r[0] >> 4U));
    }
    // The bus carries Classical CAN frames only (SocketCAN and the UDP decoder refuse others);
    // the nodes get the frame as any sender could put it on the wire.
    if (hil::bridge::is_valid(f)) (void)tester.send(f);
    if ((r[0] & 0x02U) != 0 || tick % 10 == 9) {
      ecu.receive(now);
      ecu.run_period(now);
    }
    if ((r[0] & 0x04U) != 0) {
      (void)plant.receive(now);
      const hil::plant::AppliedCommand a = plant.apply(tick, now);
      if (!std::isfinite(a.voltage_V) || !std::isfinite(a.command_V)) std::abort();
    }
    hil::bridge::CanFrame sent{};
    hil::bridge::RxTimestamp ts{};
    while (tester.receive(sent, ts) == hil::bridge::BusStatus::kOk) {
      if (sent.id == db::ValveCommand::kId || sent.id == db::EcuStatus::kId || sent.id == db::ParamAck::kId) {
        check_sent(sent);
      }
    }
  }
  // What the ECU last commanded fits the DBC signal as it is (NaN or out of range would saturate).
  db::ValveCommand last{};
  last.valve_voltage_V = ecu.last_valve_V();
  hil::bridge::CanFrame encoded{};
  if (!hil::bridge::encode_frame(last, 0, encoded).ok()) std::abort();
  return 0;
}
