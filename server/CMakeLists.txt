# Decomposition, the carousel schedule, the paced sender; meshcast-prep and meshcast-server.
meshcast_library(meshcast_server meshcast_common)
meshcast_executable(server meshcast_server)
meshcast_executable(prep meshcast_server)
# The check on a decomposition simulates a client's lossless rebuild (checked_decomposition.hpp).
target_link_libraries(meshcast-prep PRIVATE meshcast_client)
target_link_libraries(meshcast-server PRIVATE meshcast_client)
