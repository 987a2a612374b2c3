add_executable(hil main.cpp cmd_plant.cpp cmd_params.cpp cmd_offline.cpp cmd_paper.cpp cmd_sweep.cpp cmd_smc.cpp cmd_run.cpp cmd_can.cpp cmd_report.cpp cmd_bench.cpp cmd_test.cpp cmd_soak.cpp cmd_fault.cpp cmd_batch.cpp cmd_set.cpp cmd_console.cpp cmd_score.cpp cmd_export.cpp)
target_link_libraries(hil PRIVATE hil_tools CLI11::CLI11 hil_warnings)
target_link_libraries(hil PRIVATE hil_can_bus hil_console)
# `hil bench` counts allocations per control period (the counter interposes malloc: a relaxed
# atomic increment per call, no measurable cost).
target_link_libraries(hil PRIVATE hil_alloc_counter)
# `hil run` and `hil test` start the daemons, and `hil console` serves its page, found relative
# to hil itself (these paths, from hil's folder in the build tree; or beside it), so that a build
# tree copied or moved elsewhere runs its own parts (commands.hpp: bench_part).
target_compile_definitions(hil PRIVATE
  HIL_PLANTD_REL="$<PATH:RELATIVE_PATH,$<TARGET_FILE:plantd>,$<TARGET_FILE_DIR:hil>>"
  HIL_ECUD_REL="$<PATH:RELATIVE_PATH,$<TARGET_FILE:ecud>,$<TARGET_FILE_DIR:hil>>"
  HIL_GATEWAYD_REL="$<PATH:RELATIVE_PATH,$<TARGET_FILE:hil-gatewayd>,$<TARGET_FILE_DIR:hil>>"
  HIL_CONSOLE_ASSETS_REL="$<PATH:RELATIVE_PATH,${HIL_CONSOLE_ASSETS},$<TARGET_FILE_DIR:hil>>"
  HIL_PLOT_SCRIPT="${HIL_SOURCE_DIR}/tools/plots/plot_paper.py")
# `hil export --mcap` runs its writer with the venv's Python, on lcm-gen's Python types.
target_compile_definitions(hil PRIVATE HIL_EXPORT_SCRIPT="${HIL_SOURCE_DIR}/tools/export/to_mcap.py"
  HIL_VENV_PYTHON="${HIL_CANTOOLS_PYTHON}" HIL_LCM_PYTHON_DIR="${HIL_LCM_PYTHON_DIR}"
  HIL_LCM_TYPES_DIR="${HIL_SOURCE_DIR}/bridge/lcm" HIL_CAN_DBC="${HIL_CAN_DBC}")
add_dependencies(hil plantd ecud hil-gatewayd hil_lcm_python_types)
# One translation unit for the subcommands: CLI11 is header-only and dominates the compile time
# of each of them (a CI machine has two cores).
# (The lint build turns it off: clang-tidy reads each source on its own.)
set_target_properties(hil PROPERTIES UNITY_BUILD ${HIL_UNITY_BUILD} UNITY_BUILD_BATCH_SIZE 0)
