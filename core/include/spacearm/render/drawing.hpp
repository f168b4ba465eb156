#pragma once
/// The scene as a list of shapes, built once and drawn by every view: the off-screen
/// renderer rasterises it (snapshots, reports, the studio's live view) and the studio
/// paints it with QPainter (the trajectory designer, and the live view when OpenGL is not
/// available). Coordinates are pixels of a w × h image of a View (x right, y down); colours
/// are 0xRRGGBBAA. No OpenGL and no Qt here.
#include <spacearm/render/scene.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace spacearm::render {

struct Shape {
  enum class Kind {
    Triangle,  ///< points: three corners
    Convex,    ///< a filled convex polygon
    Segment,   ///< points: two ends; a band of `width` with square ends
    Polyline,  ///< a line of `width`, round joins and caps when `round`
    Dashed,    ///< a polyline of `width` in dashes of `dash` with gaps of `gap`, along the path
    Disc,      ///< points: the centre; `radius`
    Ring,      ///< points: the centre; between `inner` and `radius`
  };
  Kind kind = Kind::Convex;
  std::vector<Vector2d> points;
  std::uint32_t colour = 0xFFFFFFFF;
  double width = 1, radius = 0, inner = 0, dash = 0, gap = 0;
  bool round = true;
};

/// Text placed in the scene (the scale bar's length): its bottom centre, in pixels.
struct SceneLabel {
  Vector2d bottom_centre = Vector2d::Zero();
  std::string text;
  std::uint32_t colour = 0xFFFFFFFF;
};

class Drawing {
 public:
  void triangle(const Vector2d& a, const Vector2d& b, const Vector2d& c, std::uint32_t colour);
  void quad(const Vector2d& a, const Vector2d& b, const Vector2d& c, const Vector2d& d, std::uint32_t colour) {
    convex({a, b, c, d}, colour);
  }
  void convex(std::vector<Vector2d> pts, std::uint32_t colour);
  void segment(const Vector2d& a, const Vector2d& b, double width, std::uint32_t colour);
  void polyline(std::vector<Vector2d> pts, double width, std::uint32_t colour, bool round = true);
  void dashed(std::vector<Vector2d> pts, double width, double dash, double gap, std::uint32_t colour);
  void disc(const Vector2d& c, double r, std::uint32_t colour);
  void ring(const Vector2d& c, double r_in, double r_out, std::uint32_t colour);
  void label(const Vector2d& bottom_centre, std::string text, std::uint32_t colour) {
    labels.push_back({bottom_centre, std::move(text), colour});
  }

  std::vector<Shape> shapes;  ///< in drawing order
  std::vector<SceneLabel> labels;

 private:
  Shape& add(Shape::Kind kind, std::vector<Vector2d> points, std::uint32_t colour);
};

/// What of the scene to draw besides the system and the paths.
struct SceneLayers {
  bool grid = true;       ///< a faint metric grid at a round spacing
  bool scale_bar = true;  ///< a bar of a round length at the bottom left, with its label
};

/// Every shape of the scene seen through `view` in a w × h pixel image, back to front: the
/// grid, the reachable annulus, obstacles, the reference (dashed), the traces, the NMPC's
/// prediction, the satellite, the arm and the scale bar. Throws std::invalid_argument for
/// a configuration of the wrong size or a view without a positive width.
Drawing sceneDrawing(const SceneContent& content, const View& view, int width_px, int height_px,
                     const SceneLayers& layers = {});
/// The satellite and the arm alone, in configuration q.
Drawing systemDrawing(const SystemParams& system, const VectorXd& q, const View& view, int width_px, int height_px);

/// The corners of the satellite's body and solar panels in the satellite frame [m]: the
/// one satellite every view draws and frames.
std::vector<Vector2d> satelliteOutline(const SystemParams& system);

}  // namespace spacearm::render
