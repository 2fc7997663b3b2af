# An out-of-tree user project: a deploying boom added to a Simbody model, built against an
# installed ale_ancf package.
#   cmake -S examples/deploying_boom -B /tmp/boom -DCMAKE_PREFIX_PATH=<install prefix>
cmake_minimum_required(VERSION 3.16)
project(deploying_boom LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(ale_ancf 0.1 REQUIRED)
add_executable(deploying_boom deploying_boom.cpp)
target_link_libraries(deploying_boom PRIVATE ale::engine_bridge)
