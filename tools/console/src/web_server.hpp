// The console's HTTP and WebSocket server (Boost.Beast on one Asio thread; docs/console.md,
// "Security"). Built so that no client can freeze, exhaust or reach the console from elsewhere:
//
// - Nothing is written under a lock and no write blocks: every page has its own outgoing queue,
//   written asynchronously. A status waiting in it is replaced by the newer one; data batches are
//   dropped for a page whose queue is over its limit (the page is told how many); a page whose
//   write has not progressed for `stuck_write_s` is closed.
// - One request of a page is handled at a time: the next is read once the console has answered
//   (and while the page's queue holds less than `read_pause_bytes`), so a client that sends and
//   never reads fills nothing but its own socket.
// - Limits: WebSocket pages (in all and per peer address), with slots kept for the holders of the
//   write token; connections still in their request or handshake (the oldest is closed for a new
//   one); a request's header within `header_timeout_s`; a ping after half of `idle_timeout_s`
//   without a frame, and the page closed at `idle_timeout_s`.
// - A message is at most `max_message_bytes`, checked against the length a frame announces before
//   any buffer for it exists (Beast's read_message_max); fragmented messages are reassembled
//   within that limit; pings are answered.
// - `Host` (every request) and `Origin` (exactly one, or none from a non-browser client) must be
//   an address this console serves: its bind address and port, and for a loopback or wildcard bind
//   the loopback names; never compared with the request's own Host.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace hil::console {

struct WebLimits {
  std::size_t max_message_bytes = std::size_t{64} * 1024;  // a request is a few hundred bytes
  std::size_t max_pages = 64;                              // WebSocket pages without the token
  std::size_t max_pages_per_peer = 32;                     // of those, from one address
  std::size_t operator_pages = 8;                          // kept for the write token's holders
  std::size_t max_pending = 64;   // connections before their response or WebSocket: the oldest is closed
  double header_timeout_s = 5.0;  // a request's header (and a WebSocket handshake) within
  double idle_timeout_s = 20.0;   // no frame from a page: pinged at half, closed at the end
  double stuck_write_s = 10.0;    // a write to a page that has not completed: the page is closed
  std::size_t queue_bytes = std::size_t{24} * 1024 * 1024;  // data batches dropped beyond (history: ~10 MB)
  std::size_t read_pause_bytes = std::size_t{256} * 1024;   // replies and events queued: the next request waits
};

struct WebFile {
  std::filesystem::path path;
  std::string content_type;
};

class WebServer {
 public:
  using ClientId = std::uint64_t;
  // What a page is sent; `kData` batches and `kEvent`s are also kept for the pages that connect
  // later (the data up to `kept_samples` samples, the events up to `kept_events`), `kReset` clears
  // the kept data.
  enum class Kind : std::uint8_t { kStatus, kData, kReset, kEvent };

  struct Handlers {
    // On the server's thread, for a page that connected: its first message (the hello).
    std::function<std::string(bool holds_token)> hello;
    // A text message from a page (on the server's thread: hand it on, do not block). Answer with
    // reply(id, ...), from any thread: the page's next message is read after that.
    std::function<void(ClientId id, bool holds_token, std::string text)> request;
    // Whether the `token` query of a WebSocket's URL is the write token (false: no token here).
    std::function<bool(const std::string& token)> is_token;
  };

  // Listens on `bind` (one IPv4 or IPv6 address) and `port` (0: any free one), serving `files`
  // (URL path -> file) and the WebSocket at /ws. std::runtime_error if it cannot.
  WebServer(const std::string& bind, int port, std::map<std::string, WebFile> files, Handlers handlers,
            WebLimits limits = {}, std::size_t kept_samples = 60000, std::size_t kept_events = 1000);
  ~WebServer();  // stop()
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  [[nodiscard]] int port() const;
  // The addresses a page can use (host:port, IPv6 in brackets): the bind address's, or for a
  // wildcard bind this machine's interfaces' (loopback first).
  [[nodiscard]] std::vector<std::string> hosts() const;
  [[nodiscard]] bool loopback_only() const;

  // Thread-safe; never block.
  void broadcast(Kind kind, std::string text, std::size_t samples = 0);
  void reply(ClientId id, std::string text);
  // Closes every connection and joins the server's thread (within a second).
  void stop();

  struct Impl;

 private:
  std::shared_ptr<Impl> impl_;
};

// "host:port" as a URL writes it (IPv6 in brackets).
[[nodiscard]] std::string host_port(const std::string& address, int port);

}  // namespace hil::console
