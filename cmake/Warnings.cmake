# Project-wide compile flags: warnings (clean at -Wall -Wextra -Wpedantic -Wshadow -Wconversion),
# optional -Werror, optional ASan+UBSan, optional libFuzzer instrumentation (HIL_FUZZ). Warnings
# are applied through an interface target so that third-party headers included as SYSTEM stay quiet.
add_library(hil_warnings INTERFACE)
target_compile_options(hil_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion -Wnon-virtual-dtor
  $<$<BOOL:${HIL_WERROR}>:-Werror>)

if(HIL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "HIL_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
elseif(HIL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
