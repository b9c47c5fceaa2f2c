cmake_minimum_required(VERSION 3.20)
project(meshcast VERSION 0.1.0 LANGUAGES C CXX)

# Every dependency is a Debian package (scripts/setup installs them).
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(MESHCAST_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MESHCAST_FUZZ "Build the libFuzzer targets (clang only)" OFF)
option(MESHCAST_BENCH "Build the benchmarks" ON)

add_compile_options(-Wall -Wextra -Wpedantic)
if(MESHCAST_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # GCC 12 under ASan reports a false maybe-uninitialized inside OpenMesh's Property.hh
  # (std::vector<VectorT>::push_back); the Release build keeps the warning on.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-Wno-maybe-uninitialized)
  endif()
endif()
if(MESHCAST_FUZZ)
  # Everything is instrumented; only the fuzz targets link libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

include(cmake/MeshcastLibrary.cmake)

find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ISAL REQUIRED IMPORTED_TARGET libisal)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
find_package(OpenMesh REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_path(ASIO_INCLUDE_DIR asio.hpp REQUIRED)
add_library(meshcast_asio INTERFACE)
target_include_directories(meshcast_asio SYSTEM INTERFACE ${ASIO_INCLUDE_DIR})
target_compile_definitions(meshcast_asio INTERFACE ASIO_STANDALONE ASIO_NO_DEPRECATED)
target_link_libraries(meshcast_asio INTERFACE Threads::Threads)

# The real test models: Debian's libcgal-demo ships them in a tarball.
set(MESHCAST_MODELS_TARBALL /usr/share/doc/libcgal-demo/data.tar.gz CACHE FILEPATH "CGAL demo data")
if(EXISTS ${MESHCAST_MODELS_TARBALL} AND NOT EXISTS ${CMAKE_BINARY_DIR}/test-data/fandisk.off)
  file(ARCHIVE_EXTRACT INPUT ${MESHCAST_MODELS_TARBALL} DESTINATION ${CMAKE_BINARY_DIR}/cgal-data
       PATTERNS data/meshes/*.off)
  file(GLOB models ${CMAKE_BINARY_DIR}/cgal-data/data/meshes/*.off)
  file(COPY ${models} DESTINATION ${CMAKE_BINARY_DIR}/test-data)
  file(REMOVE_RECURSE ${CMAKE_BINARY_DIR}/cgal-data)
endif()

add_subdirectory(proto)
add_subdirectory(common)
add_subdirectory(server)
add_subdirectory(client)

enable_testing()
add_subdirectory(tests)
# Benchmarks are built on demand (cmake --build build --target benchmarks, or one of them), not
# by setup: CGAL's peer alone is a minute of compile time. The test command builds them.
if(MESHCAST_BENCH AND NOT MESHCAST_FUZZ)
  add_subdirectory(bench EXCLUDE_FROM_ALL)
endif()

# Install rules: the tools (meshcast_executable installs each), the systemd units, the
# example configs and the README. The units are configured at install time, so ExecStart
# names the binary under the prefix actually installed to (cmake --install --prefix DIR).
include(GNUInstallDirs)
set(MESHCAST_SYSTEMD_UNITDIR lib/systemd/system CACHE STRING "systemd unit folder, relative to the prefix")
install(CODE "
  set(CMAKE_INSTALL_BINDIR \"${CMAKE_INSTALL_BINDIR}\")
  set(CMAKE_INSTALL_DOCDIR \"${CMAKE_INSTALL_DOCDIR}\")
  set(meshcast_prefix \"\${CMAKE_INSTALL_PREFIX}\")
  foreach(dir BINDIR DOCDIR)
    set(MESHCAST_\${dir} \"\${CMAKE_INSTALL_\${dir}}\")
    if(NOT IS_ABSOLUTE \"\${MESHCAST_\${dir}}\")
      set(MESHCAST_\${dir} \"\${meshcast_prefix}/\${MESHCAST_\${dir}}\")
    endif()
  endforeach()
  foreach(unit server/meshcast-server.service client/meshcast-client@.service)
    get_filename_component(name \${unit} NAME)
    configure_file(\"${PROJECT_SOURCE_DIR}/\${unit}\" \"${CMAKE_BINARY_DIR}/units/\${name}\" @ONLY)
    file(INSTALL DESTINATION \"\${meshcast_prefix}/${MESHCAST_SYSTEMD_UNITDIR}\" TYPE FILE
         FILES \"${CMAKE_BINARY_DIR}/units/\${name}\")
  endforeach()
")
install(FILES server/meshcast-server.conf.example client/meshcast-client.conf.example
        DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples)
install(FILES README.md proto/PROTOCOL.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
