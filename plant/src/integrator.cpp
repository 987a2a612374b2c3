#include "hil/plant/integrator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

namespace hil::plant {
namespace {

// Breakpoints closer than this to a tick boundary are taken at the boundary.
constexpr double kBreakpointSnap_s = 1e-9;

int rhs_trampoline(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
  const auto* self = static_cast<const PlantIntegrator*>(user);
  return self->rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
}

// Forward-difference Jacobian into CVODE's dense matrix. CVODE's built-in difference quotient
// clones an N_Vector (a heap allocation) on every call; this one uses the scratch vectors CVODE
// hands in, so a tick never allocates.
int jac_trampoline(sunrealtype t, N_Vector y, N_Vector fy, SUNMatrix jac, void* user, N_Vector tmp1, N_Vector tmp2,
                   N_Vector /*tmp3*/) {
  const auto* self = static_cast<const PlantIntegrator*>(user);
  return self->jacobian(t, N_VGetArrayPointer(y), N_VGetArrayPointer(fy), SM_DATA_D(jac), N_VGetArrayPointer(tmp1),
                        N_VGetArrayPointer(tmp2));
}

// CVODE's vector operations on our fixed-length state: the serial N_Vector's own are generic (any
// length, special cases, a call per vector in the fused ones) and took half the run time on 13
// elements. These replace them in the template vector, and so in every clone CVODE makes.
namespace fixed {
constexpr int kN = kNumStates;
inline sunrealtype* d(N_Vector v) noexcept { return NV_DATA_S(v); }
void linear_sum(sunrealtype a, N_Vector x, sunrealtype b, N_Vector y, N_Vector z) {
  const sunrealtype *xd = d(x), *yd = d(y);
  sunrealtype* zd = d(z);
  for (int i = 0; i < kN; ++i) zd[i] = a * xd[i] + b * yd[i];
}
void constant(sunrealtype c, N_Vector z) {
  sunrealtype* zd = d(z);
  for (int i = 0; i < kN; ++i) zd[i] = c;
}
void prod(N_Vector x, N_Vector y, N_Vector z) {
  for (int i = 0; i < kN; ++i) d(z)[i] = d(x)[i] * d(y)[i];
}
void div(N_Vector x, N_Vector y, N_Vector z) {
  for (int i = 0; i < kN; ++i) d(z)[i] = d(x)[i] / d(y)[i];
}
void scale(sunrealtype c, N_Vector x, N_Vector z) {
  for (int i = 0; i < kN; ++i) d(z)[i] = c * d(x)[i];
}
void abs(N_Vector x, N_Vector z) {
  for (int i = 0; i < kN; ++i) d(z)[i] = std::abs(d(x)[i]);
}
void inv(N_Vector x, N_Vector z) {
  for (int i = 0; i < kN; ++i) d(z)[i] = 1.0 / d(x)[i];
}
void add_const(N_Vector x, sunrealtype b, N_Vector z) {
  for (int i = 0; i < kN; ++i) d(z)[i] = d(x)[i] + b;
}
sunrealtype wsqrsum(N_Vector x, N_Vector w) {
  sunrealtype s = 0.0;
  for (int i = 0; i < kN; ++i) {
    const sunrealtype p = d(x)[i] * d(w)[i];
    s += p * p;
  }
  return s;
}
sunrealtype wrms_norm(N_Vector x, N_Vector w) { return std::sqrt(wsqrsum(x, w) / kN); }
sunrealtype max_norm(N_Vector x) {
  sunrealtype m = 0.0;
  for (int i = 0; i < kN; ++i) m = std::max(m, std::abs(d(x)[i]));
  return m;
}
// z may be X[0] (element by element, each read before the write).
int linear_combination(int nvec, sunrealtype* c, N_Vector* X, N_Vector z) {
  sunrealtype* zd = d(z);
  for (int i = 0; i < kN; ++i) {
    sunrealtype s = 0.0;
    for (int k = 0; k < nvec; ++k) s += c[k] * d(X[k])[i];
    zd[i] = s;
  }
  return 0;
}
int scale_add_multi(int nvec, sunrealtype* a, N_Vector x, N_Vector* Y, N_Vector* Z) {
  const sunrealtype* xd = d(x);
  for (int k = 0; k < nvec; ++k) {
    const sunrealtype* yd = d(Y[k]);
    sunrealtype* zd = d(Z[k]);
    for (int i = 0; i < kN; ++i) zd[i] = a[k] * xd[i] + yd[i];
  }
  return 0;
}
void install(N_Vector v) {
  auto* o = v->ops;
  o->nvlinearsum = linear_sum;
  o->nvconst = constant;
  o->nvprod = prod;
  o->nvdiv = div;
  o->nvscale = scale;
  o->nvabs = abs;
  o->nvinv = inv;
  o->nvaddconst = add_const;
  o->nvwrmsnorm = wrms_norm;
  o->nvwsqrsumlocal = wsqrsum;
  o->nvmaxnorm = max_norm;
  o->nvlinearcombination = linear_combination;
  o->nvscaleaddmulti = scale_add_multi;
}
}  // namespace fixed

void check(bool ok, const char* what) {
  if (!ok) throw std::runtime_error(std::string("CVODE set-up failed: ") + what);
}

}  // namespace

const char* to_string(StepStatus s) noexcept {
  switch (s) {
    case StepStatus::kOk:
      return "ok";
    case StepStatus::kTooMuchWork:
      return "too much work in one tick";
    case StepStatus::kSolverFailure:
      return "solver failure";
  }
  return "?";
}

struct PlantIntegrator::Sundials {
  SUNContext ctx = nullptr;
  N_Vector y = nullptr;
  N_Vector abstol = nullptr;
  SUNMatrix a = nullptr;
  SUNLinearSolver ls = nullptr;
  SUNNonlinearSolver nls = nullptr;
  void* cvode = nullptr;
  ~Sundials() {
    if (cvode != nullptr) CVodeFree(&cvode);
    if (nls != nullptr) SUNNonlinSolFree(nls);
    if (ls != nullptr) SUNLinSolFree(ls);
    if (a != nullptr) SUNMatDestroy(a);
    if (abstol != nullptr) N_VDestroy(abstol);
    if (y != nullptr) N_VDestroy(y);
    if (ctx != nullptr) SUNContext_Free(&ctx);
  }
};

PlantIntegrator::PlantIntegrator(const TractorPlant& plant, const Signal& soil, const Signal& cone_index,
                                 const IntegratorSettings& settings, const State& x0, double valve_voltage_V)
    : plant_(plant),
      soil_(soil),
      cone_(cone_index),
      settings_(settings),
      s_(std::make_unique<Sundials>()),
      x_(x0),
      valve_voltage_V_(valve_voltage_V) {
  if (!(settings_.tick_s > 0.0)) throw std::runtime_error("integrator tick must be > 0 s");
  check(SUNContext_Create(nullptr, &s_->ctx) == 0, "SUNContext_Create");
  s_->y = N_VNew_Serial(kNumStates, s_->ctx);
  s_->abstol = N_VNew_Serial(kNumStates, s_->ctx);
  check(s_->y != nullptr && s_->abstol != nullptr, "N_VNew_Serial");
  check(NV_LENGTH_S(s_->y) == kNumStates, "state length");
  fixed::install(s_->y);  // before CVodeInit: CVODE's vectors are clones of this one
  for (int i = 0; i < kNumStates; ++i) {
    NV_Ith_S(s_->y, i) = x0[i];
    NV_Ith_S(s_->abstol, i) = settings_.absolute_tolerance[static_cast<std::size_t>(i)];
  }
  const bool bdf = settings_.method == IntegratorSettings::Method::kBdf;
  s_->cvode = CVodeCreate(bdf ? CV_BDF : CV_ADAMS, s_->ctx);
  check(s_->cvode != nullptr, "CVodeCreate");
  check(CVodeInit(s_->cvode, rhs_trampoline, 0.0, s_->y) == CV_SUCCESS, "CVodeInit");
  check(CVodeSVtolerances(s_->cvode, settings_.relative_tolerance, s_->abstol) == CV_SUCCESS, "CVodeSVtolerances");
  check(CVodeSetUserData(s_->cvode, this) == CV_SUCCESS, "CVodeSetUserData");
  if (bdf) {
    s_->a = SUNDenseMatrix(kNumStates, kNumStates, s_->ctx);
    s_->ls = SUNLinSol_Dense(s_->y, s_->a, s_->ctx);
    check(s_->a != nullptr && s_->ls != nullptr, "dense matrix / linear solver");
    check(CVodeSetLinearSolver(s_->cvode, s_->ls, s_->a) == CV_SUCCESS, "CVodeSetLinearSolver");
    check(CVodeSetJacFn(s_->cvode, jac_trampoline) == CV_SUCCESS, "CVodeSetJacFn");
  } else {
    s_->nls = SUNNonlinSol_FixedPoint(s_->y, 0, s_->ctx);
    check(s_->nls != nullptr, "SUNNonlinSol_FixedPoint");
    check(CVodeSetNonlinearSolver(s_->cvode, s_->nls) == CV_SUCCESS, "CVodeSetNonlinearSolver");
  }
  for (std::size_t i = 0; i < kNumStates; ++i) {
    // Typical magnitude of each state: where its absolute tolerance meets the relative one.
    typical_[static_cast<int>(i)] = settings_.absolute_tolerance[i] / settings_.relative_tolerance;
  }
  check(CVodeSetMaxNumSteps(s_->cvode, settings_.max_internal_steps_per_tick) == CV_SUCCESS, "CVodeSetMaxNumSteps");
  check(CVodeSetMaxOrd(s_->cvode, settings_.max_order) == CV_SUCCESS, "CVodeSetMaxOrd");
  // Silence CVODE's own stderr messages: failures are returned as StepStatus and counted.
  check(CVodeSetErrFile(s_->cvode, nullptr) == CV_SUCCESS, "CVodeSetErrFile");
}

PlantIntegrator::~PlantIntegrator() = default;

double PlantIntegrator::soil_k_N_per_m2() const noexcept { return soil_.value(time_s()); }
double PlantIntegrator::cone_index_factor() const noexcept { return cone_.value(time_s()); }

PlantOutputs PlantIntegrator::outputs() const noexcept {
  return plant_.outputs(x_, PlantInputs{valve_voltage_V_, soil_k_N_per_m2(), cone_index_factor()});
}

SensedSignals PlantIntegrator::sensed() const noexcept {
  return plant_.sensed(x_, PlantInputs{valve_voltage_V_, soil_k_N_per_m2(), cone_index_factor()});
}

double PlantIntegrator::next_breakpoint(double t_s) const noexcept {
  return std::min(soil_.next_breakpoint(t_s), cone_.next_breakpoint(t_s));
}

int PlantIntegrator::rhs(double t, const double* y, double* ydot) const noexcept {
  ++rhs_evals_;
  const Eigen::Map<const State> x(y);
  State dx;
  plant_.derivatives(x, PlantInputs{valve_voltage_V_, soil_.value(t), cone_.value(t)}, dx);
  if (!dx.allFinite()) return 1;  // recoverable: CVODE retries with a smaller step
  Eigen::Map<State> out(ydot);
  out = dx;
  return 0;
}

int PlantIntegrator::jacobian(double t, const double* y, const double* fy, double* jac_col_major, double* y_work,
                              double* f_work) const noexcept {
  ++jacobian_evals_;
  const double sqrt_eps = std::sqrt(std::numeric_limits<double>::epsilon());
  for (int i = 0; i < kNumStates; ++i) y_work[i] = y[i];
  for (int j = 0; j < kNumStates; ++j) {
    const double inc = sqrt_eps * std::max(std::abs(y[j]), typical_[j]);
    y_work[j] = y[j] + inc;
    const int flag = rhs(t, y_work, f_work);
    y_work[j] = y[j];
    if (flag != 0) return flag;
    for (int i = 0; i < kNumStates; ++i) jac_col_major[j * kNumStates + i] = (f_work[i] - fy[i]) / inc;
  }
  return 0;
}

void PlantIntegrator::set_valve_voltage(double voltage_V) noexcept {
  if (voltage_V == valve_voltage_V_) return;
  const auto& valve = plant_.valve();
  using Restart = IntegratorSettings::ValveRestart;
  const bool changed =
      settings_.valve_restart == Restart::kEvery
          ? valve.ratio(voltage_V) != valve.ratio(valve_voltage_V_)
          : settings_.valve_restart == Restart::kBranch && valve.branch(voltage_V) != valve.branch(valve_voltage_V_);
  // CVODE must not have integrated past the present tick with the old voltage: if it has (the
  // hold promised more), restart here from the interpolated state, which is exact to the
  // tolerances.
  if (integrated_to_s() > time_s() + kBreakpointSnap_s) {
    ++input_restarts_;
    reinit_pending_ = true;
  }
  reinit_pending_ = reinit_pending_ || changed;
  valve_voltage_V_ = voltage_V;
  hold_until_tick_ = 0;
}

double PlantIntegrator::integrated_to_s() const noexcept {
  sunrealtype tn = 0.0;
  if (CVodeGetCurrentTime(s_->cvode, &tn) != CV_SUCCESS) return time_s();
  return tn;
}

void PlantIntegrator::reinit(double t) noexcept {
  for (int i = 0; i < kNumStates; ++i) NV_Ith_S(s_->y, i) = x_[i];
  CVodeReInit(s_->cvode, t, s_->y);
  ++reinits_;
  cvode_steps_seen_ = 0;  // CVodeReInit resets CVODE's step counter
}

std::int64_t PlantIntegrator::new_steps() noexcept {
  long steps = 0;
  CVodeGetNumSteps(s_->cvode, &steps);
  const std::int64_t n = steps - cvode_steps_seen_;
  cvode_steps_seen_ = steps;
  return n;
}

void PlantIntegrator::set_step_bound(std::int64_t ticks) noexcept {
  if (ticks == step_bound_ticks_) return;
  CVodeSetMaxNumSteps(s_->cvode, settings_.max_internal_steps_per_tick * static_cast<long>(ticks));
  step_bound_ticks_ = ticks;
}

StepStatus PlantIntegrator::step_ticks(std::int64_t n) noexcept {
  if (n < 1) return StepStatus::kOk;
  const double t0 = time_s();
  const double t_end = static_cast<double>(tick_ + n) * settings_.tick_s;
  WorkCounters work{};
  const std::int64_t rhs_at_start = rhs_evals_, jac_at_start = jacobian_evals_, reinits_at_start = reinits_;
  // The input signals' next breakpoint after the present time.
  const double bp_first = next_breakpoint(t0 + kBreakpointSnap_s);
  if (!reinit_pending_ && integrated_to_s() >= t_end - kBreakpointSnap_s) {
    // CVODE is already past this tick (the input was held): its interpolant gives the state.
    CVodeGetDky(s_->cvode, t_end, 0, s_->y);
    for (int i = 0; i < kNumStates; ++i) x_[i] = NV_Ith_S(s_->y, i);
    if (std::abs(bp_first - t_end) <= kBreakpointSnap_s) reinit_pending_ = true;
  } else {
    set_step_bound(n);
    // Where CVODE may go without stopping: the end of the held input, at least this call's end.
    const double t_hold =
        std::max(t_end, static_cast<double>(std::max(hold_until_tick_, tick_ + n)) * settings_.tick_s);
    if (reinit_pending_) {
      reinit(t0);
      reinit_pending_ = false;
    }
    double t = t0;
    double bp = bp_first;
    while (t < t_end) {
      // The soil signal's breakpoint: inside this call, a stop and a restart there; beyond it,
      // CVODE may go no further than the last tick boundary before it (so that it never steps
      // across it, and the call that reaches it restarts there).
      const bool split = bp < t_end - kBreakpointSnap_s;
      double tout = t_end, t_stop = t_hold;
      if (split) {
        tout = t_stop = bp;
      } else {
        const double bp_tick = std::floor(bp / settings_.tick_s + 1e-6) * settings_.tick_s;
        t_stop = std::max(t_end, std::min(t_hold, bp_tick));
      }
      CVodeSetStopTime(s_->cvode, t_stop);
      sunrealtype t_reached = t;
      const int flag = CVode(s_->cvode, tout, s_->y, &t_reached, CV_NORMAL);
      work.steps += new_steps();
      if (flag < 0) {
        status_ = flag == CV_TOO_MUCH_WORK ? StepStatus::kTooMuchWork : StepStatus::kSolverFailure;
        // Restart from the last good state at the tick boundary so the run can go on (and be seen).
        reinit_pending_ = true;
        break;
      }
      for (int i = 0; i < kNumStates; ++i) x_[i] = NV_Ith_S(s_->y, i);
      t = tout;
      if (split) {
        reinit(t);  // the input jumps (or kinks) here: restart the multistep history
        bp = next_breakpoint(t + kBreakpointSnap_s);
      } else if (std::abs(bp - t_end) <= kBreakpointSnap_s) {
        reinit_pending_ = true;  // at the end of this call
      }
    }
  }
  const StepStatus status = status_;
  status_ = StepStatus::kOk;
  work.rhs_evals = rhs_evals_ - rhs_at_start;
  work.jacobian_evals = jacobian_evals_ - jac_at_start;
  work.reinits = reinits_ - reinits_at_start;
  work.input_restarts = input_restarts_ - input_restarts_reported_;  // counted when the voltage changed
  input_restarts_reported_ = input_restarts_;
  last_ = work;
  total_ += work;
  tick_ += n;
  return status;
}

}  // namespace hil::plant
