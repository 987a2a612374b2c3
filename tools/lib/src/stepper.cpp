#include "hil/tools/stepper.hpp"

#include <ucontext.h>

#include <cstring>
#include <stdexcept>

#include <sys/mman.h>

#include "hil/ecu/design.hpp"
#include "hil/runtime/toml_reader.hpp"

#if defined(__SANITIZE_ADDRESS__)
#define HIL_STEPPER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define HIL_STEPPER_ASAN 1
#endif
#endif
#ifdef HIL_STEPPER_ASAN
#include <sanitizer/common_interface_defs.h>
#endif

namespace hil::tools {

struct ControlStepper::Impl {
  static constexpr std::size_t kStackBytes = std::size_t{8} << 20;  // as a thread's; committed as used
  Impl() {
    stack = mmap(nullptr, kStackBytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_STACK, -1, 0);
    if (stack == MAP_FAILED) throw std::runtime_error(std::string("step API: no stack: ") + std::strerror(errno));
    (void)mprotect(stack, 4096, PROT_NONE);  // a guard page below it: an overflow faults
  }
  ~Impl() { (void)munmap(stack, kStackBytes); }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  // From the caller into the run, until it pauses in a step or ends.
  void enter() {
#ifdef HIL_STEPPER_ASAN
    void* fake = nullptr;
    __sanitizer_start_switch_fiber(&fake, stack, kStackBytes);
    (void)swapcontext(&caller, &fiber);
    __sanitizer_finish_switch_fiber(fake, nullptr, nullptr);
#else
    (void)swapcontext(&caller, &fiber);
#endif
  }
  // From the run back to the caller (a pause); returns when the caller resumes it.
  void leave() {
#ifdef HIL_STEPPER_ASAN
    void* fake = nullptr;
    __sanitizer_start_switch_fiber(&fake, caller_bottom, caller_size);
    (void)swapcontext(&fiber, &caller);
    __sanitizer_finish_switch_fiber(fake, &caller_bottom, &caller_size);
#else
    (void)swapcontext(&fiber, &caller);
#endif
  }
  // First thing on the run's stack.
  void arrived() {
#ifdef HIL_STEPPER_ASAN
    __sanitizer_finish_switch_fiber(nullptr, &caller_bottom, &caller_size);
#endif
  }
  // Last thing on the run's stack (it returns to the caller through uc_link).
  void ending() {
#ifdef HIL_STEPPER_ASAN
    __sanitizer_start_switch_fiber(nullptr, caller_bottom, caller_size);
#endif
  }

  static void body(ControlStepper* s) noexcept;  // the run, on its stack
  static void on_reset(ControlStepper* s) noexcept;
  static double on_step(ControlStepper* s, const hil_controller_inputs& in) noexcept;

  void* stack = nullptr;
  ucontext_t caller{}, fiber{};
  const void* caller_bottom = nullptr;
  std::size_t caller_size = 0;
};

namespace {

thread_local ControlStepper* t_stepper = nullptr;  // the stepper whose run is on this thread

struct Instance {
  ControlStepper* owner;
};

}  // namespace

// The step API's controller: the ECU's calls into the caller (the run pauses in step()).
struct StepApiController {
  static hil_controller* create(const double* /*params*/, const hil_calibration* /*cal*/, char* error,
                                std::size_t error_size) {
    if (t_stepper == nullptr) {
      std::snprintf(error, error_size, "the step-api controller runs only inside a ControlStepper");
      return nullptr;
    }
    return reinterpret_cast<hil_controller*>(new Instance{t_stepper});
  }
  static void destroy(hil_controller* self) { delete reinterpret_cast<Instance*>(self); }
  static void reset(hil_controller* self) { ControlStepper::Impl::on_reset(reinterpret_cast<Instance*>(self)->owner); }
  static std::int32_t step(hil_controller* self, const hil_controller_inputs* in, hil_controller_outputs* out) {
    const double v = ControlStepper::Impl::on_step(reinterpret_cast<Instance*>(self)->owner, *in);
    out->valve_V = static_cast<float>(v);
    out->telemetry[HIL_TEL_ERROR] = in->slip - in->target_slip;
    out->telemetry[HIL_TEL_COMMAND] = static_cast<float>(v);
    return 0;
  }
  static std::int32_t get_param(const hil_controller* /*self*/, std::uint32_t /*index*/, double* /*value*/) {
    return 1;
  }
  static std::int32_t set_param(hil_controller* /*self*/, std::uint32_t /*index*/, double /*value*/) { return 1; }
};

namespace {
const hil_controller_descriptor kStepApiDescriptor = {
    HIL_CONTROLLER_ABI_VERSION,
    sizeof(hil_controller_descriptor),
    "step-api",
    "the valve voltage given by the caller of the step API (ControlStepper)",
    nullptr,
    0,
    0,
    {nullptr, nullptr, nullptr, nullptr},
    {nullptr, nullptr, nullptr, nullptr},
    "V",
    &StepApiController::create,
    &StepApiController::destroy,
    &StepApiController::reset,
    &StepApiController::step,
    &StepApiController::get_param,
    &StepApiController::set_param,
};

const ecu::ControllerType& step_api_type() {
  static const ecu::ControllerType t = [] {
    ecu::register_in_process_controller(&kStepApiDescriptor, nullptr, "the step API (ControlStepper)", "step-api 1");
    return ecu::ControllerType::resolve(std::string(ecu::kInProcessPrefix) + kStepApiDescriptor.name);
  }();
  return t;
}
}  // namespace

ControlStepper::ControlStepper(plant::PlantConfig plant_cfg, ecu::EcuConfig ecu_cfg, plant::Scenario scenario,
                               plant::Profile profile)
    : plant_cfg_(std::move(plant_cfg)),
      ecu_cfg_(std::move(ecu_cfg)),
      scenario_(std::move(scenario)),
      profile_(std::move(profile)),
      impl_(std::make_unique<Impl>()) {
  // The caller's time between two steps is not the controller's: no step-time guard.
  ecu_cfg_.step_budget_s = 1e6;
  calibration_ = ecu::controller_calibration(ecu_cfg_, ecu::nominal_tractor(ecu_cfg_));
  (void)step_api_type();
}

ControlStepper::~ControlStepper() {
  try {
    finish_run();
  } catch (...) {  // NOLINT(bugprone-empty-catch): a destructor ends the run whatever it threw
  }
}

void ControlStepper::Impl::body(ControlStepper* s) noexcept {
  s->impl_->arrived();
  try {
    s->result_.emplace(run_offline(s->plant_cfg_, s->ecu_cfg_, s->scenario_, step_api_type(), s->profile_, s->seed_,
                                   nullptr, nullptr, &s->observer_));
    s->info_.plant = s->result_->plant.series.empty() ? nullptr : &s->result_->plant.series.back();
  } catch (...) {
    s->error_ = std::current_exception();
    s->info_.plant = nullptr;
  }
  s->state_ = State::kDone;
  s->impl_->ending();
}

void ControlStepper::Impl::on_reset(ControlStepper* s) noexcept { s->reset_seen_ = true; }

double ControlStepper::Impl::on_step(ControlStepper* s, const hil_controller_inputs& in) noexcept {
  if (s->stop_) return s->calibration_.valve_neutral_V;  // ending the run: no more pauses
  s->inputs_ = in;
  s->info_.periods = static_cast<std::int64_t>(in.period - s->last_period_);
  s->last_period_ = in.period;
  s->info_.controller_reset = s->reset_seen_;
  s->reset_seen_ = false;
  s->info_.plant = s->observer_.executive != nullptr ? s->observer_.executive->latest_record() : nullptr;
  s->state_ = State::kPaused;
  s->impl_->leave();
  if (s->stop_) return s->calibration_.valve_neutral_V;
  return s->action_V_;
}

namespace {
void fiber_entry(unsigned hi, unsigned lo) {
  const auto p = (static_cast<std::uintptr_t>(hi) << 32) | static_cast<std::uintptr_t>(lo);
  ControlStepper::Impl::body(reinterpret_cast<ControlStepper*>(p));  // NOLINT(performance-no-int-to-ptr)
}
}  // namespace

void ControlStepper::resume() {
  ControlStepper* const outer = t_stepper;
  t_stepper = this;
  impl_->enter();
  t_stepper = outer;
}

void ControlStepper::finish_run() {
  if (state_ != State::kPaused) return;
  stop_ = true;  // the run ends at its next tick, answering neutral meanwhile
  resume();
}

const hil_controller_inputs* ControlStepper::reset(std::uint64_t seed) {
  finish_run();
  result_.reset();
  error_ = nullptr;
  stop_ = false;
  seed_ = seed;
  last_period_ = 0;
  reset_seen_ = false;
  info_ = StepInfo{};
  observer_ = OfflineObserver{};
  observer_.stop = &stop_;
  if (getcontext(&impl_->fiber) != 0) throw std::runtime_error("step API: getcontext failed");
  impl_->fiber.uc_stack.ss_sp = impl_->stack;
  impl_->fiber.uc_stack.ss_size = Impl::kStackBytes;
  impl_->fiber.uc_link = &impl_->caller;
  const auto p = reinterpret_cast<std::uintptr_t>(this);
  // makecontext passes int arguments: the pointer in two halves.
  makecontext(&impl_->fiber, reinterpret_cast<void (*)()>(&fiber_entry), 2, static_cast<unsigned>(p >> 32),
              static_cast<unsigned>(p & 0xffffffffU));
  state_ = State::kIdle;
  resume();
  if (error_) std::rethrow_exception(error_);
  return state_ == State::kPaused ? &inputs_ : nullptr;
}

const hil_controller_inputs* ControlStepper::step(double valve_V) {
  if (state_ != State::kPaused) {
    throw std::logic_error(state_ == State::kDone ? "step(): the run has ended (reset() starts another)"
                                                  : "step(): no run (reset() starts one)");
  }
  action_V_ = valve_V;
  state_ = State::kIdle;
  resume();
  if (error_) std::rethrow_exception(error_);
  return state_ == State::kPaused ? &inputs_ : nullptr;
}

}  // namespace hil::tools
