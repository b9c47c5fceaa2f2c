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
  # Tests that run the daemons need them built, even when only the tests are built.
  add_dependencies(common_tests meshcast-prep meshcast-server meshcast-client meshcast-sim meshcast-compare
                   meshcast-keygen)
  add_dependencies(server_tests meshcast-server meshcast-prep)
  add_dependencies(client_tests meshcast-client meshcast-server meshcast-prep meshcast-sim)
endif()

add_subdirectory(fuzz)

# The namespace demo network (issue 7): root only; exit 77 marks it skipped elsewhere. Like
# everything here it runs in the sanitizer build too (issue 9: the whole suite under ASan).
if(NOT MESHCAST_FUZZ)
  add_test(NAME netns_demo_network
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/netns/demo-network --check --out ${CMAKE_BINARY_DIR}/netns
                   --model ${MESHCAST_TEST_DATA}/fandisk.off)
  set_tests_properties(netns_demo_network PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 LABELS netns
                       ENVIRONMENT MESHCAST_BIN_DIR=${CMAKE_BINARY_DIR}/bin RUN_SERIAL TRUE)
  # A second without a link under a running broadcast: logged once each way, and the client completes.
  add_test(NAME netns_link_flap COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/netns/link-flap --out ${CMAKE_BINARY_DIR}/link-flap)
  set_tests_properties(netns_link_flap PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 LABELS netns
                       ENVIRONMENT "MESHCAST_BIN_DIR=${CMAKE_BINARY_DIR}/bin;MESHCAST_TEST_DATA=${MESHCAST_TEST_DATA}")
  # An interface deleted and made again: the server opens its socket anew, the client joins anew, and completes.
  add_test(NAME netns_interface_remade
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/netns/interface-remade --out ${CMAKE_BINARY_DIR}/interface-remade)
  set_tests_properties(netns_interface_remade PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 180 LABELS netns
                       ENVIRONMENT "MESHCAST_BIN_DIR=${CMAKE_BINARY_DIR}/bin;MESHCAST_TEST_DATA=${MESHCAST_TEST_DATA}")
endif()

# The wire against proto/PROTOCOL.md: a decoder written from the document alone checks every rule on
# two cycles of meshcast-server in four settings and on meshcast-prep's .mcs; sanitizer build too.
if(NOT MESHCAST_FUZZ)
  add_test(NAME wire_conformance
           COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/proto/wire_conformance.py --bin ${CMAKE_BINARY_DIR}/bin
                   --data ${MESHCAST_TEST_DATA})
  set_tests_properties(wire_conformance PROPERTIES LABELS proto TIMEOUT 120)
endif()

# Deployment (issue 8): cmake --install into a prefix of the build, the installed units,
# sd_notify, and the docker files (compose config, lint, every command line with --check).
# The client's final snapshot on SIGTERM and SIGHUP is client_tests' StopSignalLoopbackTest.
if(NOT MESHCAST_FUZZ)
  set(deploy_check python3 ${CMAKE_CURRENT_SOURCE_DIR}/deploy/deploy_check.py --source ${PROJECT_SOURCE_DIR}
      --bin ${CMAKE_BINARY_DIR}/bin --data ${MESHCAST_TEST_DATA})
  add_test(NAME deploy_install COMMAND ${CMAKE_COMMAND} --install ${CMAKE_BINARY_DIR} --prefix ${CMAKE_BINARY_DIR}/deploy-prefix)
  add_test(NAME deploy_units COMMAND ${deploy_check} units --prefix ${CMAKE_BINARY_DIR}/deploy-prefix)
  add_test(NAME deploy_sd_notify COMMAND ${deploy_check} notify)
  add_test(NAME deploy_compose_config COMMAND docker-compose -f ${PROJECT_SOURCE_DIR}/docker/docker-compose.yml config -q)
  add_test(NAME deploy_dockerfile_lint
           COMMAND ${deploy_check} lint --linter ${PROJECT_SOURCE_DIR}/build/tools/node_modules/.bin/dockerfile-utils)
  add_test(NAME deploy_docker_commands COMMAND ${deploy_check} commands)
  # docker/check-build (run by hand) can replay every instruction of the build stage.
  add_test(NAME deploy_check_build_plan COMMAND bash ${PROJECT_SOURCE_DIR}/docker/check-build --plan)
  set_tests_properties(deploy_install deploy_units deploy_sd_notify deploy_compose_config deploy_dockerfile_lint
                       deploy_docker_commands deploy_check_build_plan PROPERTIES LABELS deploy TIMEOUT 120)
  set_tests_properties(deploy_install PROPERTIES FIXTURES_SETUP deploy_prefix)
  set_tests_properties(deploy_units PROPERTIES FIXTURES_REQUIRED deploy_prefix)
endif()
