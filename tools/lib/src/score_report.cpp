#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "hil/ecu/controller_abi.hpp"
#include "hil/runtime/output.hpp"
#include "hil/runtime/toml_reader.hpp"
#include "hil/tools/score.hpp"
#include "hil/tools/statistics.hpp"
#include "hil/tools/suite.hpp"

namespace hil::tools {
namespace {

namespace fs = std::filesystem;
using runtime::Json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kResamples = 2000;
constexpr std::uint64_t kBootstrapSeed = 20261219;
constexpr double kConfidence = 0.95;

std::string fmt(const char* f, double v) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

double mean_of(const std::vector<double>& v, const std::vector<std::size_t>* pick = nullptr) {
  double s = 0.0;
  std::size_t n = 0;
  const std::size_t m = pick ? pick->size() : v.size();
  for (std::size_t j = 0; j < m; ++j) {
    const double x = v[pick ? (*pick)[j] : j];
    if (std::isfinite(x)) {
      s += x;
      ++n;
    }
  }
  return n > 0 ? s / static_cast<double>(n) : kNaN;
}

// One KPI's score of a controller against the reference (floors and clip: suite.toml).
double kpi_score(const Suite& suite, int k, double ctrl, double ref) {
  if (!std::isfinite(ctrl) || !std::isfinite(ref)) return kNaN;
  const double floor = suite.floors[static_cast<std::size_t>(k)];
  const double s =
      kpi_info(k).higher_better ? 100.0 * (ctrl + floor) / (ref + floor) : 100.0 * (ref + floor) / (ctrl + floor);
  return std::clamp(s, suite.kpi_score_min, suite.kpi_score_max);
}

// x[row][family][kpi][seed]: the family's KPI of a seed (the mean over its runs).
using Table = std::vector<std::vector<std::vector<std::vector<double>>>>;

struct Scores {
  std::vector<std::vector<double>> family;  // [row][family]
  std::vector<double> overall;              // [row]
};

// The scores of every row from the seeds picked (the reference's means from the same seeds).
Scores scores_of(const Suite& suite, const Table& x, const std::vector<std::size_t>& pick) {
  const std::size_t rows = x.size(), fams = suite.families.size();
  Scores s{std::vector<std::vector<double>>(rows, std::vector<double>(fams, kNaN)), std::vector<double>(rows, kNaN)};
  for (std::size_t f = 0; f < fams; ++f) {
    std::vector<double> ref(kKpiCount);
    for (int k = 0; k < kKpiCount; ++k) {
      ref[static_cast<std::size_t>(k)] = mean_of(x[0][f][static_cast<std::size_t>(k)], &pick);
    }
    for (std::size_t r = 0; r < rows; ++r) {
      double sum = 0.0, wsum = 0.0;
      for (int k = 0; k < kKpiCount; ++k) {
        const auto ku = static_cast<std::size_t>(k);
        const double w = suite.families[f].weights[ku];
        if (!(w > 0)) continue;
        const double v = kpi_score(suite, k, mean_of(x[r][f][ku], &pick), ref[ku]);
        if (!std::isfinite(v)) continue;
        sum += w * v;
        wsum += w;
      }
      s.family[r][f] = wsum > 0 ? sum / wsum : kNaN;
    }
  }
  for (std::size_t r = 0; r < rows; ++r) {
    double sum = 0.0, wsum = 0.0;
    for (std::size_t f = 0; f < fams; ++f) {
      if (!std::isfinite(s.family[r][f]) || !(suite.families[f].weight > 0)) continue;
      sum += suite.families[f].weight * s.family[r][f];
      wsum += suite.families[f].weight;
    }
    s.overall[r] = wsum > 0 ? sum / wsum : kNaN;
  }
  return s;
}

// One seed's overall score of row r: its own KPIs against the reference's means over all seeds.
// ref_means[f][k]: the reference's KPI means over all seeds (computed once by the caller).
double seed_score(const Suite& suite, const Table& x, const std::vector<std::vector<double>>& ref_means, std::size_t r,
                  std::size_t seed) {
  double sum = 0.0, wsum = 0.0;
  for (std::size_t f = 0; f < suite.families.size(); ++f) {
    double fs_ = 0.0, fw = 0.0;
    for (int k = 0; k < kKpiCount; ++k) {
      const auto ku = static_cast<std::size_t>(k);
      const double w = suite.families[f].weights[ku];
      if (!(w > 0)) continue;
      const double v = kpi_score(suite, k, x[r][f][ku][seed], ref_means[f][ku]);
      if (!std::isfinite(v)) continue;
      fs_ += w * v;
      fw += w;
    }
    if (fw > 0 && suite.families[f].weight > 0) {
      sum += suite.families[f].weight * fs_ / fw;
      wsum += suite.families[f].weight;
    }
  }
  return wsum > 0 ? sum / wsum : kNaN;
}

std::pair<double, double> interval(const std::vector<double>& v) {
  std::vector<double> finite;
  for (const double x : v) {
    if (std::isfinite(x)) finite.push_back(x);
  }
  const double a = (1.0 - kConfidence) / 2.0 * 100.0;
  return {percentile(finite, a), percentile(finite, 100.0 - a)};
}

std::string fingerprint_of(const fs::path& p) {
  try {
    return file_fingerprint(p);
  } catch (const std::exception&) {
    return "";
  }
}

// An SVG plot of one scenario: per row the mean slip over the seeds with its 10-90 % band, and the target.
std::string svg_plot(const std::vector<std::vector<std::vector<hil_lcm::plant_state_t>>>& series,  // [row][seed]
                     const std::vector<std::string>& labels) {
  static const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd",
                                  "#ff7f0e", "#8c564b", "#e377c2", "#17becf"};
  const double w = 520, h = 200, ml = 44, mr = 8, mt = 8, mb = 24;
  std::size_t n = std::numeric_limits<std::size_t>::max();
  for (const auto& row : series) {
    for (const auto& s : row) n = std::min(n, s.size());
  }
  if (n == std::numeric_limits<std::size_t>::max() || n < 2) return "";
  const double t0 = series[0][0][0].t_s, t1 = series[0][0][n - 1].t_s;
  double lo = 1.0, hi = 0.0;
  struct Line {
    std::vector<double> mean, p10, p90;
  };
  std::vector<Line> lines;
  for (const auto& row : series) {
    Line l;
    for (std::size_t i = 0; i < n; ++i) {
      std::vector<double> v;
      v.reserve(row.size());
      for (const auto& s : row) v.push_back(s[i].slip);
      l.mean.push_back(mean_of(v));
      l.p10.push_back(percentile(v, 10));
      l.p90.push_back(percentile(v, 90));
      lo = std::min({lo, l.p10.back(), series[0][0][i].target_slip});
      hi = std::max({hi, l.p90.back(), series[0][0][i].target_slip});
    }
    lines.push_back(std::move(l));
  }
  lo = std::floor(lo * 20) / 20;
  hi = std::ceil(hi * 20) / 20;
  if (hi <= lo) hi = lo + 0.05;
  const auto X = [&](double t) { return ml + (t - t0) / std::max(t1 - t0, 1e-9) * (w - ml - mr); };
  const auto Y = [&](double s) { return mt + (hi - s) / (hi - lo) * (h - mt - mb); };
  std::string out = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + fmt("%.0f", w) + "\" height=\"" +
                    fmt("%.0f", h) + "\" font-size=\"10\" font-family=\"sans-serif\">\n";
  out += "<rect x=\"" + fmt("%.0f", ml) + "\" y=\"" + fmt("%.0f", mt) + "\" width=\"" + fmt("%.0f", w - ml - mr) +
         "\" height=\"" + fmt("%.0f", h - mt - mb) + "\" fill=\"none\" stroke=\"#999\"/>\n";
  for (int g = 0; g <= 4; ++g) {
    const double s = lo + (hi - lo) * g / 4.0;
    out += "<text x=\"2\" y=\"" + fmt("%.1f", Y(s) + 3) + "\">" + fmt("%.3f", s) + "</text>\n";
  }
  out += "<text x=\"" + fmt("%.0f", ml) + "\" y=\"" + fmt("%.0f", h - 6) + "\">" + fmt("%.0f s", t0) +
         "</text><text x=\"" + fmt("%.0f", w - mr - 30) + "\" y=\"" + fmt("%.0f", h - 6) + "\">" + fmt("%.0f s", t1) +
         "</text>\n";
  for (std::size_t r = 0; r < lines.size(); ++r) {
    const char* c = colours[r % 8];
    std::string band = "<polygon fill=\"" + std::string(c) + "\" fill-opacity=\"0.15\" stroke=\"none\" points=\"";
    for (std::size_t i = 0; i < n; ++i) {
      band += fmt("%.1f", X(series[0][0][i].t_s)) + "," + fmt("%.1f", Y(lines[r].p90[i])) + " ";
    }
    for (std::size_t i = n; i-- > 0;) {
      band += fmt("%.1f", X(series[0][0][i].t_s)) + "," + fmt("%.1f", Y(lines[r].p10[i])) + " ";
    }
    out += band + "\"/>\n";
    std::string pl = "<polyline fill=\"none\" stroke=\"" + std::string(c) + "\" stroke-width=\"1.2\" points=\"";
    for (std::size_t i = 0; i < n; ++i) {
      pl += fmt("%.1f", X(series[0][0][i].t_s)) + "," + fmt("%.1f", Y(lines[r].mean[i])) + " ";
    }
    out += pl + "\"><title>" + labels[r] + "</title></polyline>\n";
  }
  std::string tg = "<polyline fill=\"none\" stroke=\"#000\" stroke-dasharray=\"4 3\" points=\"";
  for (std::size_t i = 0; i < n; ++i) {
    tg += fmt("%.1f", X(series[0][0][i].t_s)) + "," + fmt("%.1f", Y(series[0][0][i].target_slip)) + " ";
  }
  out += tg + "\"><title>target</title></polyline>\n</svg>\n";
  return out;
}

std::string html_escape(const std::string& s) {
  std::string o;
  for (const char c : s) {
    if (c == '<') {
      o += "&lt;";
    } else if (c == '>') {
      o += "&gt;";
    } else if (c == '&') {
      o += "&amp;";
    } else if (c == '"') {
      o += "&quot;";
    } else {
      o += c;
    }
  }
  return o;
}

}  // namespace

void merge_score(const BatchContext& ctx, const fs::path& dir, MergedBatch& out) {
  const auto& spec = ctx.spec();
  const Suite suite = load_suite(spec.suite);
  const std::size_t rows = spec.rows.size(), fams = suite.families.size(), seeds = spec.seeds;
  Table x(rows, std::vector<std::vector<std::vector<double>>>(
                    fams, std::vector<std::vector<double>>(kKpiCount, std::vector<double>(seeds, kNaN))));
  // Per row, family, KPI and seed: the sum and count over the family's runs.
  std::vector<std::vector<std::vector<std::vector<std::pair<double, int>>>>> acc(
      rows, std::vector<std::vector<std::vector<std::pair<double, int>>>>(
                fams, std::vector<std::vector<std::pair<double, int>>>(kKpiCount,
                                                                       std::vector<std::pair<double, int>>(seeds))));
  std::vector<std::vector<double>> p99(rows), maxes(rows);
  // series[scenario][row][seed] for the plots.
  std::vector<std::vector<std::vector<std::vector<hil_lcm::plant_state_t>>>> series(
      spec.scenarios.size(), std::vector<std::vector<std::vector<hil_lcm::plant_state_t>>>(
                                 rows, std::vector<std::vector<hil_lcm::plant_state_t>>(seeds)));
  Json runs_json = Json::array();
  for (const auto& run : ctx.runs()) {
    auto res = ctx.result(run, dir, true);
    if (!res) throw std::runtime_error(run.id + ": its result could not be read back");
    const std::size_t f = spec.scenarios[run.scenario].family, seed = run.seed - spec.seed_first;
    for (int k = 0; k < kKpiCount; ++k) {
      const double v = res->kpis[static_cast<std::size_t>(k)];
      if (!std::isfinite(v)) continue;
      auto& a = acc[run.row][f][static_cast<std::size_t>(k)][seed];
      a.first += v;
      ++a.second;
    }
    p99[run.row].push_back(res->step_time_p99_us);
    maxes[run.row].push_back(res->step_time_max_us);
    out.cpu_s += res->cpu_s;
    out.simulated_s += res->simulated_s;
    out.failed_ticks += res->failed_ticks;
    series[run.scenario][run.row][seed] = std::move(res->series);
  }
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t f = 0; f < fams; ++f) {
      for (int k = 0; k < kKpiCount; ++k) {
        for (std::size_t i = 0; i < seeds; ++i) {
          const auto& a = acc[r][f][static_cast<std::size_t>(k)][i];
          if (a.second > 0) x[r][f][static_cast<std::size_t>(k)][i] = a.first / a.second;
        }
      }
    }
  }
  std::vector<std::size_t> all(seeds);
  for (std::size_t i = 0; i < seeds; ++i) all[i] = i;
  const Scores point = scores_of(suite, x, all);
  // The bootstrap over seeds: one resample of seed indices serves every row, family and pair.
  std::mt19937_64 rng(kBootstrapSeed);
  std::uniform_int_distribution<std::size_t> draw(0, seeds - 1);
  std::vector<std::vector<std::vector<double>>> boot_family(rows, std::vector<std::vector<double>>(fams));
  std::vector<std::vector<double>> boot_overall(rows);
  for (int b = 0; b < kResamples; ++b) {
    std::vector<std::size_t> pick(seeds);
    for (auto& p : pick) p = draw(rng);
    const Scores s = scores_of(suite, x, pick);
    for (std::size_t r = 0; r < rows; ++r) {
      boot_overall[r].push_back(s.overall[r]);
      for (std::size_t f = 0; f < fams; ++f) boot_family[r][f].push_back(s.family[r][f]);
    }
  }

  // score.json
  Json j;
  j["schema"] = kScoreSchema;
  j["suite"] = Json{{"name", suite.name},
                    {"version", suite.version},
                    {"split", spec.split},
                    {"seed_first", spec.seed_first},
                    {"seeds", spec.seeds},
                    {"split_seeds", suite.split(spec.split).count},
                    {"manifest_fingerprint", fingerprint_of(suite.dir / "MANIFEST")}};
  j["reference"] = suite.reference.label;
  j["bootstrap"] = Json{{"resamples", kResamples}, {"confidence", kConfidence}, {"seed", kBootstrapSeed}};
  Json rows_json = Json::array();
  for (const auto& row : spec.rows) {
    const auto type = ecu::ControllerType::resolve(row.controller);
    rows_json.push_back(Json{{"label", row.label},
                             {"controller", std::string(type.name())},
                             {"plugin", type.is_plugin()},
                             {"library_fingerprint", type.is_plugin() ? bytes_fingerprint(type.code_identity()) : ""},
                             {"ecu_config_fingerprint", fingerprint_of(row.ecu_config)}});
  }
  j["rows"] = rows_json;
  const auto score_json = [](double v, const std::vector<double>& boot) {
    const auto [lo, hi] = interval(boot);
    return Json{{"score", runtime::number_or_null(v)},
                {"low", runtime::number_or_null(lo)},
                {"high", runtime::number_or_null(hi)}};
  };
  Json overall = Json::object();
  for (std::size_t r = 0; r < rows; ++r) overall[spec.rows[r].label] = score_json(point.overall[r], boot_overall[r]);
  j["overall"] = overall;
  Json fam_json = Json::array();
  for (std::size_t f = 0; f < fams; ++f) {
    const auto& fam = suite.families[f];
    Json fj{{"key", fam.key}, {"title", fam.title}, {"weight", fam.weight}};
    Json runs = Json::array();
    for (const auto& r : fam.runs) runs.push_back(r.key);
    fj["runs"] = runs;
    Json sc = Json::object(), km = Json::object();
    for (std::size_t r = 0; r < rows; ++r) {
      sc[spec.rows[r].label] = score_json(point.family[r][f], boot_family[r][f]);
      Json kj = Json::object();
      for (int k = 0; k < kKpiCount; ++k) {
        const auto st = summarise(x[r][f][static_cast<std::size_t>(k)]);
        kj[std::string(kpi_info(k).key)] = Json{{"mean", st.n ? runtime::number_or_null(st.mean) : Json(nullptr)},
                                                {"sd", st.n > 1 ? runtime::number_or_null(st.sd) : Json(nullptr)},
                                                {"weight", fam.weights[static_cast<std::size_t>(k)]}};
      }
      km[spec.rows[r].label] = kj;
    }
    fj["scores"] = sc;
    fj["kpis"] = km;
    fam_json.push_back(fj);
  }
  j["families"] = fam_json;
  std::vector<std::vector<double>> ref_means(fams, std::vector<double>(kKpiCount));
  for (std::size_t f = 0; f < fams; ++f) {
    for (std::size_t k = 0; k < kKpiCount; ++k) ref_means[f][k] = mean_of(x[0][f][k], &all);
  }
  Json pairs = Json::array();
  struct PairRow {
    std::string a, b;
    double diff, lo, hi, share, p;
  };
  std::vector<PairRow> pair_rows;
  for (std::size_t a = 0; a < rows; ++a) {
    for (std::size_t b = a + 1; b < rows; ++b) {
      std::vector<double> d;
      d.reserve(kResamples);
      for (int i = 0; i < kResamples; ++i) {
        d.push_back(boot_overall[a][static_cast<std::size_t>(i)] - boot_overall[b][static_cast<std::size_t>(i)]);
      }
      const auto [lo, hi] = interval(d);
      std::vector<double> diffs;
      std::size_t better = 0, n = 0;
      for (std::size_t i = 0; i < seeds; ++i) {
        const double sa = seed_score(suite, x, ref_means, a, i), sb = seed_score(suite, x, ref_means, b, i);
        if (!std::isfinite(sa) || !std::isfinite(sb)) continue;
        ++n;
        if (sa > sb) ++better;
        diffs.push_back(sa - sb);
      }
      const double share = n ? static_cast<double>(better) / static_cast<double>(n) : kNaN;
      const double p = wilcoxon_signed_rank_p(diffs);
      const double diff = point.overall[a] - point.overall[b];
      pair_rows.push_back({spec.rows[a].label, spec.rows[b].label, diff, lo, hi, share, p});
      pairs.push_back(Json{{"a", spec.rows[a].label},
                           {"b", spec.rows[b].label},
                           {"difference", runtime::number_or_null(diff)},
                           {"low", runtime::number_or_null(lo)},
                           {"high", runtime::number_or_null(hi)},
                           {"share_of_seeds_a_better", runtime::number_or_null(share)},
                           {"wilcoxon_p", runtime::number_or_null(p)},
                           {"seeds", n}});
    }
  }
  j["pairs"] = pairs;
  j["runs"] = ctx.runs().size();
  j["simulated_s"] = out.simulated_s;
  j["failed_ticks"] = out.failed_ticks;
  runtime::write_json_file(dir / "score.json", j);

  // compute.json: measured, varies from run to run.
  Json cj = Json::object();
  for (std::size_t r = 0; r < rows; ++r) {
    cj[spec.rows[r].label] = Json{{"step_time_p99_us_median_over_runs", percentile(p99[r], 50)},
                                  {"step_time_p99_us_worst_run", percentile(p99[r], 100)},
                                  {"step_time_max_us", percentile(maxes[r], 100)}};
  }
  runtime::write_json_file(dir / "compute.json", Json{{"note",
                                                       "CPU time of the controller's step, as the ECU's guard measures "
                                                       "it; varies from run to run (not part of score.json)"},
                                                      {"rows", cj}});

  // The text scorecard (stdout and score.md).
  std::string t;
  char line[512];
  std::snprintf(line, sizeof line, "# %s v%d, %s split: seeds %llu..%llu%s; reference %s = 100\n\n", suite.name.c_str(),
                suite.version, spec.split.c_str(), static_cast<unsigned long long>(spec.seed_first),
                static_cast<unsigned long long>(spec.seed_first + spec.seeds - 1),
                spec.seeds < suite.split(spec.split).count ? " (part of the split: not a reported score)" : "",
                suite.reference.label.c_str());
  t += line;
  t += "Score (higher is better; 95 % bootstrap interval over the seeds):\n\n| controller | overall |";
  for (const auto& f : suite.families) t += " " + f.key + " |";
  t += "\n|---|---|";
  for (std::size_t f = 0; f < fams; ++f) t += "---|";
  t += "\n";
  const auto cell = [](double v, const std::vector<double>& boot) {
    const auto [lo, hi] = interval(boot);
    return fmt("%.1f", v) + " [" + fmt("%.1f", lo) + ", " + fmt("%.1f", hi) + "]";
  };
  for (std::size_t r = 0; r < rows; ++r) {
    t += "| " + spec.rows[r].label + " | " + cell(point.overall[r], boot_overall[r]) + " |";
    for (std::size_t f = 0; f < fams; ++f) t += " " + cell(point.family[r][f], boot_family[r][f]) + " |";
    t += "\n";
  }
  t += "\nPairs (difference of the overall scores a - b; seeds: share where a's seed score is higher; Wilcoxon "
       "signed-rank p):\n\n";
  t += "| a | b | a - b | 95 % interval | seeds a better | Wilcoxon p |\n|---|---|---|---|---|---|\n";
  for (const auto& p : pair_rows) {
    t += "| " + p.a + " | " + p.b + " | " + fmt("%+.1f", p.diff) + " | [" + fmt("%+.1f", p.lo) + ", " +
         fmt("%+.1f", p.hi) + "] | " + fmt("%.0f %%", 100 * p.share) + " | " + fmt("%.3g", p.p) + " |\n";
  }
  std::string md = t;
  for (std::size_t f = 0; f < fams; ++f) {
    const auto& fam = suite.families[f];
    md += "\n## " + fam.key + ": " + fam.title + "\n\n" + fam.reason +
          "\n\nKPIs, mean ± sd over the seeds (weight in the family's score):\n\n| KPI |";
    for (const auto& row : spec.rows) md += " " + row.label + " |";
    md += "\n|---|";
    for (std::size_t r = 0; r < rows; ++r) md += "---|";
    md += "\n";
    for (int k = 0; k < kKpiCount; ++k) {
      const auto& info = kpi_info(k);
      md += "| " + std::string(info.key) + " [" + std::string(info.unit) + "] (" +
            fmt("%g", fam.weights[static_cast<std::size_t>(k)]) + ") |";
      for (std::size_t r = 0; r < rows; ++r) {
        const auto st = summarise(x[r][f][static_cast<std::size_t>(k)]);
        md += " " + (st.n ? fmt("%.4g", st.mean) + " ± " + fmt("%.2g", st.n > 1 ? st.sd : kNaN) : std::string("-")) +
              " |";
      }
      md += "\n";
    }
  }
  runtime::write_text_file(dir / "score.md", md);

  // score.html: the tables and, per scenario, the mean slip over the seeds with its 10-90 % band.
  std::vector<std::string> labels;
  for (const auto& row : spec.rows) labels.push_back(row.label);
  std::string html = "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>" + html_escape(suite.name) + " v" +
                     std::to_string(suite.version) +
                     " scorecard</title>\n<style>body{font-family:sans-serif;max-width:1100px;margin:auto}"
                     "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}"
                     ".plots{display:flex;flex-wrap:wrap;gap:8px}.legend span{margin-right:1em}</style></head><body>\n";
  html += "<h1>" + html_escape(suite.name) + " v" + std::to_string(suite.version) + ", " + spec.split + " split</h1>\n";
  html += "<p>Seeds " + std::to_string(spec.seed_first) + ".." + std::to_string(spec.seed_first + spec.seeds - 1) +
          "; reference " + html_escape(suite.reference.label) +
          " = 100; higher is better; intervals: 95 % bootstrap over the seeds.</p>\n";
  html += "<table><tr><th>controller</th><th>overall</th>";
  for (const auto& f : suite.families) html += "<th>" + html_escape(f.key) + "</th>";
  html += "</tr>\n";
  for (std::size_t r = 0; r < rows; ++r) {
    html += "<tr><th>" + html_escape(labels[r]) + "</th><td>" + cell(point.overall[r], boot_overall[r]) + "</td>";
    for (std::size_t f = 0; f < fams; ++f) html += "<td>" + cell(point.family[r][f], boot_family[r][f]) + "</td>";
    html += "</tr>\n";
  }
  html += "</table>\n<p class=\"legend\">";
  static const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd",
                                  "#ff7f0e", "#8c564b", "#e377c2", "#17becf"};
  for (std::size_t r = 0; r < rows; ++r) {
    html += "<span style=\"color:" + std::string(colours[r % 8]) + "\">&#9632; " + html_escape(labels[r]) + "</span>";
  }
  html += "<span>- - target</span></p>\n";
  for (std::size_t f = 0; f < fams; ++f) {
    const auto& fam = suite.families[f];
    html += "<h2>" + html_escape(fam.key) + ": " + html_escape(fam.title) + "</h2>\n<p>" + html_escape(fam.reason) +
            "</p>\n<table><tr><th>KPI</th>";
    for (const auto& l : labels) html += "<th>" + html_escape(l) + "</th>";
    html += "<th>weight</th></tr>\n";
    for (int k = 0; k < kKpiCount; ++k) {
      html += "<tr><th>" + std::string(kpi_info(k).key) + " [" + std::string(kpi_info(k).unit) + "]</th>";
      for (std::size_t r = 0; r < rows; ++r) {
        const auto st = summarise(x[r][f][static_cast<std::size_t>(k)]);
        html += "<td>" +
                (st.n ? fmt("%.4g", st.mean) + " ± " + fmt("%.2g", st.n > 1 ? st.sd : kNaN) : std::string("-")) +
                "</td>";
      }
      html += "<td>" + fmt("%g", fam.weights[static_cast<std::size_t>(k)]) + "</td></tr>\n";
    }
    html += "</table>\n<div class=\"plots\">\n";
    for (std::size_t s = 0; s < spec.scenarios.size(); ++s) {
      if (spec.scenarios[s].family != f) continue;
      html += "<figure><figcaption>" + html_escape(spec.scenarios[s].key) +
              ": slip, mean and 10-90 % over the seeds</figcaption>\n" + svg_plot(series[s], labels) + "</figure>\n";
    }
    html += "</div>\n";
  }
  html += "</body></html>\n";
  runtime::write_text_file(dir / "score.html", html);

  out.table = t;
  out.summary = j;
}

std::string compare_scores(const Json& a, const std::string& an, const Json& b, const std::string& bn) {
  for (const auto& [j, n] : {std::pair{&a, &an}, std::pair{&b, &bn}}) {
    if (!j->is_object() || j->value("schema", std::string()) != kScoreSchema) {
      throw runtime::ConfigError(*n + ": not a score file (schema " + kScoreSchema + "; hil score writes score.json)");
    }
  }
  const auto& sa = a["suite"];
  const auto& sb = b["suite"];
  if (sa["name"] != sb["name"] || sa["version"] != sb["version"]) {
    throw runtime::ConfigError(bn + ": suite " + sb["name"].get<std::string>() + " v" + sb["version"].dump() +
                               ", not that of " + an + " (" + sa["name"].get<std::string>() + " v" +
                               sa["version"].dump() + "): scores of different suites do not compare");
  }
  std::string t = "Suite " + sa["name"].get<std::string>() + " v" + sa["version"].dump() + "; A = " + an + " (" +
                  sa["split"].get<std::string>() + ", " + sa["seeds"].dump() + " seeds), B = " + bn + " (" +
                  sb["split"].get<std::string>() + ", " + sb["seeds"].dump() +
                  " seeds). B - A, with each side's 95 % interval:\n";
  if (sa["split"] != sb["split"] || sa["seed_first"] != sb["seed_first"] || sa["seeds"] != sb["seeds"]) {
    t += "  (the two ran on different seeds: the difference is not paired)\n";
  }
  const auto num = [](const Json& v) { return v.is_number() ? v.get<double>() : kNaN; };
  const auto line = [&](const std::string& what, const Json& x, const Json& y) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "  %-34s A %7s [%s, %s]   B %7s [%s, %s]   B - A %s\n", what.c_str(),
                  fmt("%.1f", num(x["score"])).c_str(), fmt("%.1f", num(x["low"])).c_str(),
                  fmt("%.1f", num(x["high"])).c_str(), fmt("%.1f", num(y["score"])).c_str(),
                  fmt("%.1f", num(y["low"])).c_str(), fmt("%.1f", num(y["high"])).c_str(),
                  fmt("%+.1f", num(y["score"]) - num(x["score"])).c_str());
    t += buf;
  };
  std::size_t common = 0;
  for (const auto& [label, x] : a["overall"].items()) {
    if (!b["overall"].contains(label)) continue;
    ++common;
    t += label + ":\n";
    line("overall", x, b["overall"][label]);
    for (const auto& fa : a["families"]) {
      for (const auto& fb : b["families"]) {
        if (fa["key"] == fb["key"] && fa["scores"].contains(label) && fb["scores"].contains(label)) {
          line("  " + fa["key"].get<std::string>(), fa["scores"][label], fb["scores"][label]);
        }
      }
    }
  }
  if (common == 0) throw runtime::ConfigError(an + " and " + bn + ": no controller row in common");
  return t;
}

}  // namespace hil::tools
