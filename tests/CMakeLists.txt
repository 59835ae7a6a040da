find_package(Catch2 2.13 REQUIRED)
include(Catch)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

set(PLANTKIT_TESTS
  analysis_test
  cart_pendulum_test
  closed_loop_test
  compare_test
  control_test
  dc_motor_test
  discrete_test
  discretized_plant_test
  frequency_test
  eigenvalues_test
  ensemble_test
  integrator_test
  jacobian_check_test
  limits_test
  linearize_test
  manipulator_test
  parameters_test
  sampled_test
  simulate_test
  stability_test
  structure_test
  time_response_test
  thread_test
  transfer_function_test
  trim_test
  zeros_test)

# The test programs' own code (Catch2's expansions and the Eigen expressions the tests
# instantiate: about 40 % of a build's compile time) is compiled at PLANTKIT_TEST_OPTIMIZATION,
# after the build type's flags (the last -O wins). The library and the programs under test keep
# the build type's flags. In Release, -O2 rather than -O3: a third less compile time for the same
# results (without -ffast-math, FMA contraction or -march, no optimisation level changes a
# floating-point result). scripts/configure-asan sets -O0, which halves the sanitizer tree's
# test compile time.
set(PLANTKIT_TEST_OPTIMIZATION "$<$<CONFIG:Release>:-O2>" CACHE STRING
    "Optimisation flag for the test programs' own code (empty: the build type's)")
find_package(Threads REQUIRED)
foreach(test IN LISTS PLANTKIT_TESTS)
  add_executable(${test} ${test}.cpp)
  target_link_libraries(${test} PRIVATE plantkit::plantkit Catch2::Catch2WithMain Threads::Threads plantkit_warnings)
  target_compile_options(${test} PRIVATE ${PLANTKIT_TEST_OPTIMIZATION})
  catch_discover_tests(${test})
endforeach()
# The eigenvalue tests compare plantkit's balancing with LAPACK's own dgebal.
target_link_libraries(eigenvalues_test PRIVATE LAPACKE::LAPACKE)

if(PLANTKIT_BUILD_APPS)
  find_package(nlohmann_json 3.11 REQUIRED CONFIG)
  add_executable(apps_test apps_test.cpp)
  target_link_libraries(apps_test PRIVATE plantkit::plantkit nlohmann_json::nlohmann_json
                                          Catch2::Catch2WithMain plantkit_warnings)
  target_compile_options(apps_test PRIVATE ${PLANTKIT_TEST_OPTIMIZATION})
  target_compile_definitions(apps_test PRIVATE PLANTKIT_BIN_DIR="$<TARGET_FILE_DIR:plantkit-exercises>")
  add_dependencies(apps_test plantkit-dc-motor plantkit-cart-pendulum plantkit-manipulator plantkit-exercises)
  catch_discover_tests(apps_test)

  add_executable(plots_test plots_test.cpp)
  target_link_libraries(plots_test PRIVATE nlohmann_json::nlohmann_json Catch2::Catch2WithMain plantkit_warnings)
  target_compile_options(plots_test PRIVATE ${PLANTKIT_TEST_OPTIMIZATION})
  target_compile_features(plots_test PRIVATE cxx_std_20)  # it does not link plantkit, which brings C++20 to the others
  target_compile_definitions(plots_test PRIVATE PLANTKIT_BIN_DIR="$<TARGET_FILE_DIR:plantkit-exercises>")
  add_dependencies(plots_test plantkit-dc-motor plantkit-cart-pendulum plantkit-manipulator plantkit-exercises)
  catch_discover_tests(plots_test)
endif()
