#pragma once
/// File and encoding helpers of the renderer and the report writer.
#include <string>
#include <vector>

namespace spacearm::render::detail {

/// A file written under a temporary name in its target folder; commit() renames it into
/// place, and the destructor removes it if it was never committed.
class PendingFile {
 public:
  /// Writes `contents` to a temporary file beside `path`. Throws InputError.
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

/// Writes a file atomically (temporary name, then rename). Throws InputError.
void writeAtomic(const std::string& path, const std::string& contents);
/// Makes sure `dir` exists (creating it and its parents) and can be written. Throws
/// InputError naming the folder. Returns the folders it created, deepest last.
std::vector<std::string> prepareOutputDir(const std::string& dir);
/// Throws InputError unless `dir` is a writable folder or could be created as one (its
/// nearest existing ancestor is a writable folder). Creates nothing.
void checkCreatableDir(const std::string& dir);
/// Throws InputError if a file could not be created at `path` (its folder is missing or
/// not writable, or `path` is a folder).
void checkWritableFile(const std::string& path);

std::string deflate(const std::string& data, int level = 9);
std::string inflate(const std::string& data);
std::string base64(const std::string& data);

}  // namespace spacearm::render::detail
