#include <spacearm/files.hpp>
#include <spacearm/scenario.hpp>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <sys/stat.h>
#include <unistd.h>

namespace fs = std::filesystem;

namespace spacearm {
namespace {

std::string tempName(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  const fs::path p(path);
  const std::string name =
      "." + p.filename().string() + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
  return (p.parent_path() / name).string();
}

}  // namespace

PendingFile::PendingFile(const std::string& path, const std::string& contents) : path_(path), temp_(tempName(path)) {
  if (path.empty()) throw InputError("output path is empty");
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw InputError("cannot write '" + path + "': it is a folder");
  const int fd = ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) throw InputError("cannot write '" + path + "': " + std::strerror(errno));
  // Every byte, then the disk, then the close: each can fail (a full disk shows as any).
  int error = 0;
  for (size_t done = 0; done < contents.size() && !error;) {
    const ssize_t n = ::write(fd, contents.data() + done, contents.size() - done);
    if (n > 0) done += static_cast<size_t>(n);
    else if (n < 0 && errno == EINTR) continue;
    else error = n < 0 ? errno : EIO;
  }
  if (!error && ::fsync(fd) != 0) error = errno;
  if (::close(fd) != 0 && !error) error = errno;
  if (error) {
    ::unlink(temp_.c_str());
    done_ = true;
    throw InputError("cannot write '" + path + "': " + std::strerror(error));
  }
}

PendingFile::PendingFile(PendingFile&& o) noexcept : path_(std::move(o.path_)), temp_(std::move(o.temp_)), done_(o.done_) {
  o.done_ = true;
}

PendingFile::~PendingFile() {
  if (!done_) ::unlink(temp_.c_str());
}

void PendingFile::commit() {
  if (done_) return;
  done_ = true;
  if (std::rename(temp_.c_str(), path_.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(temp_.c_str());
    throw InputError("cannot write '" + path_ + "': " + why);
  }
}

void writeFileAtomic(const std::string& path, const std::string& contents) {
  PendingFile f(path, contents);
  f.commit();
}

void checkCreatableDir(const std::string& dir) {
  if (dir.empty()) throw InputError("output folder is empty");
  fs::path p = fs::absolute(dir);
  std::error_code ec;
  while (!fs::exists(p, ec)) {
    if (p == p.parent_path()) break;
    p = p.parent_path();
  }
  if (!fs::is_directory(p))
    throw InputError("cannot create output folder '" + dir + "': '" + p.string() + "' is not a folder");
  if (::access(p.c_str(), W_OK | X_OK) != 0)
    throw InputError("cannot create output folder '" + dir + "': '" + p.string() + "' is not writable");
}

}  // namespace spacearm
