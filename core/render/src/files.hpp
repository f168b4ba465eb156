#pragma once
/// File helpers of the renderer and the report writer.
#include <spacearm/files.hpp>

#include <string>
#include <vector>

namespace spacearm::render::detail {

/// Files are written whole or not at all (spacearm/files.hpp).
using spacearm::checkCreatableDir;
using spacearm::PendingFile;
using spacearm::writeFileAtomic;

/// Makes sure `dir` exists (creating it and its parents) and can be written. Throws
/// InputError naming the folder. Returns the folders it created, deepest last.
std::vector<std::string> prepareOutputDir(const std::string& dir);
/// Throws InputError if a file could not be created at `path` (its folder is missing or
/// not writable, or `path` is a folder).
void checkWritableFile(const std::string& path);


}  // namespace spacearm::render::detail
