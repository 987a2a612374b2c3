// Cooperative stop on SIGINT / SIGTERM: the handler only sets a flag (async-signal safe); loops
// poll stop_requested() and end cleanly, so what a run recorded is written out.
#pragma once

namespace hil::runtime {

// Installs the handlers for SIGINT and SIGTERM (idempotent).
void install_stop_handlers() noexcept;
[[nodiscard]] bool stop_requested() noexcept;
// Forgets a stop request: a host that goes on after an interrupted run (the Python package,
// where the next call is a new run) clears it first.
void clear_stop() noexcept;
// The signal that asked for the stop (SIGINT, SIGTERM), 0 if none or requested in-process.
[[nodiscard]] int stop_signal() noexcept;
void request_stop() noexcept;

}  // namespace hil::runtime
