#pragma once
/// A small PDF 1.4 writer: A4 pages of vector drawing with the standard Helvetica fonts
/// (WinAnsiEncoding), Flate-compressed content streams and RGB images.
#include "canvas.hpp"

#include <memory>
#include <string>
#include <vector>

namespace spacearm::render::detail {

class PdfDocument;

/// One page; drawing is in points from the top-left corner, like the SVG canvas.
class PdfPage : public Canvas {
 public:
  PdfPage(PdfDocument& doc, double width, double height) : doc_(doc), w_(width), h_(height) {}
  void polyline(const std::vector<Pt>& pts, const Stroke& s) override;
  void polygon(const std::vector<Pt>& pts, std::optional<std::uint32_t> fill, std::optional<Stroke> stroke) override;
  void circle(Pt c, double r, std::optional<std::uint32_t> fill, std::optional<Stroke> stroke) override;
  void text(Pt baseline, const std::string& utf8, double size, std::uint32_t colour, Align align = Align::Left,
            bool bold = false) override;
  void pushClip(double x, double y, double w, double h) override;
  void popClip() override;
  void image(double x, double y, double w, double h, const Image& im) override;
  double width() const { return w_; }
  double height() const { return h_; }
  const std::string& content() const { return ops_; }
  const std::vector<int>& images() const { return images_; }

 private:
  void setStroke(const Stroke& s);
  void setFill(std::uint32_t c);
  std::string P(Pt p) const;  ///< "x y" in PDF coordinates (y up)
  PdfDocument& doc_;
  double w_, h_;
  std::string ops_;
  std::vector<int> images_;  ///< indices into the document's images
  int clips_ = 0;
};

class PdfDocument {
 public:
  static constexpr double kA4Width = 595.28, kA4Height = 841.89;
  explicit PdfDocument(std::string title) : title_(std::move(title)) {}
  PdfPage& addPage(double width = kA4Width, double height = kA4Height);
  int pageCount() const { return static_cast<int>(pages_.size()); }
  PdfPage& page(int i) { return *pages_.at(i); }
  /// Registers an image (stored once as a Flate-compressed RGB XObject); returns its index.
  int addImage(const Image& im);
  /// The complete file.
  std::string bytes() const;

 private:
  struct StoredImage {
    int width, height;
    std::string deflated_rgb;
  };
  std::string title_;
  std::vector<std::unique_ptr<PdfPage>> pages_;
  std::vector<StoredImage> images_;
};

}  // namespace spacearm::render::detail
