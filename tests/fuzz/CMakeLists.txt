# libFuzzer targets (clang, MESHCAST_FUZZ=ON): meshcast_fuzzer(NAME LIBS...) builds
# fuzz_<name>.cpp into build/bin/fuzz-<name>. The seed-corpus tool is built in every
# configuration; it writes the starting corpora from real encodings.
add_executable(seed-corpus seed_corpus.cpp)
target_link_libraries(seed-corpus PRIVATE meshcast_proto)

function(meshcast_fuzzer name)
  if(NOT MESHCAST_FUZZ)
    return()
  endif()
  add_executable(fuzz-${name} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${name}.cpp)
  target_link_options(fuzz-${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz-${name} PRIVATE ${ARGN})
endfunction()

meshcast_fuzzer(packet meshcast_proto)
meshcast_fuzzer(stream_file meshcast_proto)
meshcast_fuzzer(session meshcast_client meshcast_server)
meshcast_fuzzer(signed_session meshcast_client meshcast_server)
meshcast_fuzzer(engine meshcast_client)
meshcast_fuzzer(mesh_file meshcast_common)
