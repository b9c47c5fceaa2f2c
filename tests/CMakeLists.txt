# One GoogleTest executable per folder of tests/ (tests/proto -> proto_tests, ...).
find_package(GTest REQUIRED)
include(GoogleTest)

set(MESHCAST_TEST_DATA ${CMAKE_BINARY_DIR}/test-data)

function(meshcast_test_folder folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_test.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(${folder}_tests ${sources})
  target_link_libraries(${folder}_tests PRIVATE ${ARGN} GTest::gtest_main)
  target_compile_definitions(${folder}_tests PRIVATE
    MESHCAST_TEST_DATA="${MESHCAST_TEST_DATA}" MESHCAST_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
    MESHCAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${folder}_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${folder})
endfunction()

if(NOT MESHCAST_FUZZ)
  meshcast_test_folder(proto meshcast_proto)
  meshcast_test_folder(common meshcast_common)
  meshcast_test_folder(server meshcast_server)
  meshcast_test_folder(client meshcast_client meshcast_server)
endif()

add_subdirectory(fuzz)
