# Decomposition, the carousel schedule, the paced sender; meshcast-prep and meshcast-server.
meshcast_library(meshcast_server meshcast_common)
meshcast_executable(server meshcast_server)
meshcast_executable(prep meshcast_server)
