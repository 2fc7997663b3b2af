# `ale_scene sweep --executor slurm` against a real one-node Slurm cluster (label "slurm", part of
# the default suite). The fixture's set-up test starts munged, slurmctld and slurmd with their
# state under ${ALE_SLURM_DIR} (cluster.sh), the clean-up test stops them; without root or
# Slurm the cluster is "unavailable" and the tests skip (CI=true makes that an error).
set(ALE_SLURM_DIR "${CMAKE_BINARY_DIR}/slurm_cluster")

add_executable(test_slurm_sweep test_slurm_sweep.cpp)
target_include_directories(test_slurm_sweep PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(test_slurm_sweep PRIVATE GTest::gtest_main ale_scenes)
target_compile_definitions(test_slurm_sweep PRIVATE
  ALE_SCENE_BIN="$<TARGET_FILE:ale_scene>"
  ALE_SLURM_DIR="${ALE_SLURM_DIR}")
add_dependencies(test_slurm_sweep ale_scene)
ale_warnings(test_slurm_sweep)

add_test(NAME Slurm.ClusterStart COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cluster.sh start ${ALE_SLURM_DIR})
add_test(NAME Slurm.ClusterStop COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cluster.sh stop ${ALE_SLURM_DIR})
set_tests_properties(Slurm.ClusterStart PROPERTIES
  FIXTURES_SETUP slurm_cluster LABELS slurm TIMEOUT 120 RESOURCE_LOCK slurm_cluster)
set_tests_properties(Slurm.ClusterStop PROPERTIES
  FIXTURES_CLEANUP slurm_cluster LABELS slurm TIMEOUT 120 RESOURCE_LOCK slurm_cluster)
gtest_discover_tests(test_slurm_sweep
  DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS slurm FIXTURES_REQUIRED slurm_cluster RESOURCE_LOCK slurm_cluster TIMEOUT 300)
