// libFuzzer target: the scenario loader (config/scenarios/, with `base =` inheritance and
// [[faults]]) and the test-case loader of `hil test` (test/hil/faults/) on any bytes. Next to the
// input sit a valid base scenario (base.toml) and a table (table.csv), so that inputs which refer
// to them reach the code past the reference. Outcome: a scenario / test case, or ConfigError.
// Seed corpus: test/fuzz/corpus/scenario_toml.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.hpp"
#include "hil/plant/scenario.hpp"
#include "hil/runtime/toml_reader.hpp"
#include "hil/tools/test_case.hpp"

namespace {

const std::filesystem::path& scenario_dir() {
  static const std::filesystem::path dir = [] {
    const auto& d = hil::fuzz::work_dir("scenario_toml");
    static constexpr char kBase[] =
        "description = \"base\"\nduration_s = 2.0\n"
        "[soil_specific_resistance]\nkind = \"table\"\nfile = \"table.csv\"\ncolumn = \"k\"\n"
        "[target_slip]\nkind = \"constant\"\nvalue = 0.2\n";
    static constexpr char kTable[] = "t_s,k\n0,50000\n1,60000\n2,55000\n";
    (void)hil::fuzz::write_input(d, "base.toml", reinterpret_cast<const std::uint8_t*>(kBase), sizeof kBase - 1);
    (void)hil::fuzz::write_input(d, "table.csv", reinterpret_cast<const std::uint8_t*>(kTable), sizeof kTable - 1);
    return d;
  }();
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = hil::fuzz::write_input(scenario_dir(), "case.toml", data, size);
  try {
    (void)hil::plant::load_scenario(path);
  } catch (const hil::runtime::ConfigError&) {
  }
  try {
    (void)hil::tools::load_test_case(path);
  } catch (const hil::runtime::ConfigError&) {
  }
  return 0;
}
