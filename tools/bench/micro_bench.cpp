// Google Benchmark micro-benchmarks of the real-time path: the model's derivative function, one
// plant tick in steady state and across a soil step, each controller's update, and the CAN
// frames (DBC codec with E2E; the UDP bus's msgpack map). `hil_micro_bench` prints them; ctest
// runs it once briefly (label unit: it must run, its numbers are not checked).
#include <filesystem>

#include <benchmark/benchmark.h>

#include "hil/bridge/frame_codec.hpp"
#include "hil/bridge/udp_can_bus.hpp"
#include "hil/ecu/builtins.hpp"
#include "hil/ecu/design.hpp"
#include "hil/plant/assembly.hpp"
#include "hil/plant/config.hpp"
#include "hil/plant/profile.hpp"
#include "hil/plant/scenario.hpp"

namespace {

using namespace hil;

std::filesystem::path config_dir() { return std::filesystem::path(HIL_SOURCE_DIR) / "config"; }

struct Plant {
  plant::PlantConfig cfg = plant::load_plant_config(config_dir() / "plant.toml");
  plant::Profile profile = plant::load_profile(config_dir() / "profiles" / "ideal.toml");
  plant::Scenario scenario;
  plant::PlantAssembly assembly;
  explicit Plant(const char* name)
      : scenario(plant::load_scenario(config_dir() / "scenarios" / (std::string(name) + ".toml"))),
        assembly(cfg, scenario, profile, 1) {}
};

void bm_derivatives(benchmark::State& state) {
  Plant p("steady");
  const plant::State x = p.assembly.integrator().state();
  const plant::PlantInputs u{p.cfg.params.valve.neutral_V, 30000.0};
  plant::State dx;
  for (auto _ : state) {
    p.assembly.model().derivatives(x, u, dx);
    benchmark::DoNotOptimize(dx);
  }
}
BENCHMARK(bm_derivatives);

// One tick as in real time: no promise on the input, so CVODE stops at the tick.
void bm_tick_steady(benchmark::State& state) {
  Plant p("steady");
  auto& integ = p.assembly.integrator();
  for (int k = 0; k < 100; ++k) (void)integ.step_tick();  // past the start-up
  for (auto _ : state) {
    if (integ.step_tick() != plant::StepStatus::kOk) state.SkipWithError("integration failed");
  }
}
BENCHMARK(bm_tick_steady);

// The 20 ticks around the soil step at 2 s (the integrator restarts at the edge); per tick.
void bm_tick_across_soil_step(benchmark::State& state) {
  for (auto _ : state) {
    state.PauseTiming();
    Plant p("soil_step");
    auto& integ = p.assembly.integrator();
    integ.hold_until(1990);
    (void)integ.step_ticks(1990);
    state.ResumeTiming();
    for (int k = 0; k < 20; ++k) {
      if (integ.step_tick() != plant::StepStatus::kOk) state.SkipWithError("integration failed");
    }
  }
  state.SetItemsProcessed(state.iterations() * 20);
}
BENCHMARK(bm_tick_across_soil_step)->Unit(benchmark::kMicrosecond);

// One control period of a built-in controller as the ECU calls it: through its descriptor of the
// controller ABI (ControllerInstance::step: the inputs struct, a function pointer, the adapter), and
// the same C++ object through its virtual update() as the ECU called it before the ABI. The
// difference is the ABI's cost per period.
struct ControllerFixture {
  ecu::EcuConfig cfg = ecu::load_ecu_config(config_dir() / "ecu.toml");
  plant::OperatingState op = ecu::nominal_tractor(cfg);
  hil_calibration cal = ecu::controller_calibration(cfg, op);
};

std::unique_ptr<ecu::SlipController> virtual_controller(std::size_t slot, const ControllerFixture& f) {
  const auto v = ecu::controller_parameters(f.cfg, ecu::ControllerType::builtin(slot));
  if (slot == 0) return std::make_unique<ecu::SlidingModeController>(ecu::smc_params(v.data(), f.cal));
  if (slot == 1) return std::make_unique<ecu::FuzzyPidController>(ecu::fuzzy_pid_params(v.data(), f.cal));
  return std::make_unique<ecu::PidController>(ecu::pid_params(v.data(), f.cal));
}

float moving_slip(float& t) {
  const float slip = 0.2F + 0.02F * (t - static_cast<float>(static_cast<int>(t)));
  t += 0.013F;
  return slip;
}

void bm_controller_step_abi(benchmark::State& state) {
  const ControllerFixture f;
  ecu::EcuControllers controllers(f.cfg, f.op);
  ecu::ControllerInstance& c = *controllers.raw[static_cast<std::size_t>(state.range(0))];
  hil_controller_inputs in{};
  in.period_s = 0.01F;
  in.target_slip = 0.2F;
  in.ecu_state = HIL_ECU_RUN;
  in.ground_speed_mps = 1.9F;
  in.theoretical_speed_mps = 2.4F;
  in.depth_m = 0.25F;
  in.stroke_m = 0.09F;
  in.pressure_Pa = 9e6F;
  in.draft_N = 8000.F;
  in.vertical_force_N = 1000.F;
  in.drive_force_N = 9000.F;
  in.rear_axle_load_N = 60000.F;
  in.front_axle_load_N = 30000.F;
  hil_controller_outputs out{};
  float t = 0.0F;
  for (auto _ : state) {
    in.slip = moving_slip(t);
    benchmark::DoNotOptimize(c.step(in, out));
    benchmark::DoNotOptimize(out.valve_V);
  }
  state.SetLabel(std::string(c.type().name()) + " through the controller ABI");
}
BENCHMARK(bm_controller_step_abi)->DenseRange(0, 2);

void bm_controller_update_virtual(benchmark::State& state) {
  const ControllerFixture f;
  const auto c = virtual_controller(static_cast<std::size_t>(state.range(0)), f);
  ecu::SensorSignals in{0.21F, 1.9F, 2.4F, 0.25F, 0.09F, 9e6F, 8000.F, 1000.F, 9000.F, 60000.F, 30000.F};
  float t = 0.0F;
  for (auto _ : state) {
    in.slip = moving_slip(t);
    benchmark::DoNotOptimize(c->update(in, 0.2F));
    benchmark::DoNotOptimize(c->telemetry());
  }
  state.SetLabel(std::string(c->name()) + " through a C++ virtual call");
}
BENCHMARK(bm_controller_update_virtual)->DenseRange(0, 2);

void bm_frame_encode(benchmark::State& state) {
  bridge::db::SpeedSensors m;
  m.ground_speed_mps = 1.9;
  m.wheel_speed_radps = 1.45;
  m.ground_speed_valid = true;
  m.wheel_speed_valid = true;
  bridge::CanFrame f{};
  std::uint8_t counter = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(bridge::encode_frame(m, counter, f));
    counter = static_cast<std::uint8_t>((counter + 1) & 0xF);
  }
}
BENCHMARK(bm_frame_encode);

void bm_frame_decode(benchmark::State& state) {
  bridge::db::SpeedSensors m;
  m.ground_speed_mps = 1.9;
  m.wheel_speed_radps = 1.45;
  bridge::CanFrame f{};
  (void)bridge::encode_frame(m, 3, f);
  bridge::db::SpeedSensors out;
  for (auto _ : state) {
    benchmark::DoNotOptimize(bridge::decode_frame(f, out));
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(bm_frame_decode);

void bm_udp_datagram_encode(benchmark::State& state) {
  bridge::CanFrame f{};
  f.id = 0x200;
  f.dlc = 8;
  bridge::UdpDatagram d;
  for (auto _ : state) {
    bridge::encode_udp_frame(f, 1797324770.5, "udp://239.74.163.2:43113", d);
    benchmark::DoNotOptimize(d);
  }
}
BENCHMARK(bm_udp_datagram_encode);

void bm_udp_datagram_decode(benchmark::State& state) {
  bridge::CanFrame f{};
  f.id = 0x200;
  f.dlc = 8;
  bridge::UdpDatagram d;
  bridge::encode_udp_frame(f, 1797324770.5, "udp://239.74.163.2:43113", d);
  bridge::CanFrame g{};
  for (auto _ : state) {
    benchmark::DoNotOptimize(bridge::decode_udp_frame(d.bytes.data(), d.size, g));
    benchmark::DoNotOptimize(g);
  }
}
BENCHMARK(bm_udp_datagram_decode);

}  // namespace

BENCHMARK_MAIN();
