#include "files.hpp"

#include <spacearm/scenario.hpp>

#include <zlib.h>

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

std::string deflate(const std::string& data, int level) {
  uLongf size = compressBound(static_cast<uLong>(data.size()));
  std::string out(size, '\0');
  if (compress2(reinterpret_cast<Bytef*>(out.data()), &size, reinterpret_cast<const Bytef*>(data.data()),
                static_cast<uLong>(data.size()), level) != Z_OK)
    throw std::runtime_error("zlib compression failed");
  out.resize(size);
  return out;
}

std::string inflate(const std::string& data) {
  z_stream zs{};
  if (inflateInit(&zs) != Z_OK) throw std::runtime_error("zlib init failed");
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  zs.avail_in = static_cast<uInt>(data.size());
  std::string out;
  char buf[65536];
  int rc = Z_OK;
  while (rc == Z_OK) {
    zs.next_out = reinterpret_cast<Bytef*>(buf);
    zs.avail_out = sizeof buf;
    rc = ::inflate(&zs, Z_NO_FLUSH);
    out.append(buf, sizeof buf - zs.avail_out);
    if (rc == Z_BUF_ERROR && zs.avail_in == 0) break;
  }
  inflateEnd(&zs);
  if (rc != Z_STREAM_END) throw InputError("corrupt compressed data");
  return out;
}

std::string base64(const std::string& data) {
  static const char* digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((data.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < data.size(); i += 3) {
    unsigned v = (static_cast<unsigned char>(data[i]) << 16) | (static_cast<unsigned char>(data[i + 1]) << 8) |
                 static_cast<unsigned char>(data[i + 2]);
    out += digits[(v >> 18) & 63];
    out += digits[(v >> 12) & 63];
    out += digits[(v >> 6) & 63];
    out += digits[v & 63];
  }
  if (i < data.size()) {
    unsigned v = static_cast<unsigned char>(data[i]) << 16;
    if (i + 1 < data.size()) v |= static_cast<unsigned char>(data[i + 1]) << 8;
    out += digits[(v >> 18) & 63];
    out += digits[(v >> 12) & 63];
    out += i + 1 < data.size() ? digits[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

}  // namespace spacearm::render::detail
