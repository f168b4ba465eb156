#pragma once
/// The reports' drawing interface, so that every plot and table is drawn once for every
/// output (painter_canvas.hpp). Units are points, origin at the top left, y downwards;
/// text positions are baselines.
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
  /// UTF-8 text in the documents' typeface (documentFont).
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

/// Width of `utf8` in the documents' typeface at `size` points.
double textWidth(const std::string& utf8, double size, bool bold = false);

}  // namespace spacearm::render::detail
