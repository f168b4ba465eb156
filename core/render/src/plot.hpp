#pragma once
/// Line plots for the report, drawn on any Canvas (vector output in SVG and PDF): nice
/// ticks, a light grid, a legend row, horizontal limit lines, equal aspect or a log axis.
#include "canvas.hpp"

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace spacearm::render::detail {

struct Series {
  std::vector<double> x, y;
  Stroke stroke;
  std::string label;  ///< empty: not in the legend
  bool markers = false;  ///< a dot at every point
};

struct HLine {
  double y = 0;
  Stroke stroke;
  std::string label;  ///< written at the right end of the line
};

struct PlotSpec {
  std::string title, xlabel, ylabel;
  std::vector<Series> series;
  std::vector<HLine> hlines;
  std::vector<double> vlines;  ///< light dashed markers, e.g. the reference's corners
  bool equal_aspect = false;
  bool log_y = false;
  bool log_x = false;
  std::optional<std::pair<double, double>> xrange, yrange;
  double y_padding = 0.05;  ///< fraction of the span added above and below
};

/// Draws the plot into the box (x, y, w, h) in points.
void drawPlot(Canvas& canvas, const PlotSpec& spec, double x, double y, double w, double h);

/// Ticks at round values covering [lo, hi] (about `target` of them, at least three).
std::vector<double> niceTicks(double lo, double hi, int target = 6);

}  // namespace spacearm::render::detail
