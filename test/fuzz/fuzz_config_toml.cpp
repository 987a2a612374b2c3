// libFuzzer target: the TOML configuration loaders (config/plant.toml, ecu.toml, paper.toml and
// the bench profiles) on any bytes. Each loader either returns a configuration or throws
// runtime::ConfigError; anything else (a crash, undefined behaviour, another exception, a hang)
// is a finding. Seed corpus: test/fuzz/corpus/config_toml (the repository's own files).
#include <cstddef>
#include <cstdint>

#include "fuzz_support.hpp"
#include "hil/ecu/config.hpp"
#include "hil/plant/config.hpp"
#include "hil/plant/profile.hpp"
#include "hil/runtime/toml_reader.hpp"
#include "hil/tools/paper_config.hpp"

namespace {

template <class Load>
void expect_config_or_config_error(Load&& load) {
  try {
    (void)load();
  } catch (const hil::runtime::ConfigError&) {
    // The documented outcome of bad input.
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto& dir = hil::fuzz::work_dir("config_toml");
  const auto path = hil::fuzz::write_input(dir, "config.toml", data, size);
  std::vector<hil::runtime::ParamDoc> docs;
  expect_config_or_config_error([&] { return hil::plant::load_plant_config(path, &docs); });
  expect_config_or_config_error([&] { return hil::ecu::load_ecu_config(path); });
  expect_config_or_config_error([&] { return hil::plant::load_profile(path); });
  expect_config_or_config_error([&] { return hil::tools::load_paper_config(path); });
  return 0;
}
