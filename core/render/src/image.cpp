// Images: pixels, and PNG through QImage.
#include <spacearm/render/scene.hpp>

#include "files.hpp"
#include "painter_canvas.hpp"

#include <QBuffer>
#include <QImage>

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace spacearm::render {

std::uint32_t Image::pixel(int x, int y) const {
  if (x < 0 || y < 0 || x >= width || y >= height) throw std::out_of_range("pixel outside the image");
  const std::uint8_t* p = &rgba[(static_cast<std::size_t>(y) * width + x) * 4];
  return (std::uint32_t(p[0]) << 24) | (std::uint32_t(p[1]) << 16) | (std::uint32_t(p[2]) << 8) | p[3];
}

std::string encodePng(const Image& image) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgba.size() != static_cast<std::size_t>(image.width) * image.height * 4)
    throw std::invalid_argument("encodePng: image size and pixel data disagree");
  QByteArray bytes;
  QBuffer buffer(&bytes);
  buffer.open(QIODevice::WriteOnly);
  if (!detail::toQImage(image).save(&buffer, "PNG")) throw std::runtime_error("encodePng: Qt could not encode the image");
  return bytes.toStdString();
}

Image decodePng(const std::string& data) {
  QImage q;
  if (!q.loadFromData(reinterpret_cast<const uchar*>(data.data()), static_cast<int>(data.size()), "PNG") || q.isNull())
    throw InputError("not a PNG image that can be read");
  return detail::fromQImage(q);
}

Image readPng(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read '" + path + "'");
  std::ostringstream ss;
  ss << in.rdbuf();
  try {
    return decodePng(ss.str());
  } catch (const InputError& e) {
    throw InputError("'" + path + "': " + e.what());
  }
}

void writePng(const Image& image, const std::string& path) { writeFileAtomic(path, encodePng(image)); }

}  // namespace spacearm::render
