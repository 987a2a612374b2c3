#include "hil/bridge/udp_can_bus.hpp"

#include <ifaddrs.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string_view>

#include <arpa/inet.h>
#include <net/if.h>
#include <sys/socket.h>

#define MSGPACK_NO_BOOST
#include <msgpack.hpp>

#include "socket_support.hpp"

namespace hil::bridge {
namespace {

constexpr int kMaxSkippedPerReceive = 64;
constexpr std::size_t kMaxChannel = 63;
constexpr std::size_t kReceiveBuffer = 2048;  // larger datagrams are malformed (MSG_TRUNC)
constexpr int kMaxNesting = 8;

// ---- encoder: msgpack-c's packer into a fixed buffer -------------------------------------------

struct FixedWriter {
  UdpDatagram* out = nullptr;
  bool overflow = false;
  void write(const char* p, std::size_t n) {
    if (out->size + n > out->bytes.size()) {
      overflow = true;
      return;
    }
    std::memcpy(out->bytes.data() + out->size, p, n);
    out->size += n;
  }
};

// A float64 (0xcb + 8 bytes big endian), as python-can writes a timestamp. Not packer::pack_double:
// that writes a whole-numbered double as an integer, and its range test casts 2^64 to uint64_t
// (undefined; found by test/fuzz/fuzz_udp_datagram).
void pack_float64(FixedWriter& w, double d) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &d, sizeof bits);
  std::array<char, 9> buf{};
  buf[0] = static_cast<char>(0xcbU);
  for (std::size_t i = 0; i < 8; ++i) buf[1 + i] = static_cast<char>((bits >> (56U - 8U * i)) & 0xFFU);
  w.write(buf.data(), buf.size());
}

void pack_key(msgpack::packer<FixedWriter>& pk, std::string_view key) {
  pk.pack_str(static_cast<std::uint32_t>(key.size()));
  pk.pack_str_body(key.data(), static_cast<std::uint32_t>(key.size()));
}

// ---- decoder: the subset of msgpack a python-can map uses, in place ---------------------------

enum class Kind : std::uint8_t { kNil, kBool, kUint, kInt, kFloat, kStr, kBin, kExt, kArray, kMap };

struct Item {
  Kind kind = Kind::kNil;
  bool b = false;
  std::uint64_t u = 0;  // kUint; kArray/kMap: the element / pair count
  std::int64_t i = 0;
  double f = 0.0;
  const std::uint8_t* ptr = nullptr;  // kStr, kBin, kExt
  std::uint32_t len = 0;
};

class Reader {
 public:
  Reader(const std::uint8_t* p, std::size_t n) : p_(p), end_(p + n) {}
  std::size_t remaining() const { return static_cast<std::size_t>(end_ - p_); }

  bool item(Item& it) {
    if (remaining() < 1) return false;
    const std::uint8_t c = *p_++;
    if (c <= 0x7f) return set_uint(it, c);
    if (c >= 0xe0) return set_int(it, static_cast<std::int8_t>(c));
    if ((c & 0xf0) == 0x80) return set_count(it, Kind::kMap, c & 0x0fU);
    if ((c & 0xf0) == 0x90) return set_count(it, Kind::kArray, c & 0x0fU);
    if ((c & 0xe0) == 0xa0) return body(it, Kind::kStr, c & 0x1fU);
    std::uint64_t v = 0;
    switch (c) {
      case 0xc0:
        it.kind = Kind::kNil;
        return true;
      case 0xc2:
      case 0xc3:
        it.kind = Kind::kBool;
        it.b = c == 0xc3;
        return true;
      case 0xc4:
      case 0xc5:
      case 0xc6:
        return be(1U << (c - 0xc4), v) && body(it, Kind::kBin, v);
      case 0xc7:
      case 0xc8:
      case 0xc9:
        return be(1U << (c - 0xc7), v) && skip(1) && body(it, Kind::kExt, v);
      case 0xca: {
        if (!be(4, v)) return false;
        float f = 0.0F;
        const auto bits = static_cast<std::uint32_t>(v);
        std::memcpy(&f, &bits, sizeof f);
        it.kind = Kind::kFloat;
        it.f = f;
        return true;
      }
      case 0xcb: {
        if (!be(8, v)) return false;
        it.kind = Kind::kFloat;
        std::memcpy(&it.f, &v, sizeof it.f);
        return true;
      }
      case 0xcc:
      case 0xcd:
      case 0xce:
      case 0xcf:
        return be(1U << (c - 0xcc), v) && set_uint(it, v);
      case 0xd0:
        return be(1, v) && set_int(it, static_cast<std::int8_t>(v));
      case 0xd1:
        return be(2, v) && set_int(it, static_cast<std::int16_t>(v));
      case 0xd2:
        return be(4, v) && set_int(it, static_cast<std::int32_t>(v));
      case 0xd3:
        return be(8, v) && set_int(it, static_cast<std::int64_t>(v));
      case 0xd4:
      case 0xd5:
      case 0xd6:
      case 0xd7:
      case 0xd8:
        return skip(1) && body(it, Kind::kExt, 1U << (c - 0xd4));
      case 0xd9:
      case 0xda:
      case 0xdb:
        return be(1U << (c - 0xd9), v) && body(it, Kind::kStr, v);
      case 0xdc:
      case 0xdd:
        return be(2U << (c - 0xdc), v) && set_count(it, Kind::kArray, v);
      case 0xde:
      case 0xdf:
        return be(2U << (c - 0xde), v) && set_count(it, Kind::kMap, v);
      default:
        return false;  // 0xc1 is never used
    }
  }

  // Skips the contents of an array or map item (its header already read).
  bool skip_contents(const Item& it, int depth) {
    if (depth > kMaxNesting) return false;
    const std::uint64_t n = it.kind == Kind::kMap ? 2 * it.u : it.kind == Kind::kArray ? it.u : 0;
    for (std::uint64_t k = 0; k < n; ++k) {
      Item e;
      if (!item(e)) return false;
      if ((e.kind == Kind::kArray || e.kind == Kind::kMap) && !skip_contents(e, depth + 1)) return false;
    }
    return true;
  }

 private:
  bool be(unsigned n, std::uint64_t& v) {
    if (remaining() < n) return false;
    v = 0;
    for (unsigned k = 0; k < n; ++k) v = (v << 8U) | *p_++;
    return true;
  }
  bool skip(std::size_t n) {
    if (remaining() < n) return false;
    p_ += n;
    return true;
  }
  bool body(Item& it, Kind kind, std::uint64_t n) {
    if (remaining() < n) return false;
    it.kind = kind;
    it.ptr = p_;
    it.len = static_cast<std::uint32_t>(n);
    p_ += n;
    return true;
  }
  static bool set_uint(Item& it, std::uint64_t v) {
    it.kind = Kind::kUint;
    it.u = v;
    return true;
  }
  static bool set_int(Item& it, std::int64_t v) {
    if (v >= 0) return set_uint(it, static_cast<std::uint64_t>(v));
    it.kind = Kind::kInt;
    it.i = v;
    return true;
  }
  bool set_count(Item& it, Kind kind, std::uint64_t n) {
    if (n > remaining()) return false;  // every element takes at least one byte
    it.kind = kind;
    it.u = n;
    return true;
  }

  const std::uint8_t* p_;
  const std::uint8_t* end_;
};

bool key_is(const Item& key, std::string_view name) {
  return key.len == name.size() && std::memcmp(key.ptr, name.data(), name.size()) == 0;
}

std::string who(const std::string& bus) { return "UDP CAN bus " + bus; }

[[noreturn]] void fail(const std::string& bus, const std::string& what, int err) { detail::fail(who(bus), what, err); }

void set_option(int fd, int level, int option, const void* value, socklen_t size, const std::string& bus,
                const char* name) {
  detail::set_option(fd, level, option, value, size, who(bus), name);
}

constexpr const char* kRouteHint =
    "a host with no network needs a multicast route: ip link set lo multicast on; ip route add 224.0.0.0/4 dev lo "
    "(or run in a private namespace: this repository's test/netns_run.sh COMMAND)";

int parse_int(const std::string& text, const std::string& what, long lo, long hi) {
  std::size_t used = 0;
  long v = 0;
  try {
    v = std::stol(text, &used, 10);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || text.empty() || v < lo || v > hi) {
    throw std::invalid_argument(what + " \"" + text + "\" is not an integer in [" + std::to_string(lo) + ", " +
                                std::to_string(hi) + "]");
  }
  return static_cast<int>(v);
}

// A socket address of the bus's family: port and, for IPv4 / IPv6, the address given.
socklen_t socket_address(bool v6, std::uint16_t port, in_addr addr4, const in6_addr& addr6, std::uint32_t scope_id,
                         sockaddr_storage& out) noexcept {
  out = {};
  if (v6) {
    auto* a = reinterpret_cast<sockaddr_in6*>(&out);
    a->sin6_family = AF_INET6;
    a->sin6_port = htons(port);
    a->sin6_addr = addr6;
    a->sin6_scope_id = scope_id;
    return sizeof *a;
  }
  auto* a = reinterpret_cast<sockaddr_in*>(&out);
  a->sin_family = AF_INET;
  a->sin_port = htons(port);
  a->sin_addr = addr4;
  return sizeof *a;
}

}  // namespace

// ---- specification --------------------------------------------------------------------------------

bool is_udp_bus_spec(const std::string& spec) noexcept {
  return spec == "udp" || spec.rfind("udp://", 0) == 0 || spec.rfind("udp:", 0) == 0;
}

UdpMulticastOptions parse_udp_bus_spec(const std::string& spec) {
  UdpMulticastOptions o;
  const std::string usage = "bus \"" + spec + "\": expected udp or udp://GROUP[:PORT][?ttl=N&if=NAME]";
  if (spec == "udp") return o;
  if (spec.rfind("udp://", 0) != 0) throw std::invalid_argument(usage);
  std::string rest = spec.substr(6);
  std::string query;
  if (const auto q = rest.find('?'); q != std::string::npos) {
    query = rest.substr(q + 1);
    rest = rest.substr(0, q);
  }
  std::string host = rest, port;
  if (!rest.empty() && rest.front() == '[') {
    const auto close = rest.find(']');
    if (close == std::string::npos) throw std::invalid_argument(usage + " (an IPv6 group goes in brackets)");
    host = rest.substr(1, close - 1);
    const std::string after = rest.substr(close + 1);
    if (!after.empty()) {
      if (after.front() != ':') throw std::invalid_argument(usage);
      port = after.substr(1);
    }
  } else if (const auto colon = rest.find(':'); colon != std::string::npos) {
    host = rest.substr(0, colon);
    port = rest.substr(colon + 1);
  }
  if (host.empty()) throw std::invalid_argument(usage + " (no group)");
  o.group = host;
  if (!port.empty()) o.port = static_cast<std::uint16_t>(parse_int(port, "port", 1, 65535));
  std::size_t pos = 0;
  while (pos < query.size()) {
    auto amp = query.find('&', pos);
    if (amp == std::string::npos) amp = query.size();
    const std::string kv = query.substr(pos, amp - pos);
    pos = amp + 1;
    const auto eq = kv.find('=');
    const std::string key = kv.substr(0, eq), value = eq == std::string::npos ? "" : kv.substr(eq + 1);
    if (key == "ttl") {
      o.hop_limit = parse_int(value, "ttl", 0, 255);
    } else if (key == "if") {
      if (value.empty()) throw std::invalid_argument("bus \"" + spec + "\": if= needs an interface name");
      o.interface_name = value;
    } else {
      throw std::invalid_argument("bus \"" + spec + "\": unknown option \"" + key + "\" (ttl, if)");
    }
  }
  return o;
}

// ---- codec ------------------------------------------------------------------------------------------

void encode_udp_frame(const CanFrame& frame, double timestamp_s, const char* channel, UdpDatagram& out) noexcept {
  out.size = 0;
  FixedWriter w{&out};
  msgpack::packer<FixedWriter> pk(w);
  const std::uint8_t dlc = frame.dlc <= 8 ? frame.dlc : 8;
  pk.pack_map(11);
  pack_key(pk, "timestamp");
  pack_float64(w, timestamp_s);
  pack_key(pk, "arbitration_id");
  pk.pack_uint32(frame.id);
  pack_key(pk, "is_extended_id");
  pk.pack_false();
  pack_key(pk, "is_remote_frame");
  pk.pack_false();
  pack_key(pk, "is_error_frame");
  pk.pack_false();
  pack_key(pk, "channel");
  if (channel == nullptr) {
    pk.pack_nil();
  } else {
    const std::size_t n = ::strnlen(channel, kMaxChannel);
    pk.pack_str(static_cast<std::uint32_t>(n));
    pk.pack_str_body(channel, static_cast<std::uint32_t>(n));
  }
  pack_key(pk, "dlc");
  pk.pack_uint8(dlc);
  pack_key(pk, "data");
  pk.pack_bin(dlc);
  pk.pack_bin_body(reinterpret_cast<const char*>(frame.data), dlc);
  pack_key(pk, "is_fd");
  pk.pack_false();
  pack_key(pk, "bitrate_switch");
  pk.pack_false();
  pack_key(pk, "error_state_indicator");
  pk.pack_false();
  if (w.overflow) out.size = 0;  // cannot happen: kUdpMaxDatagram covers the longest channel
}

UdpDecode decode_udp_frame(const std::uint8_t* data, std::size_t size, CanFrame& frame, double* timestamp_s) noexcept {
  Reader r(data, size);
  Item top;
  if (!r.item(top) || top.kind != Kind::kMap) return UdpDecode::kMalformed;
  bool extended = false, remote = false, error = false, fd = false;
  bool have_id = false, have_dlc = false, have_data = false;
  std::uint64_t id = 0, dlc = 0;
  const std::uint8_t* payload = nullptr;
  std::uint32_t payload_len = 0;
  double stamp = 0.0;
  for (std::uint64_t k = 0; k < top.u; ++k) {
    Item key, value;
    if (!r.item(key) || key.kind != Kind::kStr || !r.item(value)) return UdpDecode::kMalformed;
    const auto flag = [&](bool& f) {
      if (value.kind != Kind::kBool) return false;
      f = value.b;
      return true;
    };
    bool ok = true;
    if (key_is(key, "arbitration_id")) {
      ok = value.kind == Kind::kUint;
      id = value.u;
      have_id = true;
    } else if (key_is(key, "dlc")) {
      ok = value.kind == Kind::kUint;
      dlc = value.u;
      have_dlc = true;
    } else if (key_is(key, "data")) {
      ok = value.kind == Kind::kBin || value.kind == Kind::kStr;  // str: msgpack without bin type
      payload = value.ptr;
      payload_len = value.len;
      have_data = true;
    } else if (key_is(key, "timestamp")) {
      ok = value.kind == Kind::kFloat || value.kind == Kind::kUint || value.kind == Kind::kInt;
      stamp = value.kind == Kind::kFloat  ? value.f
              : value.kind == Kind::kUint ? static_cast<double>(value.u)
                                          : static_cast<double>(value.i);
    } else if (key_is(key, "is_extended_id")) {
      ok = flag(extended);
    } else if (key_is(key, "is_remote_frame")) {
      ok = flag(remote);
    } else if (key_is(key, "is_error_frame")) {
      ok = flag(error);
    } else if (key_is(key, "is_fd")) {
      ok = flag(fd);
    } else if (value.kind == Kind::kArray || value.kind == Kind::kMap) {
      ok = r.skip_contents(value, 1);  // channel, bitrate_switch, error_state_indicator, others
    }
    if (!ok) return UdpDecode::kMalformed;
  }
  if (r.remaining() != 0 || !have_id || !have_dlc || !have_data) return UdpDecode::kMalformed;
  if (timestamp_s != nullptr) *timestamp_s = stamp;
  if (error) return UdpDecode::kErrorFrame;
  if (fd || extended || remote) return UdpDecode::kIgnored;
  if (id > kMaxStandardId || dlc > 8 || payload_len != dlc) return UdpDecode::kMalformed;
  frame.id = static_cast<std::uint32_t>(id);
  frame.dlc = static_cast<std::uint8_t>(dlc);
  std::memset(frame.data, 0, sizeof frame.data);
  if (dlc > 0) std::memcpy(frame.data, payload, dlc);
  return UdpDecode::kFrame;
}

// ---- the bus ---------------------------------------------------------------------------------------

UdpMulticastBus::UdpMulticastBus(const UdpMulticastOptions& options) {
  const bool v6 = options.group.find(':') != std::string::npos;
  name_ = std::string("udp://") + (v6 ? "[" + options.group + "]" : options.group) + ":" + std::to_string(options.port);
  if (options.hop_limit < 0 || options.hop_limit > 255) {
    throw std::invalid_argument("UDP CAN bus " + name_ + ": hop limit " + std::to_string(options.hop_limit) +
                                " is outside [0, 255]");
  }
  family_ = v6 ? AF_INET6 : AF_INET;
  in_addr group4{};
  in6_addr group6{};
  if (v6 ? ::inet_pton(AF_INET6, options.group.c_str(), &group6) != 1
         : ::inet_pton(AF_INET, options.group.c_str(), &group4) != 1) {
    throw std::invalid_argument("UDP CAN bus " + name_ + ": \"" + options.group + "\" is not an IP address");
  }
  if (v6 ? !IN6_IS_ADDR_MULTICAST(&group6) : !IN_MULTICAST(ntohl(group4.s_addr))) {
    throw std::invalid_argument("UDP CAN bus " + name_ + ": " + options.group +
                                " is not a multicast group (IPv4 224.0.0.0/4, IPv6 ff00::/8)");
  }
  unsigned ifindex = 0;
  if (!options.interface_name.empty()) {
    ifindex = ::if_nametoindex(options.interface_name.c_str());
    if (ifindex == 0) fail(name_, "no network interface \"" + options.interface_name + "\"", errno);
  }
  channel_ = name_;

  try {
    // Receive socket: every process on the host binds the same port (SO_REUSEADDR).
    rx_fd_ = ::socket(family_, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (rx_fd_ < 0) fail(name_, "socket() failed", errno);
    const int on = 1;
    set_option(rx_fd_, SOL_SOCKET, SO_REUSEADDR, &on, sizeof on, name_, "SO_REUSEADDR");
    set_option(rx_fd_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on, name_, "SO_TIMESTAMPNS");
    set_option(rx_fd_, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on, name_, "SO_RXQ_OVFL");
    if (options.receive_buffer_bytes > 0) {
      set_option(rx_fd_, SOL_SOCKET, SO_RCVBUF, &options.receive_buffer_bytes, sizeof options.receive_buffer_bytes,
                 name_, "SO_RCVBUF");
    }
    // Bound to the group itself (IPv4): datagrams to other groups on the same port do not arrive.
    sockaddr_storage bind_addr{};
    const socklen_t bind_len = socket_address(v6, options.port, group4, in6addr_any, 0, bind_addr);
    if (::bind(rx_fd_, reinterpret_cast<const sockaddr*>(&bind_addr), bind_len) != 0) {
      fail(name_, "bind() to port " + std::to_string(options.port) + " failed", errno);
    }
    if (v6) {
      ipv6_mreq mreq{};
      mreq.ipv6mr_multiaddr = group6;
      mreq.ipv6mr_interface = ifindex;
      if (::setsockopt(rx_fd_, IPPROTO_IPV6, IPV6_JOIN_GROUP, &mreq, sizeof mreq) != 0) {
        const int err = errno;
        fail(name_, std::string("cannot join the group (no IPv6 multicast route?); ") + kRouteHint, err);
      }
    } else {
      ip_mreqn mreq{};
      mreq.imr_multiaddr = group4;
      mreq.imr_address.s_addr = htonl(INADDR_ANY);
      mreq.imr_ifindex = static_cast<int>(ifindex);
      if (::setsockopt(rx_fd_, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq, sizeof mreq) != 0) {
        const int err = errno;
        fail(name_, std::string("cannot join the group (no multicast route?); ") + kRouteHint, err);
      }
    }

    // Send socket: its own ephemeral port, which tells this bus's datagrams from the others'.
    tx_fd_ = ::socket(family_, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (tx_fd_ < 0) fail(name_, "socket() failed", errno);
    const int hops = options.hop_limit;
    if (v6) {
      set_option(tx_fd_, IPPROTO_IPV6, IPV6_MULTICAST_HOPS, &hops, sizeof hops, name_, "IPV6_MULTICAST_HOPS");
      const unsigned loop = 1;
      set_option(tx_fd_, IPPROTO_IPV6, IPV6_MULTICAST_LOOP, &loop, sizeof loop, name_, "IPV6_MULTICAST_LOOP");
      if (ifindex != 0) {
        set_option(tx_fd_, IPPROTO_IPV6, IPV6_MULTICAST_IF, &ifindex, sizeof ifindex, name_, "IPV6_MULTICAST_IF");
      }
    } else {
      set_option(tx_fd_, IPPROTO_IP, IP_MULTICAST_TTL, &hops, sizeof hops, name_, "IP_MULTICAST_TTL");
      const int loop = 1;
      set_option(tx_fd_, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop, name_, "IP_MULTICAST_LOOP");
      if (ifindex != 0) {
        ip_mreqn req{};
        req.imr_ifindex = static_cast<int>(ifindex);
        set_option(tx_fd_, IPPROTO_IP, IP_MULTICAST_IF, &req, sizeof req, name_, "IP_MULTICAST_IF");
      }
    }
    sockaddr_storage dest{};
    const socklen_t dest_len = socket_address(v6, options.port, group4, group6, ifindex, dest);
    if (::connect(tx_fd_, reinterpret_cast<const sockaddr*>(&dest), dest_len) != 0) {
      const int err = errno;
      fail(name_, std::string("no route to the group; ") + kRouteHint, err);
    }
    sockaddr_storage self{};
    socklen_t self_len = sizeof self;
    if (::getsockname(tx_fd_, reinterpret_cast<sockaddr*>(&self), &self_len) != 0) {
      fail(name_, "getsockname() failed", errno);
    }
    send_port_ = ntohs(v6 ? reinterpret_cast<const sockaddr_in6*>(&self)->sin6_port
                          : reinterpret_cast<const sockaddr_in*>(&self)->sin_port);

    // This host's addresses (the own-frame filter) and the interface the datagrams leave through.
    // The unspecified address counts as local: the kernel sends with it on an interface without a
    // preferred source (seen on a bare lo), and no datagram from another host carries it.
    local_addresses_[local_address_count_++] = std::array<std::uint8_t, 16>{};
    ifaddrs* list = nullptr;
    if (::getifaddrs(&list) != 0) fail(name_, "getifaddrs() failed", errno);
    for (const ifaddrs* a = list; a != nullptr; a = a->ifa_next) {
      if (a->ifa_addr == nullptr || a->ifa_addr->sa_family != family_) continue;
      std::array<std::uint8_t, 16> bytes{};
      if (v6) {
        std::memcpy(bytes.data(), &reinterpret_cast<const sockaddr_in6*>(a->ifa_addr)->sin6_addr, 16);
      } else {
        std::memcpy(bytes.data(), &reinterpret_cast<const sockaddr_in*>(a->ifa_addr)->sin_addr, 4);
      }
      const bool is_source =
          v6 ? std::memcmp(bytes.data(), &reinterpret_cast<const sockaddr_in6*>(&self)->sin6_addr, 16) == 0
             : std::memcmp(bytes.data(), &reinterpret_cast<const sockaddr_in*>(&self)->sin_addr, 4) == 0;
      if (is_source && outgoing_interface_.empty() && a->ifa_name != nullptr) outgoing_interface_ = a->ifa_name;
      if (local_address_count_ < local_addresses_.size()) local_addresses_[local_address_count_++] = bytes;
    }
    ::freeifaddrs(list);
    if (!options.interface_name.empty()) outgoing_interface_ = options.interface_name;
  } catch (...) {
    close_fds();
    throw;
  }
}

UdpMulticastBus::~UdpMulticastBus() { close_fds(); }

void UdpMulticastBus::close_fds() noexcept {
  for (int* fd : {&rx_fd_, &tx_fd_}) {
    if (*fd >= 0) {
      static_cast<void>(::close(*fd));
      *fd = -1;
    }
  }
}

bool UdpMulticastBus::is_own(const sockaddr_storage& from) const noexcept {
  const std::uint8_t* addr = nullptr;
  std::size_t len = 0;
  std::uint16_t port = 0;
  if (from.ss_family == AF_INET) {
    const auto* a = reinterpret_cast<const sockaddr_in*>(&from);
    addr = reinterpret_cast<const std::uint8_t*>(&a->sin_addr);
    len = 4;
    port = ntohs(a->sin_port);
  } else if (from.ss_family == AF_INET6) {
    const auto* a = reinterpret_cast<const sockaddr_in6*>(&from);
    addr = reinterpret_cast<const std::uint8_t*>(&a->sin6_addr);
    len = 16;
    port = ntohs(a->sin6_port);
  } else {
    return false;
  }
  if (port != send_port_) return false;
  for (std::size_t k = 0; k < local_address_count_; ++k) {
    if (std::memcmp(local_addresses_[k].data(), addr, len) == 0) return true;
  }
  return false;
}

BusStatus UdpMulticastBus::send(const CanFrame& frame) noexcept {
  if (!is_valid(frame)) return BusStatus::kInvalidFrame;
  timespec now{};
  ::clock_gettime(CLOCK_REALTIME, &now);
  UdpDatagram d;
  encode_udp_frame(frame, static_cast<double>(now.tv_sec) + static_cast<double>(now.tv_nsec) * 1e-9, channel_.c_str(),
                   d);
  return detail::send_whole(tx_fd_, d.bytes.data(), d.size, counters_);  // the socket is non-blocking
}

BusStatus UdpMulticastBus::receive(CanFrame& frame, RxTimestamp& timestamp) noexcept {
  for (int skipped = 0; skipped < kMaxSkippedPerReceive; ++skipped) {
    alignas(8) std::uint8_t buffer[kReceiveBuffer];
    iovec iov{buffer, sizeof buffer};
    alignas(cmsghdr) char control[detail::kControlBytes];
    sockaddr_storage from{};
    msghdr msg{};
    msg.msg_name = &from;
    msg.msg_namelen = sizeof from;
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    const ssize_t n = ::recvmsg(rx_fd_, &msg, MSG_DONTWAIT);
    if (n < 0) {
      const int err = errno;
      if (err == EINTR) continue;
      return detail::count_receive_failure(err, counters_);
    }
    const std::int64_t stamp_ns = detail::read_control(msg, last_overflow_count_, counters_);
    if (is_own(from)) continue;
    if ((msg.msg_flags & MSG_TRUNC) != 0) {
      ++counters_.rx_malformed;
      continue;
    }
    switch (decode_udp_frame(buffer, static_cast<std::size_t>(n), frame)) {
      case UdpDecode::kFrame:
        timestamp.ns = stamp_ns;
        ++counters_.rx_frames;
        return BusStatus::kOk;
      case UdpDecode::kIgnored:
        ++counters_.rx_ignored;
        break;
      case UdpDecode::kErrorFrame:
        ++counters_.rx_error_frames;
        break;
      case UdpDecode::kMalformed:
        ++counters_.rx_malformed;
        break;
    }
  }
  return BusStatus::kNoData;
}

bool UdpMulticastBus::wait(std::chrono::nanoseconds timeout) noexcept {
  return detail::wait_readable(rx_fd_, timeout, counters_);
}

bool UdpMulticastBus::is_available(const UdpMulticastOptions& options, std::string* reason) {
  try {
    UdpMulticastBus probe(options);
    return true;
  } catch (const std::exception& e) {
    if (reason != nullptr) *reason = e.what();
    return false;
  }
}

}  // namespace hil::bridge
