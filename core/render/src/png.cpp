// PNG encoding and decoding (8-bit, non-interlaced) with zlib; enough for snapshots, the
// report's images and the golden-image tests.
#include <spacearm/render/scene.hpp>

#include "files.hpp"

#include <zlib.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace spacearm::render {
namespace {

void put32(std::string& s, std::uint32_t v) {
  s += static_cast<char>((v >> 24) & 0xFF);
  s += static_cast<char>((v >> 16) & 0xFF);
  s += static_cast<char>((v >> 8) & 0xFF);
  s += static_cast<char>(v & 0xFF);
}

std::uint32_t get32(const std::string& s, std::size_t at) {
  return (static_cast<std::uint32_t>(static_cast<unsigned char>(s[at])) << 24) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(s[at + 1])) << 16) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(s[at + 2])) << 8) |
         static_cast<std::uint32_t>(static_cast<unsigned char>(s[at + 3]));
}

void chunk(std::string& out, const char* type, const std::string& data) {
  put32(out, static_cast<std::uint32_t>(data.size()));
  std::string body = std::string(type, 4) + data;
  out += body;
  put32(out, static_cast<std::uint32_t>(crc32(0L, reinterpret_cast<const Bytef*>(body.data()),
                                              static_cast<uInt>(body.size()))));
}

const char kSignature[8] = {'\x89', 'P', 'N', 'G', '\r', '\n', '\x1a', '\n'};

int paeth(int a, int b, int c) {
  const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  if (pa <= pb && pa <= pc) return a;
  return pb <= pc ? b : c;
}

}  // namespace

std::uint32_t Image::pixel(int x, int y) const {
  if (x < 0 || y < 0 || x >= width || y >= height) throw std::out_of_range("pixel outside the image");
  const std::uint8_t* p = &rgba[(static_cast<std::size_t>(y) * width + x) * 4];
  return (std::uint32_t(p[0]) << 24) | (std::uint32_t(p[1]) << 16) | (std::uint32_t(p[2]) << 8) | p[3];
}

std::string encodePng(const Image& image) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgba.size() != static_cast<std::size_t>(image.width) * image.height * 4)
    throw std::invalid_argument("encodePng: image size and pixel data disagree");
  const std::size_t stride = static_cast<std::size_t>(image.width) * 4;
  // Filter "Up" on every row but the first: cheap and compresses flat scenes well.
  std::string raw;
  raw.reserve((stride + 1) * image.height);
  for (int y = 0; y < image.height; ++y) {
    const std::uint8_t* row = &image.rgba[y * stride];
    if (y == 0) {
      raw += '\0';
      raw.append(reinterpret_cast<const char*>(row), stride);
    } else {
      raw += '\2';
      const std::uint8_t* up = row - stride;
      for (std::size_t i = 0; i < stride; ++i) raw += static_cast<char>(static_cast<std::uint8_t>(row[i] - up[i]));
    }
  }
  std::string out(kSignature, 8);
  std::string ihdr;
  put32(ihdr, static_cast<std::uint32_t>(image.width));
  put32(ihdr, static_cast<std::uint32_t>(image.height));
  ihdr += '\x08';  // bit depth
  ihdr += '\x06';  // colour type RGBA
  ihdr += '\0';    // compression
  ihdr += '\0';    // filter method
  ihdr += '\0';    // no interlace
  chunk(out, "IHDR", ihdr);
  chunk(out, "IDAT", detail::deflate(raw, 6));
  chunk(out, "IEND", "");
  return out;
}

Image decodePng(const std::string& data) {
  if (data.size() < 8 || data.compare(0, 8, std::string(kSignature, 8)) != 0) throw InputError("not a PNG file");
  std::size_t at = 8;
  int width = 0, height = 0, colour = -1;
  std::string idat;
  while (at + 12 <= data.size()) {
    const std::uint32_t len = get32(data, at);
    if (at + 12 + len > data.size()) throw InputError("truncated PNG file");
    const std::string type = data.substr(at + 4, 4);
    const std::string body = data.substr(at + 8, len);
    if (type == "IHDR") {
      if (len < 13) throw InputError("bad PNG header");
      width = static_cast<int>(get32(body, 0));
      height = static_cast<int>(get32(body, 4));
      const int depth = static_cast<unsigned char>(body[8]);
      colour = static_cast<unsigned char>(body[9]);
      if (depth != 8 || body[12] != 0 || (colour != 0 && colour != 2 && colour != 6))
        throw InputError("unsupported PNG (only 8-bit grey, RGB or RGBA, not interlaced)");
    } else if (type == "IDAT") {
      idat += body;
    } else if (type == "IEND") {
      break;
    }
    at += 12 + len;
  }
  if (width <= 0 || height <= 0 || colour < 0) throw InputError("PNG without a header");
  const int channels = colour == 6 ? 4 : colour == 2 ? 3 : 1;
  const std::size_t stride = static_cast<std::size_t>(width) * channels;
  const std::string raw = detail::inflate(idat);
  if (raw.size() < (stride + 1) * height) throw InputError("truncated PNG image data");
  std::vector<std::uint8_t> px(stride * height), zero(stride, 0);
  for (int y = 0; y < height; ++y) {
    const int filter = static_cast<unsigned char>(raw[y * (stride + 1)]);
    const auto* src = reinterpret_cast<const std::uint8_t*>(raw.data() + y * (stride + 1) + 1);
    std::uint8_t* row = &px[y * stride];
    const std::uint8_t* up = y > 0 ? row - stride : zero.data();
    for (std::size_t i = 0; i < stride; ++i) {
      const int a = i >= static_cast<std::size_t>(channels) ? row[i - channels] : 0;
      const int b = up[i];
      const int c = i >= static_cast<std::size_t>(channels) ? up[i - channels] : 0;
      int v = src[i];
      switch (filter) {
        case 0: break;
        case 1: v += a; break;
        case 2: v += b; break;
        case 3: v += (a + b) / 2; break;
        case 4: v += paeth(a, b, c); break;
        default: throw InputError("bad PNG row filter");
      }
      row[i] = static_cast<std::uint8_t>(v);
    }
  }
  Image im;
  im.width = width;
  im.height = height;
  im.rgba.resize(static_cast<std::size_t>(width) * height * 4);
  for (std::size_t i = 0, n = static_cast<std::size_t>(width) * height; i < n; ++i) {
    const std::uint8_t* s = &px[i * channels];
    std::uint8_t* d = &im.rgba[i * 4];
    if (channels == 1) {
      d[0] = d[1] = d[2] = s[0];
      d[3] = 255;
    } else {
      d[0] = s[0];
      d[1] = s[1];
      d[2] = s[2];
      d[3] = channels == 4 ? s[3] : 255;
    }
  }
  return im;
}

Image readPng(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read '" + path + "'");
  std::ostringstream ss;
  ss << in.rdbuf();
  return decodePng(ss.str());
}

void writePng(const Image& image, const std::string& path) { writeFileAtomic(path, encodePng(image)); }

}  // namespace spacearm::render
