# ale_engine_bridge: everything that includes Simbody headers.
# The Debian Simbody libraries were built without NDEBUG; compiling Simbody
# headers with -DNDEBUG crashes in System::realizeTopology().  The top level
# already strips NDEBUG project-wide; strip it again here so this directory
# stays safe even if that policy changes.
foreach(_cfg RELEASE RELWITHDEBINFO MINSIZEREL)
  string(REPLACE "-DNDEBUG" "" CMAKE_CXX_FLAGS_${_cfg} "${CMAKE_CXX_FLAGS_${_cfg}}")
endforeach()

file(GLOB ALE_BRIDGE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(ale_engine_bridge STATIC ${ALE_BRIDGE_SOURCES})
add_library(ale::engine_bridge ALIAS ale_engine_bridge)
target_include_directories(ale_engine_bridge PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(ale_engine_bridge PUBLIC ale_plugin SimTKsimbody SimTKmath SimTKcommon)
set_target_properties(ale_engine_bridge PROPERTIES POSITION_INDEPENDENT_CODE ON)
ale_warnings(ale_engine_bridge)
