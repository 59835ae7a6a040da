cmake_minimum_required(VERSION 3.20)
project(plantkit VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Nonlinear plant models, linearisation, trim and analysis for control")

option(PLANTKIT_BUILD_TESTS "Build the Catch2 test suite" ${PROJECT_IS_TOP_LEVEL})
option(PLANTKIT_BUILD_APPS "Build the command-line programs" ${PROJECT_IS_TOP_LEVEL})
option(PLANTKIT_BUILD_BENCHMARKS "Build the Google Benchmark programs" OFF)
option(PLANTKIT_WERROR "Treat compiler warnings as errors" OFF)
option(PLANTKIT_BUILD_FUZZERS "Build the libFuzzer harnesses of tests/fuzz (Clang; everything with ASan and UBSan)" OFF)
option(PLANTKIT_WITH_ODEINT "Offer the Dormand-Prince method through Boost.Odeint, if Boost is found" ON)

include(GNUInstallDirs)
set(CMAKE_CXX_EXTENSIONS OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
set(PLANTKIT_SUNDIALS_COMPONENTS cvodes nvecserial sunmatrixdense sunlinsoldense sunnonlinsolfixedpoint)
find_package(SUNDIALS 6.4 REQUIRED COMPONENTS ${PLANTKIT_SUNDIALS_COMPONENTS})
# LAPACK (Debian's liblapack-dev) through its C interface LAPACKE (liblapacke-dev).
list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
find_package(LAPACKE REQUIRED)
# The ensembles and the region-of-attraction sweep run on std::thread (header code).
find_package(Threads REQUIRED)

# Warnings for our own targets only (never for consumers).
if(PLANTKIT_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PLANTKIT_BUILD_FUZZERS needs Clang (libFuzzer): configure with CMAKE_CXX_COMPILER=clang++-14")
  endif()
  # Coverage instrumentation and the sanitizers for everything, the library included.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

add_library(plantkit_warnings INTERFACE)
target_compile_options(plantkit_warnings INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
                                 $<$<BOOL:${PLANTKIT_WERROR}>:-Werror>>
  # GCC 12 -O3 reports std::string concatenation as overlapping memcpy (GCC bug 105651).
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-restrict>)

add_library(plantkit
  src/analysis.cpp
  src/balance.cpp
  src/control_design.cpp
  src/cvode_integrator.cpp
  src/discrete.cpp
  src/eigenvalues.cpp
  src/format.cpp
  src/frequency.cpp
  src/lapack.cpp
  src/linear_model.cpp
  src/matrix_equations.cpp
  src/matrix_exponential.cpp
  src/polynomial.cpp
  src/refined_response.cpp
  src/simulation.cpp
  src/stability.cpp
  src/structure.cpp
  src/time_response.cpp
  src/tolerances.cpp
  src/trim.cpp
  src/transfer_function.cpp
  src/version.cpp
  src/zeros.cpp)
add_library(plantkit::plantkit ALIAS plantkit)
# Its sums of products carry their rounding errors exactly (fma, two-sums): a multiply-add
# contracted by the compiler would break them.
set_source_files_properties(src/refined_response.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
target_compile_features(plantkit PUBLIC cxx_std_20)
set_target_properties(plantkit PROPERTIES CXX_EXTENSIONS OFF POSITION_INDEPENDENT_CODE ON
                                          VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
target_include_directories(plantkit PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(plantkit
  PUBLIC Eigen3::Eigen Threads::Threads
  PRIVATE LAPACKE::LAPACKE SUNDIALS::cvodes SUNDIALS::nvecserial SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense
          SUNDIALS::sunnonlinsolfixedpoint $<BUILD_INTERFACE:plantkit_warnings>)
target_compile_definitions(plantkit PRIVATE PLANTKIT_VERSION_STRING="${PROJECT_VERSION}")

# Boost.Odeint (header-only) for Method::dopri5: optional; without it the method is refused.
set(PLANTKIT_HAS_ODEINT 0)
if(PLANTKIT_WITH_ODEINT)
  find_package(Boost 1.74 CONFIG)
  if(Boost_FOUND)
    set(PLANTKIT_HAS_ODEINT 1)
    target_link_libraries(plantkit PUBLIC Boost::headers)
  endif()
endif()
# The build switches in an installed, generated header (not compile definitions), so that CMake
# and pkg-config users see the same library.
configure_file(cmake/config.hpp.in ${PROJECT_BINARY_DIR}/include/plantkit/config.hpp @ONLY)
message(STATUS "plantkit: Dormand-Prince through Boost.Odeint: ${PLANTKIT_HAS_ODEINT}")

if(PLANTKIT_BUILD_APPS)
  add_subdirectory(apps)
endif()

if(PLANTKIT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(PLANTKIT_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

if(PLANTKIT_BUILD_FUZZERS)
  if(NOT PLANTKIT_BUILD_APPS)
    message(FATAL_ERROR "PLANTKIT_BUILD_FUZZERS needs PLANTKIT_BUILD_APPS (the option-parsing harnesses)")
  endif()
  add_subdirectory(tests/fuzz)
endif()

# ---- install: headers, library, CMake package, pkg-config -------------------------------------
include(CMakePackageConfigHelpers)
set(PLANTKIT_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/plantkit)

install(DIRECTORY include/plantkit DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${PROJECT_BINARY_DIR}/include/plantkit/config.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/plantkit)
install(TARGETS plantkit EXPORT plantkitTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(EXPORT plantkitTargets NAMESPACE plantkit:: DESTINATION ${PLANTKIT_CMAKE_DIR})

configure_package_config_file(cmake/plantkitConfig.cmake.in
  ${PROJECT_BINARY_DIR}/plantkitConfig.cmake INSTALL_DESTINATION ${PLANTKIT_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/plantkitConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/plantkitConfig.cmake ${PROJECT_BINARY_DIR}/plantkitConfigVersion.cmake
              cmake/FindLAPACKE.cmake
        DESTINATION ${PLANTKIT_CMAKE_DIR})

# Relocatable: the prefix is found from the .pc file's own place, whatever --prefix installs to.
file(RELATIVE_PATH PLANTKIT_PC_TO_PREFIX "/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/")
configure_file(cmake/plantkit.pc.in ${PROJECT_BINARY_DIR}/plantkit.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/plantkit.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
