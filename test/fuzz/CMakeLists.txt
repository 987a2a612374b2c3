# The libFuzzer targets: bad input to every reader of untrusted bytes.
#   HIL_FUZZ=ON (clang): linked with libFuzzer; scripts/fuzz.sh builds and runs each from its seed
#     corpus in corpus/<name>/ for a bounded time. The whole project is then compiled with
#     -fsanitize=fuzzer-no-link,address,undefined (cmake/Warnings.cmake), so coverage and the
#     sanitizers reach into the libraries.
#   otherwise: linked with replay_main.cpp, and ctest fuzz_corpus_<name> (label unit) runs the
#     target on every input of its corpus: every input that once failed stays a regression test
#     (in the sanitizer build too).
set(hil_fuzz_targets can_frames udp_datagram config_toml scenario_toml csv lcm_log)
foreach(name IN LISTS hil_fuzz_targets)
  if(HIL_FUZZ)
    add_executable(fuzz_${name} fuzz_${name}.cpp)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(fuzz_${name} fuzz_${name}.cpp replay_main.cpp)
    add_test(NAME fuzz_corpus_${name} COMMAND fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    set_tests_properties(fuzz_corpus_${name} PROPERTIES LABELS unit TIMEOUT 120)
  endif()
  target_link_libraries(fuzz_${name} PRIVATE hil_tools hil_can_bus hil_warnings)
endforeach()
list(TRANSFORM hil_fuzz_targets PREPEND fuzz_)
add_custom_target(hil_fuzzers DEPENDS ${hil_fuzz_targets})
