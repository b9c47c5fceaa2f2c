# The wire format: the standard library and ISA-L's CRC32C only.
meshcast_library(meshcast_proto PkgConfig::ISAL)
