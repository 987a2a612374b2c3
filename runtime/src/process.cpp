#include "hil/runtime/process.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <sys/wait.h>

extern char** environ;

namespace hil::runtime {
namespace {

int decode_status(int status) { return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status); }

struct FileActions {
  posix_spawn_file_actions_t fa{};
  FileActions() { posix_spawn_file_actions_init(&fa); }
  ~FileActions() { posix_spawn_file_actions_destroy(&fa); }
  FileActions(const FileActions&) = delete;
  FileActions& operator=(const FileActions&) = delete;
};

}  // namespace

ChildProcess ChildProcess::spawn(const std::vector<std::string>& argv, const SpawnOptions& o) {
  if (argv.empty()) throw std::invalid_argument("spawn: empty argument vector");
  if (!o.cwd.empty() && !std::filesystem::is_directory(o.cwd)) {
    throw std::runtime_error("cannot start " + argv[0] + ": working directory " + o.cwd.string() + " does not exist");
  }
  FileActions fa;
  if (!o.cwd.empty()) posix_spawn_file_actions_addchdir_np(&fa.fa, o.cwd.c_str());
  if (!o.stdout_path.empty()) {
    posix_spawn_file_actions_addopen(&fa.fa, STDOUT_FILENO, o.stdout_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  }
  if (!o.stderr_path.empty()) {
    posix_spawn_file_actions_addopen(&fa.fa, STDERR_FILENO, o.stderr_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  }
  if (o.stdout_to_stderr) posix_spawn_file_actions_adddup2(&fa.fa, STDERR_FILENO, STDOUT_FILENO);
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  ChildProcess p;
  p.name_ = std::filesystem::path(argv[0]).filename().string();
  // glibc reports a failed exec (not found, not executable, a bad file action) as the result.
  const int rc = posix_spawnp(&p.pid_, argv[0].c_str(), &fa.fa, nullptr, args.data(), environ);
  if (rc != 0) throw std::runtime_error("cannot start " + argv[0] + ": " + std::strerror(rc));
  return p;
}

std::optional<int> ChildProcess::poll() noexcept {
  if (status_ || pid_ <= 0) return status_;
  int status = 0;
  const pid_t r = waitpid(pid_, &status, WNOHANG);
  if (r == pid_) status_ = decode_status(status);
  if (r < 0 && errno == ECHILD) status_ = -1;
  return status_;
}

int ChildProcess::wait() noexcept {
  if (status_ || pid_ <= 0) return status_.value_or(-1);
  int status = 0;
  pid_t r = 0;
  while ((r = waitpid(pid_, &status, 0)) < 0 && errno == EINTR) {
  }
  status_ = r == pid_ ? decode_status(status) : -1;
  return *status_;
}

void ChildProcess::signal(int signo) const noexcept {
  if (pid_ > 0 && !status_) kill(pid_, signo);
}

std::optional<ProcessMemory> process_memory(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  if (!in) return std::nullopt;
  ProcessMemory m;
  bool rss = false;
  for (std::string line; std::getline(in, line);) {
    const auto value = [&line] { return std::strtoll(line.c_str() + line.find(':') + 1, nullptr, 10); };
    if (line.rfind("VmRSS:", 0) == 0) {
      m.rss_kB = value();
      rss = true;
    } else if (line.rfind("VmHWM:", 0) == 0) {
      m.hwm_kB = value();
    } else if (line.rfind("VmLck:", 0) == 0) {
      m.locked_kB = value();
    }
  }
  if (!rss) return std::nullopt;  // a zombie has no VmRSS line
  return m;
}

std::optional<std::filesystem::path> find_program(const std::string& program) {
  const auto executable = [](const std::filesystem::path& p) {
    return std::filesystem::is_regular_file(p) && access(p.c_str(), X_OK) == 0;
  };
  if (program.find('/') != std::string::npos) {
    if (executable(program)) return std::filesystem::path(program);
    return std::nullopt;
  }
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path != nullptr ? path : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const auto candidate = std::filesystem::path(dir.empty() ? "." : dir) / program;
    if (executable(candidate)) return candidate;
  }
  return std::nullopt;
}

std::filesystem::path self_executable() {
  std::error_code ec;
  auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot find this program's own file (/proc/self/exe): " + ec.message());
  return p;
}

}  // namespace hil::runtime
