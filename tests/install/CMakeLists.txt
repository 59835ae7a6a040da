# A consumer project, built against an installed plantkit (see scripts/test):
#   cmake -S tests/install -B build-consumer -DCMAKE_PREFIX_PATH=<prefix>
cmake_minimum_required(VERSION 3.20)
project(plantkit_consumer LANGUAGES CXX)

find_package(plantkit 0.1 REQUIRED CONFIG)

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE plantkit::plantkit)

enable_testing()
add_test(NAME consumer COMMAND consumer)
