#pragma once
/// Files written whole or not at all: under a temporary name in the target's folder,
/// flushed to the disk, then renamed into place. A crash, a full disk or a failed write
/// leaves the previous file (or none) under the final name, never a part of the new one.
#include <string>

namespace spacearm {

/// A file written under a temporary name beside its target; commit() renames it into
/// place, and the destructor removes it if it was never committed (so several files can
/// be made complete first and committed together).
class PendingFile {
 public:
  /// Writes and syncs `contents` to a temporary file beside `path`. Throws InputError
  /// naming `path` and the reason (nothing is left behind then).
  PendingFile(const std::string& path, const std::string& contents);
  ~PendingFile();
  PendingFile(PendingFile&&) noexcept;
  PendingFile(const PendingFile&) = delete;
  PendingFile& operator=(const PendingFile&) = delete;
  PendingFile& operator=(PendingFile&&) = delete;
  /// Renames the temporary file to its final name. Throws InputError.
  void commit();

 private:
  std::string path_, temp_;
  bool done_ = false;
};

/// Writes a file atomically (a PendingFile committed at once). Throws InputError.
void writeFileAtomic(const std::string& path, const std::string& contents);

/// Throws InputError unless `dir` is a writable folder or could be created as one (its
/// nearest existing ancestor is a writable folder), so that a long run is refused before
/// it starts rather than after. Creates nothing.
void checkCreatableDir(const std::string& dir);

}  // namespace spacearm
