# libFuzzer targets (clang, -DSPACEARM_BUILD_FUZZ=ON): scripts/fuzz.sh builds and runs them.
foreach(target fuzz_scenario fuzz_set fuzz_torque_csv fuzz_states_csv fuzz_run)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE spacearm::core)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
