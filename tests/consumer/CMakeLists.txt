# A tiny project built against an installed foeground (tests/install_test.sh).
cmake_minimum_required(VERSION 3.22)
project(foeground_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(foeground REQUIRED)
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE foeground::foeground)
