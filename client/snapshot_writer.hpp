// Writes the client's current mesh as snapshot files that are never seen half-written:
// <dir>/<model>-<seq>.<ext> and a stable <dir>/<model>-latest.<ext>, both complete files.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/mesh.hpp"
#include "common/mesh_io.hpp"

namespace meshcast::client {

// A model name from the network made safe as a file name: [A-Za-z0-9._-] kept, anything
// else '_', no leading dot, at most 64 characters, "model" if nothing is left.
std::string safe_model_name(std::string_view name);

// `mesh` (deleted elements allowed) into `path` through a synced temporary file and a rename.
bool write_mesh_atomically(const geometry::Mesh& mesh, const std::string& path, geometry::MeshFormat format,
                           std::string* error);

// Numbers snapshots per model, continuing after the highest already in the directory,
// so that a restarted client never overwrites an earlier run's snapshots. Keeps the newest
// `keep` numbered files per model (0: all), an earlier run's included, so that a client
// that runs for months does not fill its disk.
class SnapshotWriter {
 public:
  // A numbered file written, complete and counted; the latest name may still lag behind it
  // (a folder in its way, or no room for its copy where there are no hard links).
  struct Written {
    std::string path;
    std::string latest_error;  // why the latest name still holds an older file; "" if it is this one
  };

  SnapshotWriter(std::string directory, geometry::MeshFormat format, std::size_t keep = 0);

  // The numbered file; nullopt with *error set if even that failed (nothing is left behind
  // but the previous snapshots).
  std::optional<Written> write(const geometry::Mesh& mesh, std::string_view model_name, std::string* error);

  std::string latest_path(std::string_view model_name) const;
  const std::string& directory() const { return directory_; }
  geometry::MeshFormat format() const { return format_; }
  std::uint64_t written() const { return written_; }
  std::uint64_t removed() const { return removed_; }  // old numbered files deleted to keep `keep`

 private:
  // The model's numbered files, oldest first: those on disk when first asked, then each written.
  std::vector<std::uint64_t>& numbered(const std::string& model);
  std::string numbered_path(const std::string& model, std::uint64_t sequence) const;

  std::string directory_;
  geometry::MeshFormat format_;
  std::size_t keep_;
  std::map<std::string, std::vector<std::uint64_t>> numbered_;  // per safe model name; at most keep each
  std::uint64_t written_ = 0, removed_ = 0;
};

}  // namespace meshcast::client
