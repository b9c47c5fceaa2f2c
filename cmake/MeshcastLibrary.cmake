include(GNUInstallDirs)

# meshcast_library(NAME DIR DEPS...): a folder's sources (all *.cpp under it except
# the meshcast_*.cpp executables beside them) become one static library.
function(meshcast_library name)
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  list(FILTER sources EXCLUDE REGEX "/meshcast_[a-z_]+\\.cpp$")
  add_library(${name} STATIC ${sources})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${ARGN})
endfunction()

# meshcast_executable(TOOL LIB): meshcast_<tool>.cpp beside the library becomes build/bin/meshcast-<tool>.
function(meshcast_executable tool lib)
  string(REPLACE "-" "_" stem ${tool})
  add_executable(meshcast-${tool} ${CMAKE_CURRENT_SOURCE_DIR}/meshcast_${stem}.cpp)
  target_link_libraries(meshcast-${tool} PRIVATE ${lib})
  install(TARGETS meshcast-${tool} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endfunction()
