# Benchmarks: each prints its figures beside its target and its baseline, measured in the same run.
find_package(benchmark REQUIRED)
# bench_server: send rate on loopback with one core, CPU at 10 Mbit/s, rate accuracy (issue 5).
add_executable(bench_server ${CMAKE_CURRENT_SOURCE_DIR}/server.cpp)
target_link_libraries(bench_server PRIVATE meshcast_server)
# bench_prep: decomposition speed beside plain ModQuadricT decimation, incl. a 1M-vertex Loop-subdivided mesh (issue 3).
add_executable(bench_prep ${CMAKE_CURRENT_SOURCE_DIR}/prep.cpp)
target_link_libraries(bench_prep PRIVATE meshcast_server meshcast_client)
target_compile_definitions(bench_prep PRIVATE MESHCAST_TEST_DATA="${CMAKE_BINARY_DIR}/test-data")
# bench_client: meshcast-client keeping up with meshcast-server at 100 Mbit/s on loopback, 1.66M vertices (issue 6).
add_executable(bench_client ${CMAKE_CURRENT_SOURCE_DIR}/client.cpp)
target_link_libraries(bench_client PRIVATE meshcast_server)
target_compile_definitions(bench_client PRIVATE MESHCAST_TEST_DATA="${CMAKE_BINARY_DIR}/test-data"
                           MESHCAST_BIN_DIR="${CMAKE_BINARY_DIR}/bin" MESHCAST_BUILD_DIR="${CMAKE_BINARY_DIR}")

# bench_rebuild: insertions/s and bytes/vertex of the rebuild engine beside the bare-split floor and
# CGAL's Advancing Front peer (header-only, benchmark-only), incl. a 1.66M-vertex Loop-subdivided fandisk (issue 4).
# CGAL's own config brings its GMP/MPFR link (its number types need them even header-only).
find_package(CGAL REQUIRED)
add_executable(bench_rebuild ${CMAKE_CURRENT_SOURCE_DIR}/rebuild.cpp)
target_link_libraries(bench_rebuild PRIVATE meshcast_client meshcast_server CGAL::CGAL)
target_compile_definitions(bench_rebuild PRIVATE MESHCAST_TEST_DATA="${CMAKE_BINARY_DIR}/test-data")

# bench_signing: bytes per signed packet and vertex, Ed25519 verifications/s, and the session's push rate
# with verification beside the same push without it (issue 9).
add_executable(bench_signing ${CMAKE_CURRENT_SOURCE_DIR}/signing.cpp)
target_link_libraries(bench_signing PRIVATE meshcast_client meshcast_server)

# bench_read: seconds to read a 1.66M-vertex mesh in each format, meshcast's readers beside OpenMesh's own.
add_executable(bench_read ${CMAKE_CURRENT_SOURCE_DIR}/read.cpp)
target_link_libraries(bench_read PRIVATE meshcast_common)
target_compile_definitions(bench_read PRIVATE MESHCAST_TEST_DATA="${CMAKE_BINARY_DIR}/test-data")

# bench_loop: a mesh Loop-subdivided N times, as a file, for bench/orders (dense smooth models).
add_executable(bench_loop ${CMAKE_CURRENT_SOURCE_DIR}/loop.cpp)
target_link_libraries(bench_loop PRIVATE meshcast_common)

# All of them at once (scripts/test builds this), and each one's command line as a test:
# --help, and an unknown option named (tests/bench/cli_check; a benchmark not built is a skip).
set(meshcast_benchmarks bench_server bench_prep bench_client bench_rebuild bench_signing bench_read bench_loop)
add_custom_target(benchmarks DEPENDS ${meshcast_benchmarks})
foreach(bench ${meshcast_benchmarks})
  add_test(NAME ${bench}_cli COMMAND bash ${PROJECT_SOURCE_DIR}/tests/bench/cli_check $<TARGET_FILE:${bench}>)
  set_tests_properties(${bench}_cli PROPERTIES SKIP_RETURN_CODE 77 LABELS bench TIMEOUT 60)
endforeach()
