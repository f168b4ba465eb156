#pragma once
/// Off-screen drawing of the scene: satellite body and solar panels, links and
/// joints, the end effector and its trace, the reference path, obstacles, the reachable
/// annulus and the NMPC's predicted path. The CLI's snapshots, the reports and the GUI's
/// scene view all draw through this one renderer (OSMesa, no display, no GPU).
#include <spacearm/model.hpp>
#include <spacearm/reach.hpp>
#include <spacearm/render/scene3d.hpp>
#include <spacearm/scenario.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace spacearm::render {

/// What to draw: one configuration of the system and the paths around it (inertial frame, m).
struct SceneContent {
  SystemParams system;
  VectorXd q;                        ///< generalized positions (size nv)
  std::vector<Vector2d> trace;       ///< end-effector path so far
  std::vector<Vector2d> reference;   ///< reference path
  std::vector<Vector2d> predicted;   ///< NMPC predicted end-effector path
  std::vector<Obstacle> obstacles;
  std::optional<Reach> reach;        ///< reachable annulus, drawn faintly
  /// A second run's trace in the overlay colour (e.g. MSAC against NMPC).
  std::vector<Vector2d> trace_overlay;
};

/// The window of the inertial plane shown: centre and width in metres (the height follows
/// from the image's aspect ratio, equal scale on both axes).
struct View {
  Vector2d centre = Vector2d(0.6, 0.2);
  double width_m = 3.0;
};
/// A view that frames the satellite, the arm's reach and the paths with a margin.
View fitView(const SceneContent& content, int width_px, int height_px);

/// 8-bit RGBA, top row first (already flipped from OpenGL's bottom-up rows).
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;
  std::uint32_t pixel(int x, int y) const;  ///< 0xRRGGBBAA
};

/// The colours of every view: the scene (snapshots, reports, the studio) and the runs (the
/// studio's lanes and live plots, the reports' plots and tables). Run colours read on the
/// scene's dark background and on white paper alike; the first two are the scene's traces.
struct Palette {
  static constexpr std::uint32_t background = 0x10141CFF;
  static constexpr std::uint32_t satellite = 0xB8BEC8FF;
  static constexpr std::uint32_t panel = 0x2F5FA8FF;
  static constexpr std::uint32_t link = 0xF2A33AFF;
  static constexpr std::uint32_t joint = 0xFFFFFFFF;
  static constexpr std::uint32_t end_effector = 0xFF4D4DFF;
  static constexpr std::uint32_t runs[8] = {0x2E9FE6FF, 0xE0529CFF, 0xE67E22FF, 0x9B6BDFFF,
                                            0x17A2B8FF, 0xC49A2CFF, 0x8A94A6FF, 0xA8B820FF};
  static constexpr std::uint32_t run(int i) { return runs[(i % 8 + 8) % 8]; }
  static constexpr std::uint32_t trace = runs[0];
  static constexpr std::uint32_t trace_overlay = runs[1];
  static constexpr std::uint32_t reference = 0x7CFC8AFF;
  static constexpr std::uint32_t predicted = 0xFFF06AFF;
  static constexpr std::uint32_t obstacle = 0xC0392BFF;
  static constexpr std::uint32_t reach = 0x2A3340FF;
};

/// Where a point of the inertial plane lands in an image of the given size: x to the right,
/// y downwards from the top-left corner, in pixels (pixel (i, j) covers [i, i+1) x [j, j+1)).
Vector2d worldToPixel(const View& view, int width_px, int height_px, const Vector2d& p);
/// The inverse of worldToPixel.
Vector2d pixelToWorld(const View& view, int width_px, int height_px, const Vector2d& px);

/// Colour of the faint metric grid behind the scene.
constexpr std::uint32_t kGridColour = 0x1A212CFF;

/// Optional extras drawn over the scene (text in the documents' typeface, any Unicode).
struct Decorations {
  bool grid = true;       ///< faint grid at a round spacing
  bool scale_bar = true;  ///< bottom-left bar of a round length, labelled
  std::string caption;    ///< top-left line, e.g. "NMPC  t = 5.00 s"
  struct LegendEntry {
    std::uint32_t colour;
    std::string label;
  };
  std::vector<LegendEntry> legend;  ///< top-right swatches
  /// The text scale (1: capitals about 7 pixels tall); 0 picks one from the image size.
  int text_scale = 0;
};

/// An OSMesa context of fixed size. Not thread-safe: one per thread.
class OffscreenRenderer {
 public:
  /// Throws InputError for a non-positive or too large size, std::runtime_error if
  /// OSMesa cannot make a context.
  OffscreenRenderer(int width_px, int height_px);
  ~OffscreenRenderer();
  Image render(const SceneContent& content, const View& view);
  /// The same scene with a grid, a scale bar, a caption or a legend on top.
  Image render(const SceneContent& content, const View& view, const Decorations& decorations);
  /// A spatial system's 3-D scene (scene3d.hpp), lit, with a depth buffer; the grid and
  /// scale bar of the decorations do not apply.
  Image render(const SpatialSceneContent& content, const OrbitView& view, const Decorations& decorations);
  int width() const;
  int height() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Writes a PNG (atomically: temporary name, then rename). Throws InputError on I/O failure.
void writePng(const Image& image, const std::string& path);
/// Encodes a PNG in memory (for reports that embed images).
std::string encodePng(const Image& image);
/// Decodes a PNG (any PNG Qt reads). Throws InputError if the data is not one.
Image decodePng(const std::string& data);
/// Reads and decodes a PNG file. Throws InputError.
Image readPng(const std::string& path);

}  // namespace spacearm::render
