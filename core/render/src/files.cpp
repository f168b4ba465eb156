#include "files.hpp"

#include <spacearm/scenario.hpp>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <unistd.h>

namespace fs = std::filesystem;

namespace spacearm::render::detail {

std::vector<std::string> prepareOutputDir(const std::string& dir) {
  if (dir.empty()) throw InputError("output folder is empty");
  std::vector<std::string> created;
  fs::path p = fs::absolute(dir);
  std::vector<fs::path> missing;
  for (fs::path q = p; !q.empty(); q = q.parent_path()) {
    std::error_code ec;
    if (fs::exists(q, ec)) break;
    missing.push_back(q);
    if (q == q.parent_path()) break;
  }
  for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
    std::error_code ec;
    if (!fs::create_directory(*it, ec) && ec) {
      for (auto c = created.rbegin(); c != created.rend(); ++c) fs::remove(*c, ec);
      throw InputError("cannot create output folder '" + dir + "': " + ec.message());
    }
    created.push_back(it->string());
  }
  if (!fs::is_directory(p)) throw InputError("output folder '" + dir + "' is not a folder");
  if (::access(p.c_str(), W_OK | X_OK) != 0)
    throw InputError("output folder '" + dir + "' is not writable: " + std::strerror(errno));
  return created;
}

void checkWritableFile(const std::string& path) {
  if (path.empty()) throw InputError("output path is empty");
  fs::path p(path);
  if (fs::is_directory(p)) throw InputError("cannot write '" + path + "': it is a folder");
  fs::path parent = p.parent_path();
  if (parent.empty()) parent = ".";
  if (!fs::is_directory(parent)) throw InputError("cannot write '" + path + "': folder '" + parent.string() + "' does not exist");
  if (::access(parent.c_str(), W_OK | X_OK) != 0)
    throw InputError("cannot write '" + path + "': folder '" + parent.string() + "' is not writable");
}

}  // namespace spacearm::render::detail
