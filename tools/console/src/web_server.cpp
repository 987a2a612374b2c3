#include "web_server.hpp"

#include <ifaddrs.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <deque>
#include <fstream>
#include <iterator>
#include <list>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <utility>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <netinet/in.h>

namespace hil::console {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using Tcp = asio::ip::tcp;
using Clock = std::chrono::steady_clock;
using Text = std::shared_ptr<const std::string>;

std::string host_port(const std::string& address, int port) {
  const bool v6 = address.find(':') != std::string::npos;
  return (v6 ? "[" + address + "]" : address) + ":" + std::to_string(port);
}

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::chrono::milliseconds ms(double s) { return std::chrono::milliseconds(static_cast<long long>(s * 1000.0)); }

// This machine's interface addresses (no link-local IPv6: a URL cannot carry its scope).
std::vector<asio::ip::address> interface_addresses(bool v4, bool v6) {
  std::vector<asio::ip::address> out;
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return out;
  for (const ifaddrs* i = list; i != nullptr; i = i->ifa_next) {
    if (i->ifa_addr == nullptr) continue;
    if (v4 && i->ifa_addr->sa_family == AF_INET) {
      const auto* a =
          reinterpret_cast<const sockaddr_in*>(i->ifa_addr);  // NOLINT(cppcoreguidelines-pro-type-reinterpret-cast)
      out.emplace_back(asio::ip::address_v4(ntohl(a->sin_addr.s_addr)));
    } else if (v6 && i->ifa_addr->sa_family == AF_INET6) {
      const auto* a =
          reinterpret_cast<const sockaddr_in6*>(i->ifa_addr);  // NOLINT(cppcoreguidelines-pro-type-reinterpret-cast)
      asio::ip::address_v6::bytes_type b{};
      std::copy(std::begin(a->sin6_addr.s6_addr), std::end(a->sin6_addr.s6_addr), b.begin());
      const asio::ip::address_v6 v(b);
      if (!v.is_link_local()) out.emplace_back(v);
    }
  }
  freeifaddrs(list);
  std::stable_sort(out.begin(), out.end(),
                   [](const auto& a, const auto& b) { return a.is_loopback() && !b.is_loopback(); });
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// The `token` parameter of a request target's query ("" if none).
std::string query_token(std::string_view target) {
  const auto q = target.find('?');
  if (q == std::string_view::npos) return {};
  std::string_view rest = target.substr(q + 1);
  while (!rest.empty()) {
    const auto amp = rest.find('&');
    const auto part = rest.substr(0, amp);
    if (part.substr(0, 6) == "token=") return std::string(part.substr(6));
    if (amp == std::string_view::npos) break;
    rest = rest.substr(amp + 1);
  }
  return {};
}

}  // namespace

struct WebServer::Impl {
  asio::io_context ioc{1};
  asio::executor_work_guard<asio::io_context::executor_type> work = asio::make_work_guard(ioc);
  Tcp::acceptor acceptor{ioc};
  asio::steady_timer watchdog{ioc};
  asio::steady_timer accept_pause{ioc};
  std::thread thread;
  std::atomic<bool> stopped{false};

  std::map<std::string, WebFile> files;
  Handlers h;
  WebLimits lim;
  std::size_t kept_samples_max = 0, kept_events_max = 0;
  int port = 0;
  bool loopback = true;
  std::vector<std::string> host_list;
  std::set<std::string> allowed_hosts;  // lower case, host:port

  struct Page;
  struct Conn;
  // The server thread's own (no lock).
  std::map<ClientId, std::shared_ptr<Page>> pages;
  std::list<std::weak_ptr<Conn>> waiting;  // connections before their response or WebSocket, oldest first
  std::deque<std::pair<Text, std::size_t>> kept_data;
  std::size_t kept_data_samples = 0;
  std::deque<Text> kept_events;
  ClientId next_id = 1;
  // At most 20 log lines a second: a hostile client must not fill the terminal.
  Clock::time_point log_window{};
  int log_lines = 0;
  std::uint64_t log_suppressed = 0;

  void log(const std::string& line) {
    const auto now = Clock::now();
    if (now - log_window >= std::chrono::seconds(1)) {
      if (log_suppressed > 0) {
        std::fprintf(stderr, "console: (%llu more lines like the ones above not shown)\n",
                     static_cast<unsigned long long>(log_suppressed));
      }
      log_window = now;
      log_lines = 0;
      log_suppressed = 0;
    }
    if (++log_lines > 20) {
      ++log_suppressed;
      return;
    }
    std::fprintf(stderr, "console: %s\n", line.c_str());
  }

  [[nodiscard]] bool host_allowed(const std::string& host) const { return allowed_hosts.count(lower(host)) != 0; }

  // ---- a WebSocket page ----
  struct Out {
    Text text;
    bool status = false;
  };
  struct Page : std::enable_shared_from_this<Page> {
    Impl* s;
    websocket::stream<beast::tcp_stream> ws;
    beast::flat_buffer in;
    ClientId id;
    bool holds_token;
    std::string peer;
    bool open = false, closed = false, reading = false, awaiting_reply = false, writing = false;
    std::deque<Out> queue;
    std::size_t queued_bytes = 0;
    Out* queued_status = nullptr;  // a status not yet being written (replaced by a newer one)
    Clock::time_point write_since{};
    std::uint64_t dropped = 0, dropped_untold = 0;

    Page(Impl* server, beast::tcp_stream&& stream, ClientId i, bool token, std::string from)
        : s(server),
          ws(std::move(stream)),
          in(server->lim.max_message_bytes),
          id(i),
          holds_token(token),
          peer(std::move(from)) {}

    void start(const http::request<http::string_body>& req) {  // (Beast answers it at once)
      beast::get_lowest_layer(ws).expires_never();             // Beast's own timeouts from here on
      websocket::stream_base::timeout t{};
      t.handshake_timeout = ms(s->lim.header_timeout_s);
      t.idle_timeout = ms(s->lim.idle_timeout_s / 2.0);  // a ping then, closed after as long again
      t.keep_alive_pings = true;
      ws.set_option(t);
      ws.read_message_max(s->lim.max_message_bytes);
      ws.auto_fragment(false);
      ws.set_option(websocket::stream_base::decorator(
          [](websocket::response_type& r) { r.set(http::field::server, "hil console"); }));
      ws.async_accept(req, [self = shared_from_this()](beast::error_code ec) { self->on_accept(ec); });
    }

    void on_accept(beast::error_code ec) {
      if (closed) return;
      if (ec) {
        s->log("a WebSocket handshake from " + peer + " failed: " + ec.message());
        close();
        return;
      }
      open = true;
      push(std::make_shared<const std::string>(s->h.hello(holds_token)), false);
      for (const auto& d : s->kept_data) push(d.first, false);
      for (const auto& e : s->kept_events) push(e, false);
      read();
    }

    void read() {
      if (closed || reading || awaiting_reply || queued_bytes > s->lim.read_pause_bytes) return;
      reading = true;
      ws.async_read(in, [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_read(ec); });
    }

    void on_read(beast::error_code ec) {
      reading = false;
      if (closed) return;
      if (ec) {
        if (ec == websocket::error::message_too_big) {
          s->log("closed a page from " + peer + ": a message over " + std::to_string(s->lim.max_message_bytes) +
                 " bytes announced");
        } else if (ec == beast::error::timeout) {
          s->log("closed a page from " + peer + ": nothing from it for " +
                 std::to_string(static_cast<int>(s->lim.idle_timeout_s)) + " s, not even a pong");
        }
        close();
        return;
      }
      if (!ws.got_text()) {
        in.consume(in.size());
        push(std::make_shared<const std::string>(R"js({"type":"error","text":"only text messages (JSON)"})js"), false);
        read();
        return;
      }
      std::string text = beast::buffers_to_string(in.data());
      in.consume(in.size());
      awaiting_reply = true;
      s->h.request(id, holds_token, std::move(text));
    }

    void on_reply(Text text) {
      awaiting_reply = false;
      push(std::move(text), false);
      read();
    }

    // Queues a message; a data batch is dropped if the queue is over its limit.
    void offer(const Text& text, Kind kind) {
      if (!open || closed) return;
      if (kind == Kind::kStatus) {
        if (queued_status != nullptr) {
          queued_bytes = queued_bytes - queued_status->text->size() + text->size();
          queued_status->text = text;
          return;
        }
        push(text, true);
        return;
      }
      if (kind == Kind::kData && queued_bytes + text->size() > s->lim.queue_bytes) {
        ++dropped;
        ++dropped_untold;
        return;
      }
      push(text, false);
    }

    void push(Text text, bool status) {
      if (closed) return;
      queued_bytes += text->size();
      queue.push_back(Out{std::move(text), status});
      if (status) queued_status = &queue.back();  // (a deque keeps references on push_back/pop_front)
      write_next();
    }

    void write_next() {
      if (writing || closed || queue.empty()) return;
      if (dropped_untold > 0 && queued_bytes < s->lim.queue_bytes / 2) {
        const std::string note = R"({"type":"dropped","batches":)" + std::to_string(dropped_untold) + R"(,"total":)" +
                                 std::to_string(dropped) + "}";
        dropped_untold = 0;
        queued_bytes += note.size();
        queue.push_front(Out{std::make_shared<const std::string>(note), false});
      }
      if (&queue.front() == queued_status) queued_status = nullptr;  // being written: no longer replaceable
      writing = true;
      write_since = Clock::now();
      ws.text(true);
      ws.async_write(asio::buffer(*queue.front().text),
                     [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_write(ec); });
    }

    void on_write(beast::error_code ec) {
      writing = false;
      if (closed) return;
      if (ec) {
        close();
        return;
      }
      queued_bytes -= queue.front().text->size();
      queue.pop_front();
      read();
      write_next();
    }

    void close() {
      if (closed) return;
      closed = true;
      beast::error_code ignored;
      auto& sock = beast::get_lowest_layer(ws).socket();
      (void)sock.shutdown(Tcp::socket::shutdown_both, ignored);
      (void)sock.close(ignored);
      queue.clear();
      queued_status = nullptr;
      queued_bytes = 0;
      asio::post(s->ioc, [srv = s, i = id] { srv->pages.erase(i); });
    }
  };

  // ---- a connection before its response or its WebSocket ----
  struct Conn : std::enable_shared_from_this<Conn> {
    Impl* s;
    beast::tcp_stream stream;
    beast::flat_buffer buffer{8192};
    std::optional<http::request_parser<http::string_body>> parser;
    std::string peer;
    std::list<std::weak_ptr<Conn>>::iterator where;
    bool listed = false, done = false;

    Conn(Impl* server, Tcp::socket&& sock, std::string from)
        : s(server), stream(std::move(sock)), peer(std::move(from)) {}

    void start() {
      parser.emplace();
      parser->header_limit(8192);
      parser->body_limit(4096);
      stream.expires_after(ms(s->lim.header_timeout_s));
      http::async_read(stream, buffer, *parser,
                       [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_read(ec); });
    }

    void unlist() {
      if (listed) s->waiting.erase(where);
      listed = false;
    }

    void evict() {
      listed = false;  // (the caller erased it)
      done = true;
      beast::error_code ignored;
      (void)stream.socket().close(ignored);
    }

    void on_read(beast::error_code ec) {
      if (done) return;
      if (ec) {
        if (ec == beast::error::timeout) {
          s->log("closed a connection from " + peer + ": no whole request within " +
                 std::to_string(static_cast<int>(s->lim.header_timeout_s)) + " s");
        }
        finish();
        return;
      }
      auto req = parser->release();
      const auto hosts = req.count(http::field::host);
      const std::string host = hosts == 1 ? std::string(req[http::field::host]) : std::string();
      if (hosts != 1 || !s->host_allowed(host)) {
        s->log("refused a request from " + peer + " for Host \"" + host.substr(0, 100) +
               "\" (not an address this console serves: a DNS rebinding, or a wrong URL)");
        respond(req.version(), http::status::misdirected_request, "not an address this console serves\n");
        return;
      }
      const std::string target(req.target());
      const std::string path = target.substr(0, target.find('?'));
      if (websocket::is_upgrade(req) && path == "/ws") {
        upgrade(req);
        return;
      }
      if (req.method() != http::verb::get && req.method() != http::verb::head) {
        respond(req.version(), http::status::method_not_allowed, "only GET\n");
        return;
      }
      serve(req, path);
    }

    void upgrade(const http::request<http::string_body>& req) {
      const auto origins = req.count(http::field::origin);
      const std::string origin = origins == 1 ? std::string(req[http::field::origin]) : std::string();
      if (origins > 1 || (origins == 1 && (origin.rfind("http://", 0) != 0 || !s->host_allowed(origin.substr(7))))) {
        s->log("refused a WebSocket from " + peer + " with origin \"" + origin.substr(0, 100) + "\"" +
               (origins > 1 ? " (" + std::to_string(origins) + " Origin headers)" : " (not this console)"));
        respond(req.version(), http::status::forbidden, "a WebSocket from another origin\n");
        return;
      }
      const std::string token = query_token(req.target());
      const bool holds_token = !token.empty() && s->h.is_token(token);
      std::size_t all = 0, from_peer = 0, operators = 0;
      for (const auto& [id, p] : s->pages) {
        if (p->closed) continue;
        if (p->holds_token) {
          ++operators;
        } else {
          ++all;
          from_peer += p->peer == peer ? 1U : 0U;
        }
      }
      std::string full;
      if (holds_token && operators >= s->lim.operator_pages) {
        full = std::to_string(operators) + " pages with the write token";
      } else if (!holds_token && all >= s->lim.max_pages) {
        full = std::to_string(all) + " pages";
      } else if (!holds_token && from_peer >= s->lim.max_pages_per_peer) {
        full = std::to_string(from_peer) + " pages from " + peer;
      }
      if (!full.empty()) {
        s->log("refused a WebSocket from " + peer + ": the console serves " + full + " already");
        respond(req.version(), http::status::service_unavailable, "the console serves " + full + " already\n");
        return;
      }
      unlist();
      done = true;
      stream.expires_never();
      const ClientId id = s->next_id++;
      auto page = std::make_shared<Page>(s, std::move(stream), id, holds_token, peer);
      s->pages.emplace(id, page);
      page->start(req);
    }

    void serve(const http::request<http::string_body>& req, const std::string& path) {
      const auto it = s->files.find(path);
      if (it == s->files.end()) {
        respond(req.version(), http::status::not_found, "no such page\n");
        return;
      }
      std::ifstream f(it->second.path, std::ios::binary);
      if (!f) {
        respond(req.version(), http::status::internal_server_error,
                "the console's file " + it->second.path.filename().string() + " is missing\n");
        return;
      }
      std::ostringstream ss;
      ss << f.rdbuf();
      send(req.version(), http::status::ok, it->second.content_type, ss.str(), req.method() == http::verb::head);
    }

    void respond(unsigned version, http::status status, const std::string& text) {
      send(version, status, "text/plain; charset=utf-8", text, false);
    }

    void send(unsigned version, http::status status, const std::string& type, std::string body, bool head) {
      auto res = std::make_shared<http::response<http::string_body>>(status, version);
      res->set(http::field::server, "hil console");
      res->set(http::field::content_type, type);
      res->set(http::field::cache_control, "no-store");
      res->set("X-Content-Type-Options", "nosniff");
      res->set("X-Frame-Options", "DENY");
      res->set("Referrer-Policy", "no-referrer");
      res->set("Content-Security-Policy",
               "default-src 'self'; connect-src 'self'; img-src 'self' data: blob:; style-src 'self' "
               "'unsafe-inline'; frame-ancestors 'none'");
      res->keep_alive(false);
      const auto size = body.size();
      if (!head) res->body() = std::move(body);
      res->prepare_payload();
      if (head) res->content_length(size);
      stream.expires_after(ms(s->lim.stuck_write_s));
      if (head) {
        auto sr = std::make_shared<http::response_serializer<http::string_body>>(*res);
        sr->split(true);
        http::async_write_header(
            stream, *sr, [self = shared_from_this(), res, sr](beast::error_code, std::size_t) { self->finish(); });
        return;
      }
      http::async_write(stream, *res,
                        [self = shared_from_this(), res](beast::error_code, std::size_t) { self->finish(); });
    }

    void finish() {
      unlist();
      if (done) return;
      done = true;
      beast::error_code ignored;
      (void)stream.socket().shutdown(Tcp::socket::shutdown_send, ignored);
      (void)stream.socket().close(ignored);
    }
  };

  // ---- accepting ----
  void accept() {
    acceptor.async_accept([this](beast::error_code ec, Tcp::socket sock) {
      if (stopped) return;
      if (ec) {  // e.g. out of file descriptors: try again shortly, do not spin
        log("accept failed: " + ec.message());
        accept_pause.expires_after(std::chrono::milliseconds(100));
        accept_pause.async_wait([this](beast::error_code e) {
          if (!e && !stopped) accept();
        });
        return;
      }
      beast::error_code pe;
      const auto ep = sock.remote_endpoint(pe);
      const std::string peer = pe ? std::string("?") : ep.address().to_string();
      if (waiting.size() >= lim.max_pending) {  // the oldest waiting connection makes room
        if (auto old = waiting.front().lock()) {
          log("closed the oldest waiting connection (from " + old->peer + "): " + std::to_string(lim.max_pending) +
              " connections without a whole request");
          old->evict();
        }
        waiting.pop_front();
      }
      auto c = std::make_shared<Conn>(this, std::move(sock), peer);
      waiting.push_back(c);
      c->where = std::prev(waiting.end());
      c->listed = true;
      c->start();
      accept();
    });
  }

  void watch() {
    watchdog.expires_after(std::chrono::milliseconds(500));
    watchdog.async_wait([this](beast::error_code ec) {
      if (ec || stopped) return;
      const auto now = Clock::now();
      std::vector<std::shared_ptr<Page>> stuck;
      for (const auto& [id, p] : pages) {
        if (p->writing && !p->closed && now - p->write_since > ms(lim.stuck_write_s)) stuck.push_back(p);
      }
      for (const auto& p : stuck) {
        log("closed a page from " + p->peer + ": it read nothing for " +
            std::to_string(static_cast<int>(lim.stuck_write_s)) + " s (" + std::to_string(p->queue.size()) +
            " messages waiting, " + std::to_string(p->dropped) + " data batches dropped)");
        p->close();
      }
      watch();
    });
  }

  void deliver(Kind kind, const Text& text, std::size_t samples) {
    if (kind == Kind::kData) {
      kept_data.emplace_back(text, samples);
      kept_data_samples += samples;
      while (kept_data.size() > 1 && kept_data_samples > kept_samples_max) {
        kept_data_samples -= kept_data.front().second;
        kept_data.pop_front();
      }
    } else if (kind == Kind::kReset) {
      kept_data.clear();
      kept_data_samples = 0;
    } else if (kind == Kind::kEvent) {
      kept_events.push_back(text);
      while (kept_events.size() > kept_events_max) kept_events.pop_front();
    }
    for (const auto& [id, p] : pages) p->offer(text, kind);
  }
};

WebServer::WebServer(const std::string& bind, int port, std::map<std::string, WebFile> files, Handlers handlers,
                     WebLimits limits, std::size_t kept_samples, std::size_t kept_events)
    : impl_(std::make_shared<Impl>()) {
  auto& s = *impl_;
  s.files = std::move(files);
  s.h = std::move(handlers);
  s.lim = limits;
  s.kept_samples_max = kept_samples;
  s.kept_events_max = kept_events;
  beast::error_code ec;
  const auto address = asio::ip::make_address(bind, ec);
  if (ec) {
    throw std::runtime_error("--bind \"" + bind +
                             "\": not an IPv4 or IPv6 address (one address: 127.0.0.1, ::1, 0.0.0.0, ...)");
  }
  const Tcp::endpoint ep(address, static_cast<unsigned short>(port));
  try {
    s.acceptor.open(ep.protocol());
    s.acceptor.set_option(asio::socket_base::reuse_address(true));
    s.acceptor.bind(ep);
    s.acceptor.listen(asio::socket_base::max_listen_connections);
  } catch (const boost::system::system_error& e) {
    throw std::runtime_error("cannot serve on " + host_port(address.to_string(), port) + ": " + e.code().message());
  }
  s.port = s.acceptor.local_endpoint().port();
  std::vector<asio::ip::address> served;
  if (address.is_unspecified()) {
    served = interface_addresses(true, address.is_v6());
  } else {
    served = {address};
  }
  s.loopback = address.is_loopback();  // (a wildcard is not: an interface can come up later)
  for (const auto& a : served) {
    s.host_list.push_back(host_port(a.to_string(), s.port));
    s.allowed_hosts.insert(lower(host_port(a.to_string(), s.port)));
    if (a.is_loopback()) {
      for (const char* n : {"localhost", "127.0.0.1", "::1"}) s.allowed_hosts.insert(host_port(n, s.port));
    }
  }
  if (!s.loopback) {  // the machine's name, as a colleague's browser may use it
    std::array<char, 256> name{};
    if (gethostname(name.data(), name.size() - 1) == 0 && name[0] != '\0') {
      s.allowed_hosts.insert(lower(host_port(name.data(), s.port)));
    }
  }
  if (s.port == 80) {
    for (const auto& h : std::set<std::string>(s.allowed_hosts)) s.allowed_hosts.insert(h.substr(0, h.rfind(':')));
  }
  s.accept();
  s.watch();
  s.thread = std::thread([&s] {
    while (!s.stopped) {
      try {
        s.ioc.run();
        break;
      } catch (const std::exception& e) {  // one page's trouble does not end the server
        std::fprintf(stderr, "console: server: %s\n", e.what());
      }
    }
  });
}

WebServer::~WebServer() { stop(); }

int WebServer::port() const { return impl_->port; }
std::vector<std::string> WebServer::hosts() const { return impl_->host_list; }
bool WebServer::loopback_only() const { return impl_->loopback; }

void WebServer::broadcast(Kind kind, std::string text, std::size_t samples) {
  auto t = std::make_shared<const std::string>(std::move(text));
  Impl* s = impl_.get();
  asio::post(s->ioc, [s, kind, t, samples] { s->deliver(kind, t, samples); });
}

void WebServer::reply(ClientId id, std::string text) {
  auto t = std::make_shared<const std::string>(std::move(text));
  Impl* s = impl_.get();
  asio::post(s->ioc, [s, id, t] {
    const auto it = s->pages.find(id);
    if (it != s->pages.end()) it->second->on_reply(t);
  });
}

void WebServer::stop() {
  auto& s = *impl_;
  if (s.stopped.exchange(true)) return;
  asio::post(s.ioc, [&s] {
    beast::error_code ignored;
    (void)s.acceptor.close(ignored);
    s.watchdog.cancel();
    s.accept_pause.cancel();
    for (const auto& w : s.waiting) {
      if (auto c = w.lock()) c->evict();
    }
    s.waiting.clear();
    std::vector<std::shared_ptr<Impl::Page>> all;
    for (const auto& [id, p] : s.pages) all.push_back(p);
    for (const auto& p : all) p->close();
    s.work.reset();
    s.ioc.stop();
  });
  if (s.thread.joinable()) s.thread.join();
}

}  // namespace hil::console
