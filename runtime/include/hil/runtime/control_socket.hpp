// Control requests on a Unix datagram socket: the one way the bench's tools talk to a running
// daemon (live faults: `hil fault` -> `hil run` -> the fault gateway or plantd). A request is one
// datagram of text, its answer one datagram back to the sender's own bound socket. Not real-time:
// the daemons read it outside their real-time loop (a thread of their own, or between frames).
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include <sys/socket.h>
#include <sys/un.h>

namespace hil::runtime {

// The serving end: bound at `path` (removed first and at destruction). Throws ConfigError for a
// path too long for a socket, std::runtime_error when it cannot bind.
class ControlSocket {
 public:
  explicit ControlSocket(std::string path);
  ~ControlSocket();
  ControlSocket(const ControlSocket&) = delete;
  ControlSocket& operator=(const ControlSocket&) = delete;

  struct Request {
    std::string text;
    sockaddr_un from{};
    socklen_t from_len = 0;
  };
  [[nodiscard]] int fd() const noexcept { return fd_; }
  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  // The next request, waiting up to `timeout_ms` (0: only one already there); nullopt: none.
  [[nodiscard]] std::optional<Request> receive(int timeout_ms);
  // Answers `r` (nothing if the sender has no address to answer to).
  void answer(const Request& r, std::string_view text) noexcept;

 private:
  std::string path_;
  int fd_ = -1;
};

struct ControlAnswer {
  int code = 0;      // 0 taken ("ok: ..."), 2 refused (the answer is the reason), 3 nobody answered, 1 local error
  std::string text;  // the answer, or what went wrong
};
// Sends `request` to the socket at `socket_path` and waits up to `timeout_s` for the answer.
// `who` names the other end in the messages ("the fault gateway").
[[nodiscard]] ControlAnswer control_request(const std::string& socket_path, std::string_view request, double timeout_s,
                                            const std::string& who);

}  // namespace hil::runtime
