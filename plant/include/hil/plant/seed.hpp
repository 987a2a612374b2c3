// Seeds of a run: every random component of the bench draws from its own stream of the run's
// seed (splitmix64 of seed and stream number), so components are independent and one seed
// reproduces the whole run bit for bit.
#pragma once

#include <cstdint>

namespace hil::plant {

// Streams of a run's seed, one per random component.
enum class SeedStream : std::uint64_t {
  kRoad = 1,
  kSoil = 2,
  kSoilShort = 3,
  kMismatch = 10,
  kRadar = 20,
  kWheel = 21,
  kHitchPosition = 22,
  kDraftPins = 23,
  kPressure = 24,
  kEngine = 25,
  kValveDriver = 30,
  kLatency = 31,
  kFaults = 40,
};

[[nodiscard]] constexpr std::uint64_t derive_seed(std::uint64_t run_seed, SeedStream stream) noexcept {
  std::uint64_t z = run_seed + 0x9E3779B97F4A7C15ULL * (static_cast<std::uint64_t>(stream) + 1);
  z = (z ^ (z >> 30U)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27U)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31U);
}

}  // namespace hil::plant
