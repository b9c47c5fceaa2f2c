# Session state machine, rebuild engine, snapshots; meshcast-client and meshcast-sim.
meshcast_library(meshcast_client meshcast_common)
