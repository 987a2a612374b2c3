// The operator's tools without a bench: the fault tables the console and hil fault send, the
// catalogue they offer, the parameter names and values they accept, the refusals they print and
// the operator actions hil report lists.
#include <cmath>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "hil/console/live_fault.hpp"
#include "hil/console/operator_log.hpp"
#include "hil/console/param_client.hpp"
#include "hil/runtime/toml_reader.hpp"

namespace {

namespace fs = std::filesystem;
using hil::runtime::ConfigError;
using hil::runtime::TomlReader;

TEST(LiveFault, KeyValuesBecomeOneFaultTableStartingNow) {
  const auto t = hil::console::fault_table({"kind=stop", "frame=SpeedSensors", "duration_s=0.5", "id=0x18F"});
  auto r = TomlReader::parse(t, "t");
  auto faults = r.tables("faults");
  ASSERT_EQ(faults.size(), 1U);
  EXPECT_EQ(faults[0].any_string("kind", ""), "stop");
  EXPECT_EQ(faults[0].any_string("frame", ""), "SpeedSensors");
  EXPECT_EQ(faults[0].any_string("id", ""), "0x18F");  // an id stays a string
  EXPECT_DOUBLE_EQ(faults[0].number("duration_s", "s", 0, 10, ""), 0.5);
  EXPECT_DOUBLE_EQ(faults[0].number("start_s", "s", 0, 10, ""), 0.0);
}

TEST(LiveFault, BadArgumentsAreConfigErrors) {
  EXPECT_THROW((void)hil::console::fault_table({"kind"}), ConfigError);
  EXPECT_THROW((void)hil::console::fault_table({"=stop"}), ConfigError);
  EXPECT_THROW((void)hil::console::fault_table({"ki nd=stop"}), ConfigError);
  EXPECT_THROW((void)hil::console::fault_table({"frame=[1,"}), ConfigError);  // TOML syntax
}

TEST(LiveFault, EveryCatalogueCaseOffersItsFirstFaultStartingNow) {
  const fs::path dir = fs::path(HIL_SOURCE_DIR) / "test" / "hil" / "faults";
  const auto cat = hil::console::fault_catalogue(dir);
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.path().extension() == ".toml" ? 1U : 0U;
  ASSERT_EQ(cat.size(), files);  // every case of the catalogue has a [[faults]] table
  for (const auto& c : cat) {
    SCOPED_TRACE(c.name);
    EXPECT_FALSE(c.description.empty());
    auto r = TomlReader::parse(c.table, c.name);
    auto faults = r.tables("faults");
    ASSERT_EQ(faults.size(), 1U);
    EXPECT_DOUBLE_EQ(faults[0].number("start_s", "s", 0, 1e6, ""), 0.0);
    EXPECT_FALSE(faults[0].any_string("kind", "").empty());
  }
  EXPECT_THROW((void)hil::console::catalogue_fault(fs::path(HIL_SOURCE_DIR) / "config" / "scenarios" / "steady.toml"),
               ConfigError);
}

TEST(LiveFault, NoRunIsAnswerThree) {
  const auto a = hil::console::send_live_fault(fs::temp_directory_path() / "no such run", "[[faults]]\n", 0.1);
  EXPECT_EQ(a.code, 3);
  EXPECT_NE(a.text.find("fault.control"), std::string::npos);
}

TEST(Params, NamesValuesAndRefusals) {
  const auto& psi = hil::console::param_named(hil::ecu::ParamTable::builtin(), "smc.boundary_layer_psi");
  EXPECT_FLOAT_EQ(hil::console::param_value(psi, "0.25"), 0.25f);
  EXPECT_THROW((void)hil::console::param_value(psi, "0.25x"), ConfigError);
  EXPECT_THROW((void)hil::console::param_value(psi, ""), ConfigError);
  try {
    (void)hil::console::param_named(hil::ecu::ParamTable::builtin(), "smc.nope");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("smc.boundary_layer_psi"), std::string::npos);  // lists the names
  }
  const auto& ctl = hil::console::param_named(hil::ecu::ParamTable::builtin(), "controller");
  EXPECT_FLOAT_EQ(hil::console::param_value(ctl, "pid"), 2.0f);
  hil::bridge::db::ParamAck ack;
  ack.param_status = hil::bridge::db::ParamStatus::kOutOfRange;
  ack.param_value = 0.3f;
  const auto why = hil::console::refusal_text(psi, ack);
  EXPECT_NE(why.find("out of range [1e-05, 1]"), std::string::npos) << why;
  EXPECT_NE(why.find("in effect: 0.3"), std::string::npos) << why;
}

TEST(OperatorLog, ActionsAreTheOperatorEventsInOrder) {
  std::vector<hil_lcm::run_event_t> ev(4);
  ev[0].kind = hil_lcm::run_event_t::RUN_START;
  ev[1].kind = hil_lcm::run_event_t::OPERATOR_ACTION;
  ev[1].text = "set a";
  ev[2].kind = hil_lcm::run_event_t::TARGET_EDGE;
  ev[3].kind = hil_lcm::run_event_t::OPERATOR_ACTION;
  ev[3].text = "set b";
  const auto a = hil::console::operator_actions(ev);
  ASSERT_EQ(a.size(), 2U);
  EXPECT_EQ(a[0].text, "set a");
  EXPECT_EQ(a[1].text, "set b");
}

}  // namespace
