#pragma once
/// A small vector-drawing interface with two back ends, SVG (for the HTML report) and PDF
/// pages (pdf.hpp), so that every plot and table of the report is drawn once. Units are
/// points, origin at the top left, y downwards; text positions are baselines.
#include <spacearm/render/scene.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace spacearm::render::detail {

struct Pt {
  double x = 0, y = 0;
};

enum class Align { Left, Centre, Right };

struct Stroke {
  std::uint32_t colour = 0x000000FF;  ///< 0xRRGGBBAA (alpha ignored)
  double width = 1.0;
  std::vector<double> dash;  ///< empty = solid
};

class Canvas {
 public:
  virtual ~Canvas() = default;
  virtual void polyline(const std::vector<Pt>& pts, const Stroke& s) = 0;
  /// A closed polygon, filled and/or stroked.
  virtual void polygon(const std::vector<Pt>& pts, std::optional<std::uint32_t> fill, std::optional<Stroke> stroke) = 0;
  virtual void circle(Pt c, double r, std::optional<std::uint32_t> fill, std::optional<Stroke> stroke) = 0;
  /// UTF-8 text; characters outside Latin-1 (and a few typographic ones) become '?'.
  virtual void text(Pt baseline, const std::string& utf8, double size, std::uint32_t colour,
                    Align align = Align::Left, bool bold = false) = 0;
  virtual void pushClip(double x, double y, double w, double h) = 0;
  virtual void popClip() = 0;
  /// An image scaled into the rectangle.
  virtual void image(double x, double y, double w, double h, const Image& im) = 0;

  void line(Pt a, Pt b, const Stroke& s) { polyline({a, b}, s); }
  void rect(double x, double y, double w, double h, std::optional<std::uint32_t> fill,
            std::optional<Stroke> stroke = std::nullopt) {
    polygon({{x, y}, {x + w, y}, {x + w, y + h}, {x, y + h}}, fill, stroke);
  }
};

/// Width of `utf8` in Helvetica (or Helvetica-Bold) at `size` points.
double textWidth(const std::string& utf8, double size, bool bold = false);
/// UTF-8 to the PDF's WinAnsiEncoding (cp1252); unmapped characters become '?'.
std::string toWinAnsi(const std::string& utf8);
/// Code points of UTF-8 text (invalid bytes give U+FFFD).
std::u32string decodeUtf8(const std::string& utf8);
/// Escapes &, <, >, " for XML and HTML.
std::string xmlEscape(const std::string& s);
/// "#rrggbb" of a 0xRRGGBBAA colour.
std::string cssColour(std::uint32_t c);

class SvgCanvas : public Canvas {
 public:
  SvgCanvas(double width, double height) : w_(width), h_(height) {}
  void polyline(const std::vector<Pt>& pts, const Stroke& s) override;
  void polygon(const std::vector<Pt>& pts, std::optional<std::uint32_t> fill, std::optional<Stroke> stroke) override;
  void circle(Pt c, double r, std::optional<std::uint32_t> fill, std::optional<Stroke> stroke) override;
  void text(Pt baseline, const std::string& utf8, double size, std::uint32_t colour, Align align = Align::Left,
            bool bold = false) override;
  void pushClip(double x, double y, double w, double h) override;
  void popClip() override;
  void image(double x, double y, double w, double h, const Image& im) override;
  /// The complete <svg> element (scales to its container's width).
  std::string str() const;

 private:
  double w_, h_;
  std::string body_, defs_;
  int clips_ = 0, open_ = 0;
};

/// Shortest decimal text for a coordinate (at most 2 decimals).
std::string num(double v);

}  // namespace spacearm::render::detail
