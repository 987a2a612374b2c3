#include "hil/runtime/control_socket.hpp"

#include <poll.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "hil/runtime/toml_reader.hpp"

namespace hil::runtime {
namespace {

constexpr std::size_t kMaxDatagram = 8192;

bool make_address(const std::string& path, sockaddr_un& a) {
  a = sockaddr_un{};
  a.sun_family = AF_UNIX;
  if (path.size() >= sizeof a.sun_path) return false;
  std::memcpy(a.sun_path, path.c_str(), path.size() + 1);
  return true;
}

}  // namespace

ControlSocket::ControlSocket(std::string path) : path_(std::move(path)) {
  sockaddr_un a{};
  if (!make_address(path_, a)) throw ConfigError("control socket " + path_ + ": longer than a socket path may be");
  fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw std::runtime_error(std::string("control socket: ") + std::strerror(errno));
  ::unlink(path_.c_str());
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    const int e = errno;
    ::close(fd_);
    throw std::runtime_error("control socket " + path_ + ": " + std::strerror(e));
  }
}

ControlSocket::~ControlSocket() {
  ::close(fd_);
  ::unlink(path_.c_str());
}

std::optional<ControlSocket::Request> ControlSocket::receive(int timeout_ms) {
  pollfd p{fd_, POLLIN, 0};
  if (::poll(&p, 1, timeout_ms) <= 0) return std::nullopt;
  std::array<char, kMaxDatagram> buf{};
  Request r;
  r.from_len = sizeof r.from;
  const ssize_t n =
      ::recvfrom(fd_, buf.data(), buf.size(), MSG_DONTWAIT, reinterpret_cast<sockaddr*>(&r.from), &r.from_len);
  if (n < 0) return std::nullopt;
  r.text.assign(buf.data(), static_cast<std::size_t>(n));
  return r;
}

void ControlSocket::answer(const Request& r, std::string_view text) noexcept {
  if (r.from_len <= sizeof(sa_family_t)) return;
  (void)::sendto(fd_, text.data(), text.size(), MSG_DONTWAIT, reinterpret_cast<const sockaddr*>(&r.from), r.from_len);
}

ControlAnswer control_request(const std::string& socket_path, std::string_view request, double timeout_s,
                              const std::string& who) {
  static std::atomic<unsigned> serial{0};
  sockaddr_un to{};
  if (!make_address(socket_path, to)) return {1, socket_path + ": longer than a socket path may be"};
  const std::string reply = "/tmp/hil-control-" + std::to_string(::getpid()) + "-" + std::to_string(serial++) + ".sock";
  std::optional<ControlSocket> s;
  try {
    s.emplace(reply);
  } catch (const std::exception& e) {
    return {1, std::string("cannot open a reply socket: ") + e.what()};
  }
  if (::sendto(s->fd(), request.data(), request.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to) < 0) {
    return {3, who + " at " + socket_path + " does not listen (" + std::strerror(errno) + "): the run has ended?"};
  }
  const auto a = s->receive(static_cast<int>(timeout_s * 1000));
  if (!a) {
    char b[160];
    std::snprintf(b, sizeof b, "no answer from %s within %.1f s", who.c_str(), timeout_s);
    return {3, b};
  }
  return {a->text.rfind("ok:", 0) == 0 ? 0 : 2, a->text};
}

}  // namespace hil::runtime
