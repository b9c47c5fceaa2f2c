# Session state machine, rebuild engine, snapshots; meshcast-client and meshcast-sim.
meshcast_library(meshcast_client meshcast_common)
# meshcast-sim replays the server side too: the carousel and the decomposer.
meshcast_executable(sim meshcast_client)
target_link_libraries(meshcast-sim PRIVATE meshcast_server)
meshcast_executable(client meshcast_client)
