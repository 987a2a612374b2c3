// Counts every heap allocation of the test process (malloc, calloc, realloc, operator new), by
// interposing glibc's allocator entry points. Not built under the sanitizers, which own malloc.
#pragma once

#include <cstddef>

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define HIL_UNDER_SANITIZER 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define HIL_UNDER_SANITIZER 1
#endif
#ifndef HIL_UNDER_SANITIZER
#define HIL_UNDER_SANITIZER 0
#endif

namespace hil::test {
std::size_t allocation_count() noexcept;
}
