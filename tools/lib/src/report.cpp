#include "hil/tools/report.hpp"

#include <cmath>
#include <memory>

#include "hil/config/scenario.hpp"
#include "hil/config/toml_reader.hpp"

namespace hil::tools {

void write_run_csv(const std::string& path, const ClosedLoopResult& r) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "w"), &std::fclose);
  if (!f) throw config::ConfigError(path + ": cannot open for writing");
  std::fprintf(f.get(), "t_s,slip,target_slip,depth_m,stroke_m,draft_N,pressure_Pa,soil_k_N_per_m2,valve_V\n");
  for (const auto& s : r.samples) {
    // Round-trip precision: a series read back gives the same metrics as the run that wrote it.
    std::fprintf(f.get(), "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", s.t_s, s.slip, s.target_slip,
                 s.depth_m, s.stroke_m, s.draft_N, s.pressure_Pa, s.soil_k_N_per_m2, s.valve_V);
  }
}

std::vector<RunSample> read_run_csv(const std::string& path) {
  std::vector<double> t;
  std::vector<std::vector<double>> cols(8);
  const char* names[8] = {"slip", "target_slip", "depth_m", "stroke_m", "draft_N", "pressure_Pa", "soil_k_N_per_m2", "valve_V"};
  for (int i = 0; i < 8; ++i) config::read_csv_series(path, names[i], t, cols[static_cast<std::size_t>(i)]);
  std::vector<RunSample> out(t.size());
  for (std::size_t k = 0; k < t.size(); ++k) {
    out[k] = {t[k], cols[0][k], cols[1][k], cols[2][k], cols[3][k], cols[4][k], cols[5][k], cols[6][k], cols[7][k]};
  }
  return out;
}

namespace {
std::string cell(double v, const char* fmt) {
  if (!std::isfinite(v)) return "-";
  char b[64];
  std::snprintf(b, sizeof b, fmt, v);
  return b;
}
}  // namespace

void print_metrics_table(std::FILE* out, const std::vector<std::pair<std::string, Metrics>>& rows) {
  std::fprintf(out, "%-30s %8s %9s %8s %8s %8s %7s %7s %7s %7s %8s %8s\n", "", "MAD", "variance", "max dev",
               "resp [s]", "overshoot", "d max", "d min", "x max", "x min", "R_H max", "R_H min");
  std::fprintf(out, "%-30s %8s %9s %8s %8s %8s %7s %7s %7s %7s %8s %8s\n", "", "slip", "slip", "slip", "", "slip",
               "[cm]", "[cm]", "[cm]", "[cm]", "[N]", "[N]");
  for (const auto& [label, m] : rows) {
    std::fprintf(out, "%-30s %8s %9s %8s %8s %8s %7s %7s %7s %7s %8s %8s\n", label.c_str(),
                 cell(m.mad, "%.4f").c_str(), cell(m.variance, "%.5f").c_str(), cell(m.max_dev, "%.3f").c_str(),
                 cell(m.response_time_s, "%.2f").c_str(), cell(m.overshoot, "%.3f").c_str(),
                 cell(m.depth_cm_max, "%.2f").c_str(), cell(m.depth_cm_min, "%.2f").c_str(),
                 cell(m.stroke_cm_max, "%.2f").c_str(), cell(m.stroke_cm_min, "%.2f").c_str(),
                 cell(m.draft_N_max, "%.0f").c_str(), cell(m.draft_N_min, "%.0f").c_str());
  }
}

}  // namespace hil::tools
