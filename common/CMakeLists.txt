# Geometry and plumbing shared by server and client.
meshcast_library(meshcast_common meshcast_proto OpenMeshCore OpenMeshTools spdlog::spdlog
                 CLI11::CLI11 nlohmann_json::nlohmann_json meshcast_asio PkgConfig::SYSTEMD)
# meshcast-compare measures a snapshot against a reference mesh.
meshcast_executable(compare meshcast_common)
