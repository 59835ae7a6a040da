# The libFuzzer harnesses; configured by PLANTKIT_BUILD_FUZZERS (see tests/fuzz/run).
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
foreach(harness IN ITEMS fuzz_parse fuzz_cli fuzz_linearize fuzz_statespace fuzz_simulate fuzz_batch)
  add_executable(${harness} ${harness}.cpp)
  target_link_libraries(${harness} PRIVATE plantkit::plantkit plantkit_apps_common)
  target_link_options(${harness} PRIVATE -fsanitize=fuzzer)
endforeach()
