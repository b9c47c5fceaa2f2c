#include "client/snapshot_writer.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <vector>

#include "common/atomic_file.hpp"

namespace meshcast::client {
namespace {

namespace fs = std::filesystem;

bool has_deleted(const geometry::Mesh& mesh) {
  for (auto f : mesh.all_faces())
    if (mesh.status(f).deleted()) return true;
  for (auto v : mesh.all_vertices())
    if (mesh.status(v).deleted()) return true;
  return false;
}

std::string numbered_name(const std::string& model, std::uint64_t sequence, geometry::MeshFormat format) {
  char number[32];
  std::snprintf(number, sizeof number, "%06llu", static_cast<unsigned long long>(sequence));
  return model + "-" + number + "." + geometry::extension(format);
}

// The mesh into `temporary`, synced; nothing is left behind on failure.
bool write_temporary(const geometry::Mesh& mesh, const std::string& temporary, geometry::MeshFormat format,
                     std::string* error) {
  bool ok;
  if (has_deleted(mesh)) {
    geometry::Mesh copy = mesh;  // write_mesh needs a mesh without deleted elements
    copy.garbage_collection();
    ok = geometry::write_mesh(copy, temporary, format, error);
  } else {
    ok = geometry::write_mesh(mesh, temporary, format, error);
  }
  if (!ok || !common::sync_path(temporary, error)) {
    ::unlink(temporary.c_str());
    return false;
  }
  return true;
}

}  // namespace

bool write_mesh_atomically(const geometry::Mesh& mesh, const std::string& path, geometry::MeshFormat format,
                           std::string* error) {
  const std::string temporary = common::temporary_path(path);
  if (!write_temporary(mesh, temporary, format, error)) return false;
  if (!common::publish(temporary, path, error)) {
    ::unlink(temporary.c_str());
    return false;
  }
  return true;
}

std::string safe_model_name(std::string_view name) {
  std::string out;
  for (char c : name) {
    if (out.size() == 64) break;
    const bool plain = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' ||
                       c == '_' || c == '.';
    out.push_back(plain ? c : '_');
  }
  while (!out.empty() && out.front() == '.') out.erase(out.begin());
  return out.empty() ? std::string("model") : out;
}

SnapshotWriter::SnapshotWriter(std::string directory, geometry::MeshFormat format, std::size_t keep)
    : directory_(std::move(directory)), format_(format), keep_(keep) {}

std::string SnapshotWriter::latest_path(std::string_view model_name) const {
  return (fs::path(directory_) / (safe_model_name(model_name) + "-latest." + geometry::extension(format_))).string();
}

std::string SnapshotWriter::numbered_path(const std::string& model, std::uint64_t sequence) const {
  return (fs::path(directory_) / numbered_name(model, sequence, format_)).string();
}

std::vector<std::uint64_t>& SnapshotWriter::numbered(const std::string& model) {
  auto it = numbered_.find(model);
  if (it != numbered_.end()) return it->second;
  // What an earlier run left: the names this writer gives ("<model>-000042.<ext>"), not a
  // user's "<model>-2.<ext>", which --keep would count but never delete. A number this
  // large is no run's, and would wrap the next one round to earlier runs' names.
  constexpr std::uint64_t kLargest = 999'999'999'999;
  std::vector<std::uint64_t> found;
  std::error_code ec;
  const std::string prefix = model + "-";
  const std::string suffix = std::string(".") + geometry::extension(format_);
  for (const auto& entry : fs::directory_iterator(directory_, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.size() <= prefix.size() + suffix.size() || name.compare(0, prefix.size(), prefix) != 0 ||
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0)
      continue;
    const char* first = name.data() + prefix.size();
    const char* last = name.data() + name.size() - suffix.size();
    std::uint64_t value = 0;
    const auto [end, err] = std::from_chars(first, last, value);
    if (err == std::errc() && end == last && value <= kLargest && numbered_name(model, value, format_) == name)
      found.push_back(value);
  }
  std::sort(found.begin(), found.end());
  return numbered_.emplace(model, std::move(found)).first->second;
}

std::optional<SnapshotWriter::Written> SnapshotWriter::write(const geometry::Mesh& mesh, std::string_view model_name,
                                                             std::string* error) {
  std::error_code ec;
  fs::create_directories(directory_, ec);
  if (ec) {
    if (error) *error = directory_ + ": " + ec.message();
    return std::nullopt;
  }
  const std::string model = safe_model_name(model_name);
  auto& numbered_files = numbered(model);
  const std::uint64_t sequence = numbered_files.empty() ? 1 : numbered_files.back() + 1;
  const std::string path = numbered_path(model, sequence);
  const std::string latest = latest_path(model);
  const std::string temporary = common::temporary_path(path);

  if (!write_temporary(mesh, temporary, format_, error)) return std::nullopt;
  // One file, two names: the numbered one and, through a hard link renamed into
  // place, the stable latest one; readers of either see a complete file.
  const std::string latest_temporary = common::temporary_path(latest);
  ::unlink(latest_temporary.c_str());
  const bool linked = ::link(temporary.c_str(), latest_temporary.c_str()) == 0;
  if (!common::publish(temporary, path, error)) {
    ::unlink(temporary.c_str());
    if (linked) ::unlink(latest_temporary.c_str());
    return std::nullopt;
  }
  // The numbered file is there from now on, whatever happens to the latest one.
  ++written_;
  numbered_files.push_back(sequence);
  // With keep 0 every file stays, and only the last number is remembered.
  const std::size_t stay = std::max<std::size_t>(keep_, 1);
  if (numbered_files.size() > stay) {
    const auto gone = numbered_files.end() - static_cast<std::ptrdiff_t>(stay);
    for (auto it = numbered_files.begin(); it != gone; ++it)
      if (keep_ > 0 && ::unlink(numbered_path(model, *it).c_str()) == 0) ++removed_;
    numbered_files.erase(numbered_files.begin(), gone);
  }
  Written out{path, {}};
  if (!linked) {
    // No hard links on this file system: copy, then publish the copy.
    fs::copy_file(path, latest_temporary, fs::copy_options::overwrite_existing, ec);
    if (ec) out.latest_error = latest_temporary + ": " + ec.message();
  }
  if (out.latest_error.empty() && common::publish(latest_temporary, latest, &out.latest_error)) return out;
  ::unlink(latest_temporary.c_str());
  return out;
}

}  // namespace meshcast::client
