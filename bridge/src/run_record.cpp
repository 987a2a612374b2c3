#include "hil/bridge/run_record.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <new>
#include <stdexcept>

#include <lcm/lcm_coretypes.h>
#include <sys/mman.h>
#include <sys/stat.h>

#include "hil/runtime/toml_reader.hpp"

namespace hil::bridge {
namespace {

constexpr std::size_t kHeaderBytes = 4096;
constexpr std::size_t kEntryHeaderBytes = 8;  // u32 bytes, u8 type, 3 zero
constexpr std::uint32_t kFormatVersion = 1;
constexpr char kMagic[8] = {'H', 'I', 'L', 'R', 'E', 'C', '1', '\0'};
constexpr std::size_t kEventTextBytes = sizeof(EventSample{}.text);

enum EntryType : std::uint8_t { kPlant = 1, kEcu = 2, kRtStats = 3, kEvent = 4 };

// The layout's fingerprint: the message types' LCM hashes and the format version. A record of
// another build (another message layout) is refused rather than misread.
std::uint64_t layout_fingerprint() noexcept {
  std::uint64_t h = 1469598103934665603ULL ^ kFormatVersion;
  for (const std::int64_t t : {hil_lcm::plant_state_t::getHash(), hil_lcm::ecu_state_t::getHash(),
                               hil_lcm::rt_stats_t::getHash(), hil_lcm::run_event_t::getHash()}) {
    h = (h ^ static_cast<std::uint64_t>(t)) * 1099511628211ULL;
  }
  return h;
}

constexpr std::size_t padded(std::size_t n) noexcept { return (n + 7U) & ~std::size_t{7U}; }

// The LCM encoding of a run event straight from its fixed-size sample (run_event_t has a
// std::string: building one could allocate). The same bytes as run_event_t::encode (a unit test
// compares them).
int encode_event(const EventSample& e, void* buf, int maxlen) noexcept {
  std::array<char, kEventTextBytes> text = e.text;
  text.back() = '\0';
  char* p = text.data();
  const std::int64_t hash = hil_lcm::run_event_t::getHash();
  const std::int8_t kind = e.kind;
  int pos = 0, n = 0;
  if ((n = __int64_t_encode_array(buf, pos, maxlen - pos, &hash, 1)) < 0) return n;
  pos += n;
  if ((n = __int64_t_encode_array(buf, pos, maxlen - pos, &e.utime, 1)) < 0) return n;
  pos += n;
  if ((n = __double_encode_array(buf, pos, maxlen - pos, &e.t_s, 1)) < 0) return n;
  pos += n;
  if ((n = __int8_t_encode_array(buf, pos, maxlen - pos, &kind, 1)) < 0) return n;
  pos += n;
  if ((n = __double_encode_array(buf, pos, maxlen - pos, &e.value, 1)) < 0) return n;
  pos += n;
  if ((n = __string_encode_array(buf, pos, maxlen - pos, &p, 1)) < 0) return n;
  return pos + n;
}

// (std::get_if, not std::visit: visit may throw bad_variant_access, and these are noexcept.)
std::size_t payload_bytes(const TelemetryItem& item) noexcept {
  if (const auto* p = std::get_if<hil_lcm::plant_state_t>(&item)) return static_cast<std::size_t>(p->getEncodedSize());
  if (const auto* e = std::get_if<hil_lcm::ecu_state_t>(&item)) return static_cast<std::size_t>(e->getEncodedSize());
  if (const auto* r = std::get_if<hil_lcm::rt_stats_t>(&item)) return static_cast<std::size_t>(r->getEncodedSize());
  if (const auto* v = std::get_if<EventSample>(&item)) {
    // hash, utime, t_s, kind, value, string length, text and its NUL
    return 8 + 8 + 8 + 1 + 8 + 4 + ::strnlen(v->text.data(), kEventTextBytes - 1) + 1;
  }
  return 0;
}

// Encodes `item` at `buf`; its entry type and the bytes written (< 0: it did not fit).
std::pair<std::uint8_t, int> encode_item(const TelemetryItem& item, unsigned char* buf, int maxlen) noexcept {
  if (const auto* p = std::get_if<hil_lcm::plant_state_t>(&item)) return {kPlant, p->encode(buf, 0, maxlen)};
  if (const auto* e = std::get_if<hil_lcm::ecu_state_t>(&item)) return {kEcu, e->encode(buf, 0, maxlen)};
  if (const auto* r = std::get_if<hil_lcm::rt_stats_t>(&item)) return {kRtStats, r->encode(buf, 0, maxlen)};
  if (const auto* v = std::get_if<EventSample>(&item)) return {kEvent, encode_event(*v, buf, maxlen)};
  return {0, -1};
}

std::int64_t clock_ns(clockid_t id) noexcept {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::string errno_text() { return std::strerror(errno); }

}  // namespace

// In the mapped file: written by one process, read by others after it ended.
struct RunRecordHeader {
  char magic[8];
  std::uint32_t version;
  std::uint32_t header_bytes;
  std::uint64_t layout;
  std::uint64_t capacity_bytes;
  char who[32];
  std::int64_t origin_monotonic_ns;
  std::int64_t origin_realtime_us;
  std::atomic<std::uint64_t> used_bytes;  // whole entries only (release after each entry)
  std::atomic<std::uint64_t> entries;
  std::atomic<std::uint64_t> overflowed;
  std::atomic<std::uint32_t> closed;
};
static_assert(sizeof(RunRecordHeader) <= kHeaderBytes);
static_assert(std::atomic<std::uint64_t>::is_always_lock_free, "the header's counters are shared through a file");

std::size_t record_entry_bytes(const TelemetryItem& item) noexcept {
  return kEntryHeaderBytes + padded(payload_bytes(item));
}

std::size_t record_bytes_per_period() noexcept {
  const std::size_t plant = record_entry_bytes(hil_lcm::plant_state_t{});
  const std::size_t ecu = record_entry_bytes(hil_lcm::ecu_state_t{});
  const std::size_t rt = record_entry_bytes(hil_lcm::rt_stats_t{});
  EventSample longest{};
  longest.text.fill('x');  // payload_bytes() counts at most the 47 characters an event keeps
  const std::size_t event = record_entry_bytes(longest);
  return std::max(plant, ecu) + rt + 2 * event;
}

RunRecorder::RunRecorder(const std::string& path, std::size_t capacity_bytes, const std::string& who)
    : path_(path), capacity_(padded(capacity_bytes)) {
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error(path + ": cannot create the run record: " + errno_text());
  map_bytes_ = kHeaderBytes + capacity_;
  // Blocks reserved now: a write into the mapping can then not fail later for want of space.
  if (const int rc = ::posix_fallocate(fd_, 0, static_cast<off_t>(map_bytes_)); rc != 0) {
    ::close(fd_);
    fd_ = -1;
    throw std::runtime_error(path + ": cannot reserve " + std::to_string(map_bytes_) +
                             " bytes for the run record: " + std::strerror(rc));
  }
  map_ = ::mmap(nullptr, map_bytes_, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, 0);
  if (map_ == MAP_FAILED) {
    map_ = nullptr;
    ::close(fd_);
    fd_ = -1;
    throw std::runtime_error(path + ": cannot map the run record: " + errno_text());
  }
  // Every page written once now (not in the first periods).
  std::memset(map_, 0, map_bytes_);
  header_ = new (map_) RunRecordHeader{};
  std::memcpy(header_->magic, kMagic, sizeof kMagic);
  header_->version = kFormatVersion;
  header_->header_bytes = kHeaderBytes;
  header_->layout = layout_fingerprint();
  header_->capacity_bytes = capacity_;
  std::strncpy(header_->who, who.c_str(), sizeof header_->who - 1);
  data_ = static_cast<unsigned char*>(map_) + kHeaderBytes;
  set_origin(clock_ns(CLOCK_MONOTONIC));
}

RunRecorder::~RunRecorder() {
  try {
    close();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
  }
}

void RunRecorder::set_origin(std::int64_t monotonic_ns) noexcept {
  if (header_ == nullptr) return;
  const std::int64_t mono_now = clock_ns(CLOCK_MONOTONIC);
  const std::int64_t real_now = clock_ns(CLOCK_REALTIME);
  header_->origin_monotonic_ns = monotonic_ns;
  header_->origin_realtime_us = (real_now - (mono_now - monotonic_ns)) / 1000;
}

bool RunRecorder::append(const TelemetryItem& item) noexcept {
  if (header_ == nullptr) return false;
  const std::size_t used = header_->used_bytes.load(std::memory_order_relaxed);
  const std::size_t payload = payload_bytes(item);
  const std::size_t bytes = kEntryHeaderBytes + padded(payload);
  if (used + bytes > capacity_) {
    header_->overflowed.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  unsigned char* e = data_ + used;
  const auto [type, n] = encode_item(item, e + kEntryHeaderBytes, static_cast<int>(padded(payload)));
  if (n < 0 || static_cast<std::size_t>(n) != payload) {
    header_->overflowed.fetch_add(1, std::memory_order_relaxed);  // cannot happen: counted, not hidden
    return false;
  }
  const auto n32 = static_cast<std::uint32_t>(n);
  std::memcpy(e, &n32, sizeof n32);
  e[4] = type;
  header_->entries.fetch_add(1, std::memory_order_relaxed);
  header_->used_bytes.store(used + bytes, std::memory_order_release);
  return true;
}

void RunRecorder::close() {
  if (header_ == nullptr) return;
  const std::size_t used = header_->used_bytes.load(std::memory_order_acquire);
  header_->closed.store(1, std::memory_order_release);
  header_ = nullptr;
  data_ = nullptr;
  const bool unmapped = ::munmap(map_, map_bytes_) == 0;
  map_ = nullptr;
  const bool cut = ::ftruncate(fd_, static_cast<off_t>(kHeaderBytes + used)) == 0;
  const bool closed = ::close(fd_) == 0;
  fd_ = -1;
  if (!unmapped || !cut || !closed) throw std::runtime_error(path_ + ": cannot finish the run record: " + errno_text());
}

std::uint64_t RunRecorder::entries() const noexcept {
  return header_ != nullptr ? header_->entries.load(std::memory_order_relaxed) : 0;
}

std::uint64_t RunRecorder::overflowed() const noexcept {
  return header_ != nullptr ? header_->overflowed.load(std::memory_order_relaxed) : 0;
}

RunRecordFile read_run_record(const std::string& path) {
  const auto fail = [&](const std::string& why) { throw runtime::ConfigError(path + ": " + why); };
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("cannot open the run record");
  std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.size() < kHeaderBytes || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0) {
    fail("not a run record (no HILREC1 header)");
  }
  // The header, field by field (its atomics are plain integers in the file).
  const auto u32_at = [&](std::size_t off) {
    std::uint32_t v = 0;
    std::memcpy(&v, bytes.data() + off, sizeof v);
    return v;
  };
  const auto u64_at = [&](std::size_t off) {
    std::uint64_t v = 0;
    std::memcpy(&v, bytes.data() + off, sizeof v);
    return v;
  };
  RunRecordFile r;
  r.path = path;
  if (u32_at(offsetof(RunRecordHeader, version)) != kFormatVersion ||
      u64_at(offsetof(RunRecordHeader, layout)) != layout_fingerprint()) {
    fail("a run record of another build (format or message layout differs): read it with the tools of that build");
  }
  char who[sizeof RunRecordHeader{}.who + 1] = {};
  std::memcpy(who, bytes.data() + offsetof(RunRecordHeader, who), sizeof who - 1);
  r.who = who;
  r.capacity_bytes = u64_at(offsetof(RunRecordHeader, capacity_bytes));
  r.origin_monotonic_ns = static_cast<std::int64_t>(u64_at(offsetof(RunRecordHeader, origin_monotonic_ns)));
  r.origin_realtime_us = static_cast<std::int64_t>(u64_at(offsetof(RunRecordHeader, origin_realtime_us)));
  r.used_bytes = u64_at(offsetof(RunRecordHeader, used_bytes));
  const std::uint64_t entries = u64_at(offsetof(RunRecordHeader, entries));
  r.overflowed = u64_at(offsetof(RunRecordHeader, overflowed));
  r.closed = u32_at(offsetof(RunRecordHeader, closed)) != 0;
  if (r.used_bytes > bytes.size() - kHeaderBytes || r.used_bytes > r.capacity_bytes) {
    fail("the header counts " + std::to_string(r.used_bytes) + " bytes of entries, the file holds " +
         std::to_string(bytes.size() - kHeaderBytes));
  }
  r.entries.reserve(entries);
  std::size_t pos = kHeaderBytes;
  const std::size_t end = kHeaderBytes + r.used_bytes;
  while (pos < end) {
    if (end - pos < kEntryHeaderBytes) fail("a truncated entry at byte " + std::to_string(pos));
    std::uint32_t n = 0;
    std::memcpy(&n, bytes.data() + pos, sizeof n);
    const std::uint8_t type = bytes[pos + 4];
    const std::size_t payload = pos + kEntryHeaderBytes;
    if (n > end - payload) fail("an entry at byte " + std::to_string(pos) + " runs past the end");
    const auto decode = [&](auto msg) {
      if (msg.decode(bytes.data() + payload, 0, static_cast<int>(n)) != static_cast<int>(n)) {
        fail("the entry at byte " + std::to_string(pos) + " does not decode as " + msg.getTypeName());
      }
      r.entries.emplace_back(std::move(msg));
    };
    switch (type) {
      case kPlant:
        decode(hil_lcm::plant_state_t{});
        break;
      case kEcu:
        decode(hil_lcm::ecu_state_t{});
        break;
      case kRtStats:
        decode(hil_lcm::rt_stats_t{});
        break;
      case kEvent:
        decode(hil_lcm::run_event_t{});
        break;
      default:
        fail("an entry of unknown type " + std::to_string(type) + " at byte " + std::to_string(pos));
    }
    pos = payload + padded(n);
  }
  if (r.entries.size() != entries) {
    fail("the header counts " + std::to_string(entries) + " entries, the file holds " +
         std::to_string(r.entries.size()));
  }
  return r;
}

std::string RunRecordFile::describe() const {
  std::size_t plant = 0, ecu = 0, rt = 0, events = 0;
  for (const auto& e : entries) {
    plant += std::holds_alternative<hil_lcm::plant_state_t>(e) ? 1U : 0U;
    ecu += std::holds_alternative<hil_lcm::ecu_state_t>(e) ? 1U : 0U;
    rt += std::holds_alternative<hil_lcm::rt_stats_t>(e) ? 1U : 0U;
    events += std::holds_alternative<hil_lcm::run_event_t>(e) ? 1U : 0U;
  }
  std::string s = who + ": " + std::to_string(plant) + " plant, " + std::to_string(ecu) + " ECU, " +
                  std::to_string(rt) + " timing records, " + std::to_string(events) + " events";
  if (overflowed != 0) s += "; INCOMPLETE: " + std::to_string(overflowed) + " items did not fit its record";
  if (!closed) s += "; not closed by its writer (killed or crashed: what it had)";
  return s;
}

}  // namespace hil::bridge
