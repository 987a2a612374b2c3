// The plant and ECU records as CSV: the column tables cover every field of the LCM types (read
// from the .lcm files), and records read back are the records written, bit for bit.
#include "hil/bridge/records.hpp"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "hil/runtime/toml_reader.hpp"

namespace hil::bridge {
namespace {

std::set<std::string> lcm_fields(const std::string& type) {
  std::ifstream in(std::filesystem::path(HIL_SOURCE_DIR) / "bridge" / "lcm" / (type + ".lcm"));
  const std::regex field(R"(^\s*(int8_t|int16_t|int32_t|int64_t|float|double|boolean)\s+(\w+)\s*;)");
  std::set<std::string> names;
  std::string line;
  std::smatch m;
  while (std::getline(in, line)) {
    if (std::regex_search(line, m, field)) names.insert(m[2]);
  }
  return names;
}

template <class R>
std::set<std::string> columns(runtime::CsvTable<R> table) {
  std::set<std::string> names;
  for (const auto& c : table) names.insert(c.name);
  return names;
}

TEST(Records, TheCsvColumnsAreEveryFieldOfTheLcmTypes) {
  const auto plant = lcm_fields("plant_state_t");
  ASSERT_GT(plant.size(), 30u);
  EXPECT_EQ(columns(plant_record_columns()), plant);
  EXPECT_EQ(plant_record_columns().size(), plant.size());
  const auto ecu = lcm_fields("ecu_state_t");
  ASSERT_GT(ecu.size(), 10u);
  EXPECT_EQ(columns(ecu_record_columns()), ecu);
}

TEST(Records, PlantRecordsReadBackBitForBit) {
  std::vector<hil_lcm::plant_state_t> rows(3);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    auto& r = rows[i];
    r.tick = static_cast<std::int64_t>(10 * i);
    r.t_s = 0.01 * static_cast<double>(i);
    r.slip = 0.2 + 1.0 / 3.0 * static_cast<double>(i) * 1e-3;
    r.pressure_Pa = 6.923456789012345e6;
    r.draft_N = -0.0;
    r.valve_forced_neutral = static_cast<std::int8_t>(i % 2);
  }
  const auto path = std::filesystem::temp_directory_path() / ("hil_records_" + std::to_string(::getpid()) + ".csv");
  write_plant_records(path, rows);
  const auto back = read_plant_records(path);
  ASSERT_EQ(back.size(), rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(back[i].tick, rows[i].tick);
    EXPECT_EQ(back[i].t_s, rows[i].t_s);
    EXPECT_EQ(back[i].slip, rows[i].slip);
    EXPECT_EQ(back[i].pressure_Pa, rows[i].pressure_Pa);
    EXPECT_EQ(back[i].valve_forced_neutral, rows[i].valve_forced_neutral);
  }
  std::filesystem::remove(path);
}

// Found by test/fuzz/fuzz_csv: a cell that does not fit its member (1e36 in an int8 column, 2.5
// ticks) was cast regardless (undefined behaviour); it is a ConfigError naming the
// file, line and column.
TEST(Records, PlantRecordCellsThatDoNotFitTheirMemberAreConfigErrors) {
  std::vector<hil_lcm::plant_state_t> rows(1);
  const auto path = std::filesystem::temp_directory_path() / ("hil_records_bad_" + std::to_string(::getpid()) + ".csv");
  write_plant_records(path, rows);
  std::ifstream in(path);
  std::string header, row;
  std::getline(in, header);
  std::getline(in, row);
  in.close();
  const auto cells = [](const std::string& line) {
    std::vector<std::string> out;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) out.push_back(c);
    return out;
  };
  const auto names = cells(header);
  const auto with = [&](const std::string& column, const std::string& value) {
    auto v = cells(row);
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] == column) v[i] = value;
    }
    std::string line;
    for (std::size_t i = 0; i < v.size(); ++i) line += (i ? "," : "") + v[i];
    std::ofstream(path) << header << "\n" << line << "\n";
  };
  for (const auto& [column, value] : std::vector<std::pair<std::string, std::string>>{
           {"valve_forced_neutral", "1e36"}, {"valve_forced_neutral", "128"}, {"tick", "2.5"}, {"tick", "1e19"}}) {
    with(column, value);
    try {
      (void)read_plant_records(path);
      ADD_FAILURE() << column << " = " << value << " was accepted";
    } catch (const runtime::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(":2: " + column + " = \"" + value + "\""), std::string::npos) << e.what();
    }
  }
  with("valve_forced_neutral", "-128");
  EXPECT_EQ(read_plant_records(path).at(0).valve_forced_neutral, -128);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace hil::bridge
