#include "hil/console/live_fault.hpp"

#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include <sys/socket.h>
#include <sys/un.h>
#include <toml++/toml.h>

#include "hil/runtime/toml_reader.hpp"

namespace hil::console {
namespace {

namespace fs = std::filesystem;

// KEY=VALUE -> a TOML line; a value that is not a TOML number, boolean, string or array is quoted.
std::string toml_line(const std::string& arg) {
  const auto eq = arg.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw runtime::ConfigError("\"" + arg + "\" is not KEY=VALUE (e.g. kind=stop)");
  }
  const std::string key = arg.substr(0, eq), value = arg.substr(eq + 1);
  for (const char c : key) {
    if (std::isalnum(static_cast<unsigned char>(c)) == 0 && c != '_') {
      throw runtime::ConfigError("\"" + key + "\" is not a key");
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
  [[nodiscard]] int fd() const { return fd_; }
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

std::string fault_table(const std::vector<std::string>& key_values) {
  std::string toml = "[[faults]]\n";
  bool has_start = false;
  for (const auto& k : key_values) {
    toml += toml_line(k);
    has_start = has_start || k.rfind("start_s=", 0) == 0;
  }
  if (!has_start) toml += "start_s = 0.0\n";
  (void)runtime::TomlReader::parse(toml, "live fault");  // a syntax error here, not in the gateway
  return toml;
}

CatalogueFault catalogue_fault(const fs::path& file) {
  toml::table root;
  try {
    root = toml::parse_file(file.string());
  } catch (const toml::parse_error& e) {
    throw runtime::ConfigError(file.string() + ": " + std::string(e.description()));
  }
  const auto* faults = root["faults"].as_array();
  if (faults == nullptr || faults->empty() || !faults->front().is_table()) {
    throw runtime::ConfigError(file.string() + ": no [[faults]] table");
  }
  toml::table t = *faults->front().as_table();
  t.insert_or_assign("start_s", 0.0);  // now
  std::ostringstream s;
  s << "[[faults]]\n" << t << "\n";
  CatalogueFault c;
  c.name = file.stem().string();
  c.description = root["description"].value_or(std::string{});
  c.table = s.str();
  return c;
}

std::vector<CatalogueFault> fault_catalogue(const fs::path& dir) {
  std::vector<CatalogueFault> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.path().extension() != ".toml") continue;
    try {
      out.push_back(catalogue_fault(e.path()));
    } catch (const runtime::ConfigError&) {
      // a case without a live-injectable fault table: not part of the catalogue
    }
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  return out;
}

FaultAnswer send_live_fault(const fs::path& run_folder, const std::string& table, double timeout_s) {
  const fs::path control = run_folder / "gateway.control";
  std::ifstream in(control);
  std::string socket_path;
  if (!in || !std::getline(in, socket_path) || socket_path.empty()) {
    return {3, "no fault gateway for " + run_folder.string() + " (" + control.string() +
                   " missing): is a `hil run --ecu-can ...` running there? (live faults need the gateway: give the "
                   "ECU its own bus)"};
  }
  static std::atomic<unsigned> serial{0};
  Socket s;
  const std::string reply = "/tmp/hil-fault-" + std::to_string(::getpid()) + "-" + std::to_string(serial++) + ".sock";
  if (s.fd() < 0 || !s.bind_to(reply)) return {1, std::string("cannot open a reply socket: ") + std::strerror(errno)};
  sockaddr_un to{};
  to.sun_family = AF_UNIX;
  std::snprintf(to.sun_path, sizeof to.sun_path, "%s", socket_path.c_str());
  if (::sendto(s.fd(), table.data(), table.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to) < 0) {
    return {3, "the gateway at " + socket_path + " does not listen (" + std::strerror(errno) + "): the run has ended?"};
  }
  pollfd p{s.fd(), POLLIN, 0};
  if (::poll(&p, 1, static_cast<int>(timeout_s * 1000)) <= 0) {
    char b[96];
    std::snprintf(b, sizeof b, "no answer from the gateway within %.1f s", timeout_s);
    return {3, b};
  }
  std::array<char, 4096> buf{};
  const ssize_t n = ::recv(s.fd(), buf.data(), buf.size() - 1, 0);
  std::string answer(buf.data(), n > 0 ? static_cast<std::size_t>(n) : 0);
  return {answer.rfind("ok:", 0) == 0 ? 0 : 2, answer};
}

}  // namespace hil::console
