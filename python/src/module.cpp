// tractor_slip_hil._core: the bench's C++ libraries for Python (pybind11). The package's Python
// layer (python/tractor_slip_hil/) is the API users see; this module is thin: the checked
// readers, the offline closed loop with its records as numpy arrays, the step API
// (tools/stepper.hpp), controllers written in Python as in-process descriptors of the controller
// ABI, and batches (the C++ pool). docs/python.md.
#include <signal.h>

#include <array>
#include <cstring>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "hil/bridge/records.hpp"
#include "hil/bridge/telemetry.hpp"
#include "hil/ecu/config.hpp"
#include "hil/ecu/controller_abi.hpp"
#include "hil/ecu/design.hpp"
#include "hil/plant/config.hpp"
#include "hil/plant/profile.hpp"
#include "hil/plant/scenario.hpp"
#include "hil/runtime/output.hpp"
#include "hil/runtime/stop.hpp"
#include "hil/runtime/toml_reader.hpp"
#include "hil/tools/batch.hpp"
#include "hil/tools/batch_report.hpp"
#include "hil/tools/offline.hpp"
#include "hil/tools/stepper.hpp"

namespace py = pybind11;
namespace fs = std::filesystem;
using namespace hil;  // NOLINT(google-build-using-namespace)

namespace {

// ---- records as numpy arrays ---------------------------------------------------------------

template <class Record>
py::dict columns_of(runtime::CsvTable<Record> table, const std::vector<Record>& rows) {
  py::dict out;
  const auto n = static_cast<py::ssize_t>(rows.size());
  for (const auto& c : table) {
    std::visit(
        [&](auto member) {
          using T = std::remove_cvref_t<decltype(std::declval<Record>().*member)>;
          using Out = std::conditional_t<std::is_floating_point_v<T>, double, std::int64_t>;
          py::array_t<Out> a(n);
          auto* p = a.mutable_data();
          for (py::ssize_t i = 0; i < n; ++i) p[i] = static_cast<Out>(rows[static_cast<std::size_t>(i)].*member);
          out[c.name] = std::move(a);
        },
        c.field);
  }
  return out;
}

template <class Record>
py::tuple column_names(runtime::CsvTable<Record> table) {
  py::tuple t(table.size());
  for (std::size_t i = 0; i < table.size(); ++i) t[i] = table[i].name;
  return t;
}

// One record as a float64 array in its column order (the step API's truth).
template <class Record>
py::array_t<double> row_of(runtime::CsvTable<Record> table, const Record& r) {
  py::array_t<double> a(static_cast<py::ssize_t>(table.size()));
  auto* p = a.mutable_data();
  for (std::size_t i = 0; i < table.size(); ++i) {
    std::visit([&](auto member) { p[i] = static_cast<double>(r.*member); }, table[i].field);
  }
  return a;
}

// Every ECU record and run event of an offline run, in memory.
class MemorySink final : public bridge::TelemetrySink {
 public:
  void write(const bridge::TelemetryItem& item) override {
    if (const auto* e = std::get_if<hil_lcm::ecu_state_t>(&item)) ecu.push_back(*e);
    if (const auto* ev = std::get_if<bridge::EventSample>(&item)) events.push_back(*ev);
  }
  [[nodiscard]] std::string where() const override { return "memory"; }
  std::vector<hil_lcm::ecu_state_t> ecu;
  std::vector<bridge::EventSample> events;
};

py::object json_to_python(const runtime::Json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

// ---- the controller ABI's types as Python sees them ----------------------------------------

// hil_controller_inputs' fields, in order (the step API's observation vector).
constexpr std::array<const char*, 15> kInputFields{
    "time_s",      "period_s",         "target_slip",           "ecu_state",     "period",
    "slip",        "ground_speed_mps", "theoretical_speed_mps", "depth_m",       "stroke_m",
    "pressure_Pa", "draft_N",          "vertical_force_N",      "drive_force_N", "rear_axle_load_N"};

void inputs_to(const hil_controller_inputs& in, double* p) noexcept;

// The step API's observation: the inputs as a float64 array, or None when the run has ended.
py::object inputs_or_none(const hil_controller_inputs* in) {
  if (in == nullptr) return py::none();
  py::array_t<double> a(static_cast<py::ssize_t>(kInputFields.size()));
  inputs_to(*in, a.mutable_data());
  return a;
}

void inputs_to(const hil_controller_inputs& in, double* p) noexcept {
  p[0] = in.time_s;
  p[1] = in.period_s;
  p[2] = in.target_slip;
  p[3] = in.ecu_state;
  p[4] = in.period;
  p[5] = in.slip;
  p[6] = in.ground_speed_mps;
  p[7] = in.theoretical_speed_mps;
  p[8] = in.depth_m;
  p[9] = in.stroke_m;
  p[10] = in.pressure_Pa;
  p[11] = in.draft_N;
  p[12] = in.vertical_force_N;
  p[13] = in.drive_force_N;
  p[14] = in.rear_axle_load_N;
}

// hil_calibration's fields by name (what a Python controller's constructor gets).
// clang-format off
#define HIL_CALIBRATION_FIELDS(X) \
  X(period_s) \
  X(valve_min_V) \
  X(valve_max_V) \
  X(valve_neutral_V) \
  X(lift_open_V) \
  X(lift_second_offset_V) \
  X(lift_gain_per_V) \
  X(lift_break_ratio) \
  X(lower_open_V) \
  X(lower_second_offset_V) \
  X(lower_gain_per_V) \
  X(lower_break_ratio) \
  X(flow_unit_m3_per_s) \
  X(zero_band_V) \
  X(depth_gain) \
  X(nominal_stroke_m) \
  X(nominal_depth_m) \
  X(plough_width_m) \
  X(piston_area_m2) \
  X(leakage_m3_per_s_Pa) \
  X(lift_pressure_drop_Pa) \
  X(return_pressure_Pa) \
  X(oil_density_kg_per_m3) \
  X(vertical_to_horizontal_ratio) \
  X(draft_to_cylinder_ratio) \
  X(soil_k_N_per_m2) \
  X(tractor_mass_kg) \
  X(plough_mass_kg) \
  X(gravity_mps2) \
  X(rolling_radius_m) \
  X(wheelbase_m) \
  X(operating_slip) \
  X(operating_speed_mps) \
  X(operating_depth_m) \
  X(max_slip) \
  X(smc_k0_N) \
  X(smc_k1_per_speed_kg) \
  X(smc_k2_Ns_per_m) \
  X(smc_k3) \
  X(smc_k4) \
  X(smc_k5) \
  X(smc_k6) \
  X(smc_k7) \
  X(hitch_force_per_draft)
// clang-format on

py::dict calibration_dict(const hil_calibration& c) {
  py::dict d;
#define HIL_PUT(f) d[#f] = c.f;
  HIL_CALIBRATION_FIELDS(HIL_PUT)
#undef HIL_PUT
  return d;
}

// ---- controllers written in Python ---------------------------------------------------------
// Each registered class gets a slot: its descriptor (whose strings and parameter table live in
// the slot) and create() trampolines of its own (the ABI's create() does not say which
// descriptor it is called for). A class registered again under its name reuses its slot.

constexpr std::size_t kPySlots = 32;

struct PySlot {
  py::object cls;
  std::string name, description, command_unit;
  std::vector<std::string> param_names, param_units, param_descriptions;
  std::vector<hil_param_desc> params;
  hil_controller_descriptor d{};
  std::optional<py::error_already_set> error;  // the first exception one of its calls raised
  std::string error_where;
  std::string error_text;  // "<where> raised <type>: <message>", readable without the GIL
};

std::array<std::unique_ptr<PySlot>, kPySlots>& py_slots() {
  static std::array<std::unique_ptr<PySlot>, kPySlots> s;
  return s;
}

struct PyInstance {
  PySlot* slot;
  py::object obj;
  hil_controller_inputs last{};  // for messages
};

void remember(PySlot* slot, py::error_already_set& e, const char* where, const hil_controller_inputs* in) {
  if (slot->error) return;
  slot->error_where = where;
  if (in != nullptr) slot->error_where += " at t = " + std::to_string(in->time_s) + " s";
  slot->error_text = slot->name + "." + slot->error_where + " raised " + e.what();
  slot->error.emplace(std::move(e));
}

template <std::size_t I>
hil_controller* py_create(const double* values, const hil_calibration* cal, char* error, std::size_t error_size) {
  py::gil_scoped_acquire gil;
  PySlot* slot = py_slots()[I].get();
  try {
    py::dict params;
    for (std::size_t i = 0; i < slot->param_names.size(); ++i) params[py::str(slot->param_names[i])] = values[i];
    py::object obj = slot->cls(params, calibration_dict(*cal));
    return reinterpret_cast<hil_controller*>(new PyInstance{slot, std::move(obj)});
  } catch (py::error_already_set& e) {
    std::snprintf(error, error_size, "%s", e.what());
    remember(slot, e, "__init__()", nullptr);
    return nullptr;
  }
}

void py_destroy(hil_controller* self) {
  py::gil_scoped_acquire gil;
  delete reinterpret_cast<PyInstance*>(self);
}

void py_reset(hil_controller* self) {
  py::gil_scoped_acquire gil;
  auto* inst = reinterpret_cast<PyInstance*>(self);
  try {
    inst->obj.attr("reset")();
  } catch (py::error_already_set& e) {
    remember(inst->slot, e, "reset()", nullptr);
  }
}

std::int32_t py_step(hil_controller* self, const hil_controller_inputs* in, hil_controller_outputs* out) {
  py::gil_scoped_acquire gil;
  auto* inst = reinterpret_cast<PyInstance*>(self);
  try {
    const double v = inst->obj.attr("step")(py::cast(*in)).cast<double>();
    out->valve_V = static_cast<float>(v);
    out->telemetry[HIL_TEL_ERROR] = in->slip - in->target_slip;
    out->telemetry[HIL_TEL_COMMAND] = static_cast<float>(v);
    return 0;
  } catch (py::error_already_set& e) {
    remember(inst->slot, e, "step()", in);
  } catch (const py::cast_error& e) {
    PyErr_SetString(PyExc_TypeError, (std::string("step() must return a number (volts): ") + e.what()).c_str());
    py::error_already_set err;
    remember(inst->slot, err, "step()", in);
  }
  return 1;  // the ECU's safe state (ControllerFault), as for a C++ controller that fails
}

std::int32_t py_get(const hil_controller* self, std::uint32_t index, double* value) {
  py::gil_scoped_acquire gil;
  const auto* inst = reinterpret_cast<const PyInstance*>(self);
  try {
    *value = inst->obj.attr("get_param")(inst->slot->param_names.at(index)).cast<double>();
    return 0;
  } catch (...) {
    return 1;
  }
}

std::int32_t py_set(hil_controller* self, std::uint32_t index, double value) {
  py::gil_scoped_acquire gil;
  auto* inst = reinterpret_cast<PyInstance*>(self);
  try {
    return inst->obj.attr("set_param")(inst->slot->param_names.at(index), value).cast<bool>() ? 0 : 1;
  } catch (...) {
    return 1;
  }
}

template <std::size_t... I>
constexpr std::array<decltype(&py_create<0>), sizeof...(I)> creates(std::index_sequence<I...>) {
  return {&py_create<I>...};
}
constexpr auto kCreates = creates(std::make_index_sequence<kPySlots>{});

// params: (name, unit, min, max, default, description, flags) tuples.
std::string register_python_controller(py::object cls, const std::string& name, const std::string& description,
                                       const std::vector<py::tuple>& params, const std::string& command_unit,
                                       const std::string& origin, const std::string& identity) {
  auto& slots = py_slots();
  std::size_t free = kPySlots;
  for (std::size_t i = 0; i < kPySlots; ++i) {
    if (slots[i] && slots[i]->name == name) {
      free = i;
      break;
    }
    if (!slots[i] && free == kPySlots) free = i;
  }
  if (free == kPySlots) throw runtime::ConfigError("at most 32 Python controllers in one process");
  auto s = std::make_unique<PySlot>();
  s->cls = std::move(cls);
  s->name = name;
  s->description = description;
  s->command_unit = command_unit;
  for (const auto& t : params) {
    if (t.size() != 7)
      throw runtime::ConfigError(origin + ": a parameter is (name, unit, min, max, default, description, flags)");
    s->param_names.push_back(t[0].cast<std::string>());
    s->param_units.push_back(t[1].cast<std::string>());
    s->param_descriptions.push_back(t[5].cast<std::string>());
  }
  for (std::size_t i = 0; i < params.size(); ++i) {
    const auto& t = params[i];
    s->params.push_back(hil_param_desc{s->param_names[i].c_str(), s->param_units[i].c_str(), t[2].cast<double>(),
                                       t[3].cast<double>(), t[4].cast<double>(), s->param_descriptions[i].c_str(),
                                       t[6].cast<std::uint32_t>()});
  }
  auto& d = s->d;
  d.abi_version = HIL_CONTROLLER_ABI_VERSION;
  d.struct_size = sizeof(hil_controller_descriptor);
  d.name = s->name.c_str();
  d.description = s->description.c_str();
  d.params = s->params.empty() ? nullptr : s->params.data();
  d.param_count = static_cast<std::uint32_t>(s->params.size());
  d.command_unit = s->command_unit.c_str();
  d.create = kCreates[free];
  d.destroy = &py_destroy;
  d.reset = &py_reset;
  d.step = &py_step;
  d.get_param = &py_get;
  d.set_param = &py_set;
  PySlot* raw = s.get();
  // A batch's child process reports the error as the run's failure (run_offline throws it).
  auto error_text = [raw] { return raw->error ? raw->error_text : std::string(); };
  ecu::register_in_process_controller(&raw->d, nullptr, origin, identity, error_text);  // validates
  slots[free] = std::move(s);
  return std::string(ecu::kInProcessPrefix) + name;
}

void clear_python_errors() {
  for (auto& s : py_slots()) {
    if (s) {
      s->error.reset();
      s->error_text.clear();
    }
  }
}

// After a run: the first exception a Python controller raised, raised again here.
void raise_python_errors() {
  for (auto& s : py_slots()) {
    if (s && s->error) {
      py::error_already_set e = std::move(*s->error);
      const std::string where = s->name + "." + s->error_where;
      s->error.reset();
      s->error_text.clear();
      py::object exc = e.value();
      py::module_::import("tractor_slip_hil._errors").attr("raise_controller_error")(where, exc);
      throw py::error_already_set();
    }
  }
}

// ---- the offline run -----------------------------------------------------------------------

py::dict run_dict(const tools::OfflineRun& r, const MemorySink& sink) {
  py::dict d;
  const auto m = tools::offline_metrics(r);
  d["metrics"] = json_to_python(tools::offline_metrics_json(r, m));
  d["plant"] = columns_of(bridge::plant_record_columns(), r.plant.series);
  d["ecu"] = columns_of(bridge::ecu_record_columns(), sink.ecu);
  py::list events;
  for (const auto& e : sink.events) {
    py::dict ev;
    ev["t_s"] = e.t_s;
    ev["kind"] = static_cast<int>(e.kind);
    ev["value"] = e.value;
    ev["text"] = std::string(e.text.data());
    events.append(std::move(ev));
  }
  d["events"] = std::move(events);
  py::dict info;
  info["controller"] = r.controller;
  info["controller_origin"] = r.controller_origin;
  info["scenario"] = r.scenario;
  info["profile"] = r.profile;
  info["seed"] = r.seed;
  info["simulated_s"] = r.plant.simulated_s;
  info["cpu_s"] = r.cpu_s;
  info["failed_ticks"] = r.plant.counters.failed_ticks;
  info["unanswered_periods"] = r.plant.counters.unanswered_periods;
  info["plant_neutral_ticks"] = r.plant_neutral_ticks;
  info["ecu_periods_in_safe"] = r.ecu_periods_in_safe;
  info["ecu_controller_faults"] = r.ecu_controller_faults;
  info["ecu_controller_fault_cause"] = ecu::to_string(r.ecu_controller_fault_cause);
  info["controller_step_max_us"] = static_cast<double>(r.ecu_step_timing.max_ns) * 1e-3;
  info["cvode_steps"] = r.plant.work.steps;
  info["cvode_rhs_evals"] = r.plant.work.rhs_evals;
  info["soil_edges"] = r.plant.soil_edges;
  info["target_edges"] = r.plant.target_edges;
  d["run"] = std::move(info);
  return d;
}

// `telemetry`: keep the ECU's records and the run's events (a publisher thread encodes them);
// without, only the plant's series (faster: a sweep that needs the metrics only).
py::dict run_offline(const plant::PlantConfig& plant_cfg, const ecu::EcuConfig& ecu_cfg, const plant::Scenario& sc,
                     const std::string& controller, const plant::Profile& profile, std::uint64_t seed, bool telemetry) {
  const auto type = ecu::ControllerType::resolve(controller);
  MemorySink sink;
  std::optional<tools::OfflineRun> r;
  clear_python_errors();
  runtime::clear_stop();  // a stop a batch left behind is not this run's
  try {
    py::gil_scoped_release nogil;
    r.emplace(tools::run_offline(plant_cfg, ecu_cfg, sc, type, profile, seed, telemetry ? &sink : nullptr));
  } catch (const std::exception&) {
    raise_python_errors();  // the Python exception itself, if a Python controller raised
    throw;
  }
  return run_dict(*r, sink);
}

// ---- batches -------------------------------------------------------------------------------

// The pool installs its own SIGINT/SIGTERM handlers (Ctrl-C stops the runs, the same call
// resumes): Python's are put back after it, and an interrupted pool is a KeyboardInterrupt.
class PythonSignals {
 public:
  PythonSignals() {
    sigaction(SIGINT, nullptr, &int_);
    sigaction(SIGTERM, nullptr, &term_);
    runtime::clear_stop();
  }
  ~PythonSignals() {
    sigaction(SIGINT, &int_, nullptr);
    sigaction(SIGTERM, &term_, nullptr);
  }
  PythonSignals(const PythonSignals&) = delete;
  PythonSignals& operator=(const PythonSignals&) = delete;

 private:
  struct sigaction int_ {};
  struct sigaction term_ {};
};

py::dict execute_batch(tools::BatchSpec spec, const fs::path& dir, int jobs, bool quiet) {
  tools::init_batch_folder(dir, spec);
  const tools::BatchContext ctx(std::move(spec));
  std::vector<std::size_t> all(ctx.runs().size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  clear_python_errors();
  tools::PoolReport report;
  {
    const PythonSignals keep;
    py::gil_scoped_release nogil;
    report = tools::run_pool(ctx, dir, all, jobs <= 0 ? tools::available_cpus() : jobs,
                             quiet ? tools::ProgressStyle::None : tools::ProgressStyle::Auto);
  }
  const bool interrupted = runtime::stop_requested();
  runtime::clear_stop();
  if (interrupted) {
    const std::string msg = "the batch in " + dir.string() + " was interrupted: the same call resumes it";
    PyErr_SetString(PyExc_KeyboardInterrupt, msg.c_str());
    throw py::error_already_set();
  }
  raise_python_errors();
  py::dict d;
  d["total"] = report.total;
  d["reused"] = report.reused;
  d["ran"] = report.ran;
  d["failures"] = report.failures;
  d["interrupted"] = report.interrupted;
  d["wall_s"] = report.wall_s;
  if (report.failures.empty() && !report.interrupted) {
    const auto merged = tools::merge_batch(ctx, dir);
    d["missing"] = merged.missing;
    d["table"] = merged.table;
    d["summary"] = json_to_python(merged.summary);
  }
  return d;
}

py::dict run_batch(const fs::path& batch_file, const fs::path& dir, int jobs, bool quiet) {
  return execute_batch(tools::load_batch(batch_file), dir, jobs, quiet);
}

// rows: (label, controller spec, ECU file).
py::dict run_score(const fs::path& suite, const std::string& split, std::uint64_t seeds,
                   const std::vector<std::tuple<std::string, std::string, fs::path>>& rows, const fs::path& dir,
                   int jobs, bool quiet) {
  std::vector<tools::BatchSpec::Row> r;
  for (const auto& [label, spec, ecu] : rows) {
    r.push_back({label, ecu::ControllerType::resolve(spec).canonical_spec(), fs::absolute(ecu).lexically_normal()});
  }
  return execute_batch(tools::score_batch(suite, split, seeds, std::move(r)), dir, jobs, quiet);
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "The tractor slip-control HIL bench's C++ libraries (use the tractor_slip_hil package)";
  py::register_exception<runtime::ConfigError>(m, "ConfigError", PyExc_ValueError);
  py::register_exception<runtime::OutputError>(m, "OutputError", PyExc_OSError);
  tools::use_build_identity(
      py::module_::import("os").attr("path").attr("abspath")(m.attr("__file__")).cast<std::string>());

  m.def("default_config_dir", &runtime::default_config_dir);
  m.def("use_config_dir", &runtime::use_config_dir);

  py::class_<plant::PlantConfig>(m, "PlantConfig");
  py::class_<ecu::EcuConfig>(m, "EcuConfig").def_property_readonly("path", [](const ecu::EcuConfig& c) {
    return c.path;
  });
  py::class_<plant::Scenario>(m, "Scenario")
      .def_readonly("name", &plant::Scenario::name)
      .def_readonly("description", &plant::Scenario::description)
      .def_readonly("path", &plant::Scenario::path)
      .def_readonly("duration_s", &plant::Scenario::duration_s);
  py::class_<plant::Profile>(m, "Profile")
      .def_readonly("name", &plant::Profile::name)
      .def_readonly("path", &plant::Profile::path);

  m.def("load_plant_config", [](const fs::path& p) { return plant::load_plant_config(p); });
  m.def(
      "load_ecu_config",
      [](const fs::path& p, const std::vector<std::pair<std::string, double>>& overrides) {
        return ecu::load_ecu_config(p, nullptr, &overrides);
      },
      py::arg("path"), py::arg("overrides") = std::vector<std::pair<std::string, double>>{});
  m.def("load_scenario", [](const fs::path& p) { return plant::load_scenario(p); });
  m.def("load_profile",
        [](const std::string& name_or_path) { return plant::load_profile(plant::profile_path(name_or_path)); });

  m.def("run_offline", &run_offline, py::arg("plant"), py::arg("ecu"), py::arg("scenario"), py::arg("controller"),
        py::arg("profile"), py::arg("seed"), py::arg("telemetry") = true);
  m.def("run_batch", &run_batch, py::arg("batch_file"), py::arg("dir"), py::arg("jobs"), py::arg("quiet"));
  m.def("run_score", &run_score, py::arg("suite"), py::arg("split"), py::arg("seeds"), py::arg("rows"), py::arg("dir"),
        py::arg("jobs"), py::arg("quiet"));
  m.def("register_python_controller", &register_python_controller);
  m.def("resolve_controller", [](const std::string& spec) {
    const auto t = ecu::ControllerType::resolve(spec);
    return t.canonical_spec();
  });

  m.attr("PLANT_FIELDS") = column_names(bridge::plant_record_columns());
  m.attr("ECU_FIELDS") = column_names(bridge::ecu_record_columns());
  py::tuple inputs(kInputFields.size());
  for (std::size_t i = 0; i < kInputFields.size(); ++i) inputs[i] = kInputFields[i];
  m.attr("INPUT_FIELDS") = inputs;
  m.attr("ECU_RUN") = HIL_ECU_RUN;

  // What a Python controller's step() gets: hil_controller_inputs, read-only.
  py::class_<hil_controller_inputs>(m, "ControllerInputs")
      .def_readonly("time_s", &hil_controller_inputs::time_s)
      .def_readonly("period_s", &hil_controller_inputs::period_s)
      .def_readonly("target_slip", &hil_controller_inputs::target_slip)
      .def_readonly("ecu_state", &hil_controller_inputs::ecu_state)
      .def_readonly("period", &hil_controller_inputs::period)
      .def_readonly("slip", &hil_controller_inputs::slip)
      .def_readonly("ground_speed_mps", &hil_controller_inputs::ground_speed_mps)
      .def_readonly("theoretical_speed_mps", &hil_controller_inputs::theoretical_speed_mps)
      .def_readonly("depth_m", &hil_controller_inputs::depth_m)
      .def_readonly("stroke_m", &hil_controller_inputs::stroke_m)
      .def_readonly("pressure_Pa", &hil_controller_inputs::pressure_Pa)
      .def_readonly("draft_N", &hil_controller_inputs::draft_N)
      .def_readonly("vertical_force_N", &hil_controller_inputs::vertical_force_N)
      .def_readonly("drive_force_N", &hil_controller_inputs::drive_force_N)
      .def_readonly("rear_axle_load_N", &hil_controller_inputs::rear_axle_load_N)
      .def_readonly("front_axle_load_N", &hil_controller_inputs::front_axle_load_N)
      .def("__repr__", [](const hil_controller_inputs& in) {
        return "ControllerInputs(t=" + std::to_string(in.time_s) + " s, slip=" + std::to_string(in.slip) +
               ", target=" + std::to_string(in.target_slip) + ")";
      });

  // The step API.
  py::class_<tools::ControlStepper>(m, "Stepper")
      .def(py::init([](const plant::PlantConfig& p, const ecu::EcuConfig& e, const plant::Scenario& s,
                       const plant::Profile& prof) { return std::make_unique<tools::ControlStepper>(p, e, s, prof); }))
      .def("reset", [](tools::ControlStepper& s, std::uint64_t seed) { return inputs_or_none(s.reset(seed)); })
      .def("step", [](tools::ControlStepper& s, double v) { return inputs_or_none(s.step(v)); })
      // Into a preallocated float64 array of len(INPUT_FIELDS): False when the run ended.
      .def("step_into",
           [](tools::ControlStepper& s, double v, py::array_t<double, py::array::c_style> out) {
             if (out.size() != static_cast<py::ssize_t>(kInputFields.size())) {
               throw py::value_error("step_into: the array must have len(INPUT_FIELDS) elements");
             }
             const hil_controller_inputs* in = s.step(v);
             if (in == nullptr) return false;
             inputs_to(*in, out.mutable_data());
             return true;
           })
      .def_property_readonly("pending", &tools::ControlStepper::pending)
      .def_property_readonly("periods", [](const tools::ControlStepper& s) { return s.info().periods; })
      .def_property_readonly("controller_reset",
                             [](const tools::ControlStepper& s) { return s.info().controller_reset; })
      .def("truth",
           [](const tools::ControlStepper& s) -> py::object {
             if (s.info().plant == nullptr) return py::none();
             return row_of(bridge::plant_record_columns(), *s.info().plant);
           })
      .def("calibration", [](const tools::ControlStepper& s) { return calibration_dict(s.calibration()); })
      .def("result", [](const tools::ControlStepper& s) -> py::object {
        if (s.result() == nullptr) return py::none();
        return run_dict(*s.result(), MemorySink{});
      });
}
