#pragma once
/// The reports' Canvas on a QPainter, so that one drawing reaches every output through
/// Qt's back ends: the PDF (QPdfWriter, fonts embedded), the HTML's inline SVG
/// (QSvgGenerator) and raster images (QImage, also PNG). Every device is set to 72 dots
/// per inch, so a unit is a point and a font's point size is its size in units.
#include "canvas.hpp"

#include <QColor>
#include <QFont>
#include <QImage>

#include <functional>
#include <string>

class QPainter;

namespace spacearm::render::detail {

/// Qt's fonts need a QGuiApplication: makes one on the offscreen platform when the process
/// has none (the command line, the tests). Call it on the main thread before drawing text.
void ensureGuiApplication();

/// The documents' typeface (DejaVu Sans Condensed, which covers the Greek letters, ᵀ and
/// ⁻¹ the reports write) at `size` points.
QFont documentFont(double size, bool bold = false);

class PainterCanvas : public Canvas {
 public:
  explicit PainterCanvas(QPainter& painter) : p_(painter) {}
  void polyline(const std::vector<Pt>& pts, const Stroke& s) override;
  void polygon(const std::vector<Pt>& pts, std::optional<std::uint32_t> fill, std::optional<Stroke> stroke) override;
  void circle(Pt c, double r, std::optional<std::uint32_t> fill, std::optional<Stroke> stroke) override;
  void text(Pt baseline, const std::string& utf8, double size, std::uint32_t colour, Align align = Align::Left,
            bool bold = false) override;
  void pushClip(double x, double y, double w, double h) override;
  void popClip() override;
  void image(double x, double y, double w, double h, const Image& im) override;

 private:
  QPainter& p_;
  int saved_ = 0;
};

/// A Canvas that draws nothing (a layout pass that only counts pages).
class NullCanvas : public Canvas {
 public:
  void polyline(const std::vector<Pt>&, const Stroke&) override {}
  void polygon(const std::vector<Pt>&, std::optional<std::uint32_t>, std::optional<Stroke>) override {}
  void circle(Pt, double, std::optional<std::uint32_t>, std::optional<Stroke>) override {}
  void text(Pt, const std::string&, double, std::uint32_t, Align, bool) override {}
  void pushClip(double, double, double, double) override {}
  void popClip() override {}
  void image(double, double, double, double, const Image&) override {}
};

/// 0xRRGGBBAA as a QColor.
QColor colourOf(std::uint32_t rgba);
/// 72 dots per inch: a font's point size is then its size in the image's pixels.
void setDocumentResolution(QImage& image);

/// A copy of the image as a QImage (RGBA, 72 dpi) and back.
QImage toQImage(const Image& im);
Image fromQImage(const QImage& q);

/// An inline <svg> element (width 100 % of its container) of a w × h point drawing titled
/// `title`. `id_prefix` keeps the SVG's clip-path ids apart from other SVGs on the page.
std::string svgOf(double w, double h, const std::string& title, const std::string& id_prefix,
                  const std::function<void(Canvas&)>& draw);

}  // namespace spacearm::render::detail
