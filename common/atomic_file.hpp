// Files that readers never see half-written: write to a temporary name in the same
// directory, fsync it, rename it into place, fsync the directory. Snapshots, status and
// metrics files, and meshcast-prep's stream files are all written this way (meshcast-server's
// metrics without the fsyncs: Durability::renamed below).
#pragma once

#include <chrono>
#include <cstddef>
#include <string>
#include <string_view>

namespace meshcast::common {

// The temporary name beside `path` that publish() expects: ".<name>.tmp" (hidden).
std::string temporary_path(const std::string& path);

// fsync(2) the file or directory at `path`.
bool sync_path(const std::string& path, std::string* error);

// Makes the finished, closed file at `temporary` durable and renames it to `path`.
bool publish(const std::string& temporary, const std::string& path, std::string* error);

// What keeps write_file_atomically (or publish) from creating `path`, checked before the work
// that makes its content: "" if `path` could be written, else why not ("no such folder: DIR",
// "cannot write in DIR", "a folder, not a file", "PATH is not a regular file ...").
std::string unwritable_file(const std::string& path);

// Whether writing `b` would write `a`, however either is spelt ("s.json", "./s.json", a link),
// whether they exist yet or not.
bool same_file(const std::string& a, const std::string& b);

// How write_file_atomically ends. synced: fsync the file, rename, fsync the directory, so the
// new content survives a crash. renamed: rename only; readers still never see half a file,
// and the call never waits for the disk (meshcast-server's metrics, rewritten every second
// on the thread that paces the datagrams: an fsync there took up to 17 ms).
enum class Durability { synced, renamed };

// `content` into `path` (mode 0644), atomically: a hidden temporary file of a unique name
// beside it (".<name>.tmp-XXXXXX", so two writers of one path never share one), then as
// `durability` says. On failure `path` is as it was and no temporary file is left.
bool write_file_atomically(const std::string& path, std::string_view content, std::string* error,
                           Durability durability = Durability::synced);

// Removes write_file_atomically's temporaries beside `path` that were last written more than
// `min_age` ago: what a writer killed mid-write (SIGKILL, power loss) left, one per kill. A
// live writer's temporary exists for milliseconds, so the age keeps it safe. Returns how many.
std::size_t remove_stale_temporaries(const std::string& path, std::chrono::seconds min_age = std::chrono::seconds(60));

}  // namespace meshcast::common
