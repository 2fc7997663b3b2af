# An out-of-tree user project: builds against an installed ale_ancf package.
#   cmake -S examples/spinning_beam -B /tmp/ex -DCMAKE_PREFIX_PATH=<install prefix>
cmake_minimum_required(VERSION 3.16)
project(spinning_beam LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(ale_ancf 0.1 REQUIRED)
add_executable(spinning_beam spinning_beam.cpp)
target_link_libraries(spinning_beam PRIVATE ale::engine_bridge)
