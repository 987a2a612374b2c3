#include "hil/runtime/stop.hpp"

#include <csignal>

namespace hil::runtime {
namespace {

volatile std::sig_atomic_t g_stop = 0;
volatile std::sig_atomic_t g_signal = 0;

extern "C" void on_stop_signal(int signo) {
  g_signal = signo;
  g_stop = 1;
}

}  // namespace

void install_stop_handlers() noexcept {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: a blocking wait returns EINTR and the loop sees the flag
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool stop_requested() noexcept { return g_stop != 0; }
int stop_signal() noexcept { return g_signal; }
void request_stop() noexcept { g_stop = 1; }
void clear_stop() noexcept {
  g_stop = 0;
  g_signal = 0;
}

}  // namespace hil::runtime
