// Controllers from libraries (the controller ABI): what a bad library gets (a ConfigError naming
// the file and the reason, before anything runs), the built-ins' own code loaded as a plugin gives
// their results bit for bit, the ECU's guard puts any misbehaving controller into the safe state
// with ControllerFault (and the plant's valve goes neutral), and a plugin's parameters are on the
// bus with ids from its table.
#include <cmath>
#include <cstring>
#include <optional>
#include <string>
#include <variant>

#include <gtest/gtest.h>

#include "../plant/plant_fixture.hpp"
#include "hil/bridge/frame_codec.hpp"
#include "hil/bridge/in_memory_can_bus.hpp"
#include "hil/ecu/design.hpp"
#include "hil/ecu/node.hpp"
#include "hil/runtime/toml_reader.hpp"
#include "hil/tools/offline.hpp"

namespace hil {
namespace {

namespace db = bridge::db;
using runtime::ConfigError;

std::string plugin(const char* name) { return std::string(HIL_PLUGIN_DIR) + "/faulty_" + name + ".so"; }

// The message of the ConfigError that resolving `spec` throws ("" if none).
std::string resolve_error(const std::string& spec) {
  try {
    (void)ecu::ControllerType::resolve(spec);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Plugins, ABadLibraryIsAConfigErrorNamingTheFileAndTheReason) {
  struct Case {
    std::string spec, file, why;
  };
  const Case cases[] = {
      {"plugin:" + plugin("no_get"), plugin("no_get"), "no symbol hil_controller_get"},
      {"plugin:" + plugin("abi_version"), plugin("abi_version"), "ABI version 999, this bench's is 1"},
      {"plugin:" + plugin("min_max"), plugin("min_max"), "min 10 > max 1"},
      {"plugin:" + plugin("default"), plugin("default"), "default 200 outside its range [0, 100]"},
      {"plugin:" + plugin("duplicate"), plugin("duplicate"), "gain_V: a duplicate name"},
      {"plugin:" + plugin("none") + "#nope", plugin("none"), "no controller named nope (it has: well, nan,"},
      {"plugin:/no/such/lib.so", "/no/such/lib.so", "no such controller library"},
      {"plugin:" + std::string(HIL_SOURCE_DIR) + "/README.md", "README.md", "cannot load the controller library"},
      {"plugin:", "plugin:", "no library path"},
      {"lqr", "lqr", "unknown controller"},
  };
  for (const auto& c : cases) {
    const auto e = resolve_error(c.spec);
    EXPECT_NE(e.find(c.file), std::string::npos) << c.spec << ": " << e;
    EXPECT_NE(e.find(c.why), std::string::npos) << c.spec << ": " << e;
  }
  // create() refusing is the ECU's start-up error, with the library's own message.
  const auto cfg = ecu::load_ecu_config(test::config_dir() / "ecu.toml");
  const auto type = ecu::ControllerType::resolve("plugin:" + plugin("create") + "#well");
  try {
    ecu::EcuControllers c(cfg, ecu::nominal_tractor(cfg), &type);
    FAIL() << "create() failed but the ECU was built";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("refuses to be created"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(plugin("create")), std::string::npos) << e.what();
  }
}

TEST(Plugins, AParameterOfAPluginIsCheckedAgainstItsTable) {
  auto cfg = ecu::load_ecu_config(test::config_dir() / "ecu.toml");
  const auto type = ecu::ControllerType::resolve("plugin:" + plugin("none") + "#out-of-range");
  EXPECT_EQ(type.section(), "out_of_range");
  EXPECT_EQ(ecu::controller_parameters(cfg, type), (std::vector<double>{10.0, 2.0}));  // the defaults
  cfg.controller_overrides = {{"out_of_range.gain_V", 25.0}};
  EXPECT_EQ(ecu::controller_parameters(cfg, type), (std::vector<double>{25.0, 2.0}));
  for (const auto& bad : {std::pair<std::string, double>{"out_of_range.gain_V", 101.0},
                          std::pair<std::string, double>{"out_of_range.nope", 1.0}}) {
    cfg.controller_overrides = {bad};
    EXPECT_THROW((void)ecu::controller_parameters(cfg, type), ConfigError) << bad.first;
  }
  // A section or override that no controller of the ECU reads is an error when it is built.
  cfg.controller_overrides = {{"out_of_range.gain_V", 25.0}};
  EXPECT_THROW(ecu::check_controllers(cfg, nullptr), ConfigError);
  EXPECT_NO_THROW(ecu::check_controllers(cfg, &type));
}

std::vector<hil_lcm::plant_state_t> series(const std::string& controller, const std::string& scenario, double s) {
  auto sc = test::scenario(scenario);
  sc.duration_s = s;
  const auto cfg = ecu::load_ecu_config(test::config_dir() / "ecu.toml");
  return tools::run_offline(test::plant_config(), cfg, sc, controller, test::profile("bench"), 3).plant.series;
}

bool same_bits(const std::vector<hil_lcm::plant_state_t>& a, const std::vector<hil_lcm::plant_state_t>& b) {
  if (a.size() != b.size()) return false;
  // Field by field through the LCM encoding (the struct has padding: no memcmp).
  std::vector<char> ea, eb;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ea.resize(static_cast<std::size_t>(a[i].getEncodedSize()));
    eb.resize(static_cast<std::size_t>(b[i].getEncodedSize()));
    if (ea.size() != eb.size()) return false;
    (void)a[i].encode(ea.data(), 0, static_cast<int>(ea.size()));
    (void)b[i].encode(eb.data(), 0, static_cast<int>(eb.size()));
    if (ea != eb) return false;
  }
  return true;
}

// The ABI is complete: the built-ins' own code, compiled into a library and loaded by dlopen, runs
// exactly as the linked-in built-ins (every field of every plant record, bit for bit).
TEST(Plugins, TheBuiltInsLoadedAsAPluginGiveTheirResultsBitForBit) {
  for (const char* name : {"smc", "fuzzy-pid", "pid"}) {
    const auto builtin = series(name, "paper_a_soil_pulse_30s", 12.0);
    const auto loaded =
        series(std::string("plugin:") + HIL_BUILTINS_PLUGIN + "#" + name, "paper_a_soil_pulse_30s", 12.0);
    ASSERT_EQ(builtin.size(), 1200u);
    EXPECT_TRUE(same_bits(builtin, loaded)) << name;
  }
}

struct Recorded {
  tools::OfflineRun run;
  std::vector<hil_lcm::ecu_state_t> ecu;
  std::vector<bridge::TappedFrame> frames;
};

class Capture final : public bridge::TelemetrySink {
 public:
  void write(const bridge::TelemetryItem& item) override {
    if (const auto* e = std::get_if<hil_lcm::ecu_state_t>(&item)) ecu.push_back(*e);
  }
  [[nodiscard]] std::string where() const override { return "capture"; }
  std::vector<hil_lcm::ecu_state_t> ecu;
};

Recorded run_faulty(const std::string& name, double fault_time_s) {
  auto sc = test::scenario("steady");
  sc.duration_s = 5.0;
  auto cfg = ecu::load_ecu_config(test::config_dir() / "ecu.toml");
  const auto type = ecu::ControllerType::resolve("plugin:" + plugin("none") + "#" + name);
  cfg.controller_overrides = {{type.section() + ".fault_time_s", fault_time_s}};
  Capture sink;
  Recorded r;
  r.run = tools::run_offline(test::plant_config(), cfg, sc, type.canonical_spec(), test::profile("bench"), 1, &sink,
                             &r.frames);
  r.ecu = std::move(sink.ecu);
  return r;
}

// Every way a controller can misbehave, each caught by the ECU's guard: the safe state from the
// faulty period on, ControllerFault with its cause in the telemetry and in EcuStatus on the bus,
// the valve neutral at the plant, one fault counted; before the fault it controlled normally.
TEST(Plugins, TheEcuGuardPutsAMisbehavingControllerIntoTheSafeState) {
  struct Case {
    const char* name;
    ecu::ControllerFaultCause cause;
  };
  for (const Case c :
       {Case{"nan", ecu::ControllerFaultCause::kNonFiniteOutput},
        Case{"out-of-range", ecu::ControllerFaultCause::kOutputOutOfRange},
        Case{"fails", ecu::ControllerFaultCause::kStepFailed}, Case{"slow", ecu::ControllerFaultCause::kOverBudget}}) {
    const auto r = run_faulty(c.name, 2.0);
    EXPECT_EQ(r.run.ecu_controller_faults, 1u) << c.name;
    EXPECT_EQ(r.run.ecu_controller_fault_cause, c.cause) << c.name;
    ASSERT_FALSE(r.ecu.empty());
    bool ran_before = false, safe_after = true, neutral_after = true;
    for (const auto& e : r.ecu) {
      const double t = static_cast<double>(e.utime) * 1e-6;
      if (t < 1.99 && e.state == static_cast<std::int8_t>(db::EcuState::kRun) && e.controller_fault == 0) {
        ran_before = true;
      }
      // The slow step trips the guard at its third period in a row over budget (2.02 s).
      if (t > (c.cause == ecu::ControllerFaultCause::kOverBudget ? 2.025 : 2.005)) {
        safe_after = safe_after && e.state == static_cast<std::int8_t>(db::EcuState::kSafe) &&
                     e.controller_fault == static_cast<std::int8_t>(c.cause) && e.controller_faults == 1;
        neutral_after = neutral_after && std::abs(e.valve_V - 2.8f) < 1e-6f;
      }
    }
    EXPECT_TRUE(ran_before) << c.name;
    EXPECT_TRUE(safe_after) << c.name;
    EXPECT_TRUE(neutral_after) << c.name << ": the ECU commands neutral in its safe state";
    // At the plant: the valve driver gets the neutral voltage (after the bench's latency).
    bool plant_neutral = true;
    for (const auto& p : r.run.plant.series) {
      if (p.t_s > 2.2) plant_neutral = plant_neutral && std::abs(p.valve_command_V - 2.8) < 1e-3;
    }
    EXPECT_TRUE(plant_neutral) << c.name;
    // EcuStatus on the bus says so.
    bool status_flag = false;
    for (const auto& f : r.frames) {
      db::EcuStatus st;
      if (f.frame.id != db::EcuStatus::kId ||
          bridge::decode_frame(f.frame, st).status != bridge::codec::DecodeStatus::kOk) {
        continue;
      }
      if (static_cast<double>(f.t_ns) * 1e-9 > 2.2) status_flag = status_flag || st.controller_fault;
      if (static_cast<double>(f.t_ns) * 1e-9 < 1.9) {
        EXPECT_FALSE(st.controller_fault) << c.name;
      }
    }
    EXPECT_TRUE(status_flag) << c.name;
  }
  // The control case: the same law that never misbehaves trips nothing.
  const auto well = run_faulty("well", 2.0);
  EXPECT_EQ(well.run.ecu_controller_faults, 0u);
  EXPECT_EQ(well.run.ecu_periods_in_safe, 0u);
}

// The plugin's parameters on the bus: ids 64.. from its table, a live one written and in effect, a
// configure-time one read-only, the plugin selectable as controller 3.
TEST(Plugins, APluginsParametersAreOnTheBusWithIdsFromItsTable) {
  const auto cfg = ecu::load_ecu_config(test::config_dir() / "ecu.toml");
  const auto op = ecu::nominal_tractor(cfg);
  const auto type = ecu::ControllerType::resolve("plugin:" + plugin("none") + "#well");
  ecu::EcuControllers controllers(cfg, op, &type);
  const auto* gain = controllers.params.find("well.gain_V");
  const auto* when = controllers.params.find("well.fault_time_s");
  ASSERT_NE(gain, nullptr);
  ASSERT_NE(when, nullptr);
  EXPECT_EQ(gain->id, 64);
  EXPECT_EQ(when->id, 65);
  EXPECT_TRUE(gain->live);
  EXPECT_FALSE(when->live);
  EXPECT_NE(controllers.params.find("smc.boundary_layer_psi"), nullptr);  // the built-ins stay
  EXPECT_EQ(ecu::ParamTable::for_controller(&type).all().size(), controllers.params.all().size());

  bridge::InMemoryCanBus bus{2};
  ecu::EcuNode node(bus.endpoint(1), controllers.raw, controllers.params,
                    ecu::ecu_node_settings(cfg, op, ecu::controller_slot(type), 0.2), 0);
  EXPECT_EQ(node.controller_id(), static_cast<db::ControllerId>(ecu::kPluginSlot));
  std::uint8_t counter = 0;
  auto request = [&](std::uint8_t id, bool write, float v) -> std::optional<db::ParamAck> {
    db::ParamSet req;
    req.param_id = id;
    req.param_value = v;
    req.param_operation = write ? db::ParamOperation::kWrite : db::ParamOperation::kRead;
    bridge::CanFrame f{};
    (void)bridge::encode_frame(req, counter, f);
    counter = static_cast<std::uint8_t>((counter + 1) & 0x0F);
    (void)bus.endpoint(0).send(f);
    node.receive(0);
    bridge::RxTimestamp ts{};
    while (bus.endpoint(0).receive(f, ts) == bridge::BusStatus::kOk) {
      db::ParamAck ack;
      if (f.id == db::ParamAck::kId && bridge::decode_frame(f, ack).status == bridge::codec::DecodeStatus::kOk) {
        return ack;
      }
    }
    return std::nullopt;
  };
  auto ack = request(64, false, 0);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->param_status, db::ParamStatus::kAccepted);
  EXPECT_EQ(ack->param_value, 10.0f);
  ack = request(64, true, 20.0f);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->param_status, db::ParamStatus::kAccepted);
  double now = 0;
  ASSERT_TRUE(controllers.raw[ecu::kPluginSlot]->get(0, now));
  EXPECT_EQ(now, 20.0);
  ack = request(64, true, 200.0f);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->param_status, db::ParamStatus::kOutOfRange);
  EXPECT_EQ(ack->param_value, 20.0f);
  ack = request(65, true, 1.0f);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->param_status, db::ParamStatus::kReadOnly);
  EXPECT_EQ(ack->param_value, 2.0f);
  ack = request(66, false, 0);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->param_status, db::ParamStatus::kUnknownId);
}

}  // namespace
}  // namespace hil
