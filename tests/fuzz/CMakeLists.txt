# libFuzzer targets: fuzz_<name>.cpp -> build/bin/fuzz-<name> (clang, MESHCAST_FUZZ=ON).
# The seed-corpus tool is built in every configuration; it writes the starting corpora.
add_executable(seed-corpus seed_corpus.cpp)
target_link_libraries(seed-corpus PRIVATE meshcast_proto)

if(NOT MESHCAST_FUZZ)
  return()
endif()
file(GLOB targets CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(source ${targets})
  get_filename_component(stem ${source} NAME_WE)
  string(REPLACE "fuzz_" "fuzz-" name ${stem})
  add_executable(${name} ${source})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE meshcast_client meshcast_server)
endforeach()
