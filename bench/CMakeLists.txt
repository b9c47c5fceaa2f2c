# Benchmarks: each prints its figures beside its target and its baseline, measured in the same run.
find_package(benchmark REQUIRED)
# bench_server: send rate on loopback with one core, CPU at 10 Mbit/s, rate accuracy (issue 5).
add_executable(bench_server ${CMAKE_CURRENT_SOURCE_DIR}/server.cpp)
target_link_libraries(bench_server PRIVATE meshcast_server)
# bench_prep: decomposition speed beside plain ModQuadricT decimation, incl. a 1M-vertex Loop-subdivided mesh (issue 3).
add_executable(bench_prep ${CMAKE_CURRENT_SOURCE_DIR}/prep.cpp)
target_link_libraries(bench_prep PRIVATE meshcast_server)
target_compile_definitions(bench_prep PRIVATE MESHCAST_TEST_DATA="${CMAKE_BINARY_DIR}/test-data")
