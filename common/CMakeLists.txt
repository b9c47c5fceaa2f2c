# Geometry and plumbing shared by server and client.
meshcast_library(meshcast_common meshcast_proto OpenMeshCore OpenMeshTools spdlog::spdlog
                 CLI11::CLI11 nlohmann_json::nlohmann_json meshcast_asio PkgConfig::SYSTEMD
                 PkgConfig::SODIUM)
# The one file that needs the release number: a new version rebuilds it alone.
set_source_files_properties(version.cpp PROPERTIES COMPILE_DEFINITIONS MESHCAST_VERSION="${PROJECT_VERSION}")
# meshcast-compare measures a snapshot against a reference mesh.
meshcast_executable(compare meshcast_common)
# meshcast-keygen writes an Ed25519 key pair for --sign-key / --verify-key.
meshcast_executable(keygen meshcast_common)
