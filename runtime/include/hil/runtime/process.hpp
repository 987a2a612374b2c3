// Child processes started from an argument vector (posix_spawnp), never through a shell: a path
// with a space or a quote is just an argument. Used by `hil run` for the daemons and the
// recorders, and by `hil report` for the plot script. Not for the real-time path.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <sys/types.h>

namespace hil::runtime {

struct SpawnOptions {
  std::filesystem::path cwd;          // empty: the caller's
  std::filesystem::path stdout_path;  // empty: inherited
  std::filesystem::path stderr_path;  // empty: inherited
  bool stdout_to_stderr = false;      // dup stderr onto stdout (after stderr_path is opened)
};

class ChildProcess {
 public:
  // Starts argv[0] (searched in PATH unless it contains a '/'). Throws std::runtime_error naming
  // the program and the cause when it cannot be started (not found, not executable, bad cwd).
  static ChildProcess spawn(const std::vector<std::string>& argv, const SpawnOptions& options = {});
  ChildProcess() = default;

  [[nodiscard]] pid_t pid() const noexcept { return pid_; }
  [[nodiscard]] const std::string& name() const noexcept { return name_; }
  // The exit status if the process has ended (128 + signal if a signal ended it), else nullopt.
  [[nodiscard]] std::optional<int> poll() noexcept;
  // Blocks until it ends; the exit status as poll() gives it.
  int wait() noexcept;
  // Sends `signo` if it still runs.
  void signal(int signo) const noexcept;
  [[nodiscard]] bool running() noexcept { return !poll().has_value(); }

 private:
  pid_t pid_ = -1;
  std::string name_;
  std::optional<int> status_;
};

// A process's memory as the kernel counts it (/proc/PID/status), in KiB.
struct ProcessMemory {
  std::int64_t rss_kB = 0;     // VmRSS: resident now
  std::int64_t hwm_kB = 0;     // VmHWM: the resident peak
  std::int64_t locked_kB = 0;  // VmLck: locked (mlockall)
};
// nullopt if the process does not exist (any more) or its status is unreadable.
[[nodiscard]] std::optional<ProcessMemory> process_memory(pid_t pid);

// The absolute path of `program` found in PATH (or `program` itself if it contains a '/' and is
// executable); nullopt if there is none.
[[nodiscard]] std::optional<std::filesystem::path> find_program(const std::string& program);

// The running program's own file (/proc/self/exe): to start another instance of it, or to tell
// one build from another. Throws std::runtime_error naming the cause if the kernel cannot say.
[[nodiscard]] std::filesystem::path self_executable();

}  // namespace hil::runtime
