find_package(benchmark 1.7 REQUIRED)

# The baselines call CVODE directly, so this binary links SUNDIALS itself: CVODES, as the library
# does (libsundials_cvode and libsundials_cvodes define the same CVode* symbols).
add_executable(plantkit_bench kernels_bench.cpp simulate_bench.cpp control_bench.cpp discrete_bench.cpp frequency_bench.cpp ensemble_bench.cpp
               alloc_counter.cpp)
target_link_libraries(plantkit_bench PRIVATE plantkit::plantkit benchmark::benchmark benchmark::benchmark_main
                      SUNDIALS::cvodes SUNDIALS::nvecserial SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense)

add_executable(plantkit_work_precision work_precision.cpp)
target_link_libraries(plantkit_work_precision PRIVATE plantkit::plantkit)

# Instruction counts of issue 13's ratios, run under callgrind by bench/callgrind_ratios.
add_executable(plantkit_callgrind callgrind/kernel_counts.cpp callgrind/kernel_counts_baseline.cpp)
target_link_libraries(plantkit_callgrind PRIVATE plantkit::plantkit SUNDIALS::cvodes SUNDIALS::nvecserial SUNDIALS::sunmatrixdense
                      SUNDIALS::sunlinsoldense)
# Every symbol bound at load time: with lazy binding, the first call of pow, malloc, ... in a
# counted function ran the dynamic linker (about 23k instructions), charged to whichever side of a
# case ran first (plantkit's).
target_link_options(plantkit_callgrind PRIVATE LINKER:-z,now)
