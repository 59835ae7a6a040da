find_package(CLI11 2.1 REQUIRED CONFIG)
find_package(nlohmann_json 3.11 REQUIRED CONFIG)

# Option parsing, text and JSON reports shared by the programs.
add_library(plantkit_apps_common STATIC common/batch.cpp common/cli.cpp common/control_options.cpp common/figures.cpp common/plot.cpp common/frequency_report.cpp common/input_file.cpp common/model_setup.cpp common/pzmap_report.cpp common/report.cpp common/simulate_command.cpp common/time_report.cpp)
target_include_directories(plantkit_apps_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(plantkit_apps_common
  PUBLIC plantkit::plantkit CLI11::CLI11 nlohmann_json::nlohmann_json
  PRIVATE plantkit_warnings)

# The exercises of the notes: their texts, operating points and answers (exercises/).
add_executable(plantkit-exercises exercises/main.cpp exercises/exercises.cpp exercises/figures.cpp)

set(PLANTKIT_PROGRAMS dc-motor cart-pendulum manipulator exercises)
foreach(prog IN LISTS PLANTKIT_PROGRAMS)
  string(REPLACE "-" "_" src ${prog})
  if(NOT prog STREQUAL "exercises")
    add_executable(plantkit-${prog} ${src}.cpp)
  endif()
  target_link_libraries(plantkit-${prog} PRIVATE plantkit_apps_common plantkit_warnings)
  install(TARGETS plantkit-${prog} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endforeach()
