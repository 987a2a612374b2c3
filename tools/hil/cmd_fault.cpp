// `hil fault RUN_FOLDER KEY=VALUE ...`: a live bus fault into a running `hil run --ecu-can` (and so
// `hil test` in a HIL mode): the keys of one [[faults]] table (docs/testing.md), start_s counted from
// now (default 0), sent to the run's fault gateway, which validates it like a scenario's fault and
// answers. Values are TOML; a bare word is taken as a string (frame=SpeedSensors).
//
//   hil fault runs/steady-smc-20261215-140000 kind=stop frame=SpeedSensors duration_s=0.5
//
// Exit codes: 0 the gateway took the fault; 2 it refused it (the reason printed); 3 no gateway
// running for that folder (no --ecu-can, the run ended, or it did not answer within 2 s).
#include <poll.h>
#include <unistd.h>

#include <array>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <sys/socket.h>
#include <sys/un.h>

#include "commands.hpp"
#include "hil/runtime/toml_reader.hpp"

namespace hil::cli {
namespace {

namespace fs = std::filesystem;

// KEY=VALUE -> a TOML line; a value that is not a TOML number, boolean, string or array is quoted.
std::string toml_line(const std::string& arg) {
  const auto eq = arg.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw runtime::ConfigError("hil fault: \"" + arg + "\" is not KEY=VALUE (e.g. kind=stop)");
  }
  const std::string key = arg.substr(0, eq), value = arg.substr(eq + 1);
  for (const char c : key) {
    if (std::isalnum(static_cast<unsigned char>(c)) == 0 && c != '_') {
      throw runtime::ConfigError("hil fault: \"" + key + "\" is not a key");
    }
  }
  // (0x... is an id, which the fault tables take as a string.)
  const bool hex = value.rfind("0x", 0) == 0 || value.rfind("0X", 0) == 0;
  const bool literal =
      !hex && (value == "true" || value == "false" || (!value.empty() && (value[0] == '"' || value[0] == '[')) ||
               (!value.empty() && (std::isdigit(static_cast<unsigned char>(value[0])) != 0 || value[0] == '-' ||
                                   value[0] == '+' || value[0] == '.')));
  if (literal) return key + " = " + value + "\n";
  std::string quoted = "\"";
  for (const char c : value) {
    if (c == '"' || c == '\\') quoted += '\\';
    quoted += c;
  }
  return key + " = " + quoted + "\"\n";
}

class Socket {
 public:
  Socket() : fd_(::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0)) {}
  ~Socket() {
    if (fd_ >= 0) ::close(fd_);
    if (!bound_.empty()) ::unlink(bound_.c_str());
  }
  Socket(const Socket&) = delete;
  Socket& operator=(const Socket&) = delete;
  int fd() const { return fd_; }
  bool bind_to(const std::string& path) {
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::snprintf(a.sun_path, sizeof a.sun_path, "%s", path.c_str());
    ::unlink(path.c_str());
    if (::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) return false;
    bound_ = path;
    return true;
  }

 private:
  int fd_;
  std::string bound_;
};

}  // namespace

void add_fault_command(CLI::App& app) {
  struct Options {
    std::string run;
    std::vector<std::string> keys;
    double timeout_s = 2.0;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("fault", "Inject a bus fault into a running hil run (its fault gateway), now");
  cmd->add_option("run", o->run, "the run folder of a running hil run --ecu-can")->required();
  cmd->add_option("keys", o->keys, "the fault's keys, as in a [[faults]] table: kind=stop frame=SpeedSensors ...")
      ->required();
  cmd->add_option("--timeout", o->timeout_s, "how long to wait for the gateway's answer [s]")->capture_default_str();
  cmd->callback([o] {
    std::string toml = "[[faults]]\n";
    bool has_start = false;
    for (const auto& k : o->keys) {
      toml += toml_line(k);
      has_start = has_start || k.rfind("start_s=", 0) == 0;
    }
    if (!has_start) toml += "start_s = 0.0\n";
    (void)runtime::TomlReader::parse(toml, "hil fault");  // a syntax error here, not in the gateway
    const fs::path control = fs::path(o->run) / "gateway.control";
    std::ifstream in(control);
    std::string socket_path;
    if (!in || !std::getline(in, socket_path) || socket_path.empty()) {
      std::fprintf(stderr,
                   "hil fault: no fault gateway for %s (%s missing): is a `hil run --ecu-can ...` running there? "
                   "(live faults need the gateway: give the ECU its own bus)\n",
                   o->run.c_str(), control.c_str());
      throw CommandResult{3};
    }
    Socket s;
    if (s.fd() < 0 || !s.bind_to("/tmp/hil-fault-" + std::to_string(::getpid()) + ".sock")) {
      std::fprintf(stderr, "hil fault: cannot open a reply socket: %s\n", std::strerror(errno));
      throw CommandResult{1};
    }
    sockaddr_un to{};
    to.sun_family = AF_UNIX;
    std::snprintf(to.sun_path, sizeof to.sun_path, "%s", socket_path.c_str());
    if (::sendto(s.fd(), toml.data(), toml.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to) < 0) {
      std::fprintf(stderr, "hil fault: the gateway at %s does not listen (%s): the run has ended?\n",
                   socket_path.c_str(), std::strerror(errno));
      throw CommandResult{3};
    }
    pollfd p{s.fd(), POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(o->timeout_s * 1000)) <= 0) {
      std::fprintf(stderr, "hil fault: no answer from the gateway within %.1f s\n", o->timeout_s);
      throw CommandResult{3};
    }
    std::array<char, 4096> buf{};
    const ssize_t n = ::recv(s.fd(), buf.data(), buf.size() - 1, 0);
    const std::string answer(buf.data(), n > 0 ? static_cast<std::size_t>(n) : 0);
    std::printf("%s\n", answer.c_str());
    throw CommandResult{answer.rfind("ok:", 0) == 0 ? 0 : 2};
  });
}

}  // namespace hil::cli
