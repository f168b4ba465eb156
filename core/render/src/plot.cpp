#include "plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace spacearm::render::detail {
namespace {

constexpr std::uint32_t kText = 0x222222FF, kMuted = 0x666666FF, kGrid = 0xE4E6EAFF, kAxis = 0x888888FF;

double niceNumber(double x, bool round) {
  const double e = std::floor(std::log10(x)), f = x / std::pow(10.0, e);
  double nf;
  if (round)
    nf = f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10;
  else
    nf = f <= 1 ? 1 : f <= 2 ? 2 : f <= 5 ? 5 : 10;
  return nf * std::pow(10.0, e);
}

std::string tickLabel(double v, double step) {
  if (std::abs(v) < 1e-12 * std::max(1.0, step)) v = 0;
  const int decimals = std::max(0, static_cast<int>(std::ceil(-std::log10(step) - 1e-9)));
  char buf[48];
  if (std::abs(v) >= 1e5 || (v != 0 && std::abs(v) < 1e-4))
    std::snprintf(buf, sizeof buf, "%.2g", v);
  else
    std::snprintf(buf, sizeof buf, "%.*f", std::min(decimals, 6), v);
  std::string s = buf;
  if (s.size() > 1 && s[0] == '-') s = "\xE2\x88\x92" + s.substr(1);  // typographic minus (maps to '-')
  return s;
}

std::string logLabel(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

std::vector<double> niceTicks(double lo, double hi, int target) {
  if (!(hi > lo)) return {lo};
  const double step = niceNumber((hi - lo) / std::max(1, target - 1), true);
  std::vector<double> t;
  for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + 1e-9 * step; v += step) t.push_back(v);
  // A round step can leave a single tick on a short axis (±3 N m with a step of 5): an axis
  // needs at least three to be read.
  if (t.size() < 3 && target < 64) return niceTicks(lo, hi, target + 1);
  return t;
}

void drawPlot(Canvas& c, const PlotSpec& spec, double x, double y, double w, double h) {
  // Layout: title, legend row, the axis label above the plot area, ticks left and below.
  double top = y;
  if (!spec.title.empty()) {
    c.text({x, top + 10}, spec.title, 10, kText, Align::Left, true);
    top += 15;
  }
  // Legend entries flow in rows.
  std::vector<const Series*> entries;
  for (const auto& s : spec.series)
    if (!s.label.empty()) entries.push_back(&s);
  if (!entries.empty()) {
    double lx = x + 2, ly = top + 8;
    for (const auto* s : entries) {
      const double ew = 22 + textWidth(s->label, 8) + 14;
      if (lx + ew > x + w && lx > x + 2) {
        lx = x + 2;
        ly += 11;
      }
      Stroke st = s->stroke;
      st.width = std::max(1.5, st.width);
      c.line({lx, ly - 3}, {lx + 18, ly - 3}, st);
      c.text({lx + 22, ly}, s->label, 8, kText);
      lx += ew;
    }
    top = ly + 6;
  }
  if (!spec.ylabel.empty()) {
    c.text({x, top + 9}, spec.ylabel, 8, kMuted);
    top += 16;  // the top tick's label reaches above the plot area
  }
  const double left = x + 40, right = x + w - 8, bottom = y + h - (spec.xlabel.empty() ? 14 : 26);
  const double pw = right - left, ph = bottom - top;
  if (pw < 20 || ph < 20) return;

  // Data ranges.
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  auto logOf = [](double v) { return v > 0 ? std::log10(v) : std::numeric_limits<double>::quiet_NaN(); };
  auto fy = [&](double v) { return spec.log_y ? logOf(v) : v; };
  auto fx = [&](double v) { return spec.log_x ? logOf(v) : v; };
  for (const auto& s : spec.series)
    for (std::size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      const double vx = fx(s.x[i]), vy = fy(s.y[i]);
      if (!std::isfinite(vx) || !std::isfinite(vy)) continue;
      x0 = std::min(x0, vx);
      x1 = std::max(x1, vx);
      y0 = std::min(y0, vy);
      y1 = std::max(y1, vy);
    }
  for (const auto& l : spec.hlines) {
    const double vy = fy(l.y);
    if (std::isfinite(vy)) y0 = std::min(y0, vy), y1 = std::max(y1, vy);
  }
  if (!(x1 >= x0)) x0 = 0, x1 = 1;
  if (!(y1 >= y0)) y0 = 0, y1 = 1;
  if (spec.xrange) x0 = fx(spec.xrange->first), x1 = fx(spec.xrange->second);
  if (x1 - x0 < 1e-12) x0 -= 0.5, x1 += 0.5;
  if (spec.log_x && !spec.xrange) {
    x0 = std::floor(x0 - 1e-9), x1 = std::ceil(x1 + 1e-9);
    if (x1 - x0 < 1) x1 = x0 + 1;
  }
  if (y1 - y0 < 1e-12) {
    const double d = spec.log_y ? 0.5 : std::max(1e-3, 0.1 * std::abs(y0));
    y0 -= d, y1 += d;
  }
  if (spec.yrange) {
    y0 = fy(spec.yrange->first), y1 = fy(spec.yrange->second);
  } else if (spec.log_y) {
    y0 = std::floor(y0 - 1e-9), y1 = std::ceil(y1 + 1e-9);
    if (y1 - y0 < 1) y1 = y0 + 1;
  } else {
    const double pad = spec.y_padding * (y1 - y0);
    y0 -= pad, y1 += pad;
  }
  if (spec.equal_aspect) {
    const double pad = 0.05 * (x1 - x0);
    if (!spec.xrange) x0 -= pad, x1 += pad;
    const double ux = (x1 - x0) / pw, uy = (y1 - y0) / ph, u = std::max(ux, uy);
    const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
    x0 = cx - 0.5 * u * pw, x1 = cx + 0.5 * u * pw;
    y0 = cy - 0.5 * u * ph, y1 = cy + 0.5 * u * ph;
  }
  auto X = [&](double v) { return left + (fx(v) - x0) / (x1 - x0) * pw; };
  auto Xl = [&](double lv) { return left + (lv - x0) / (x1 - x0) * pw; };
  auto Y = [&](double v) { return bottom - (fy(v) - y0) / (y1 - y0) * ph; };
  auto Yl = [&](double lv) { return bottom - (lv - y0) / (y1 - y0) * ph; };

  c.rect(left, top, pw, ph, 0xFFFFFFFF);
  // Grid and ticks.
  const Stroke grid{kGrid, 0.5, {}};
  if (spec.log_x) {
    for (int e = static_cast<int>(std::floor(x0)); e <= static_cast<int>(std::ceil(x1)); ++e) {
      for (int m = 1; m <= 9; ++m) {
        const double lv = e + std::log10(m);
        if (lv < x0 - 1e-9 || lv > x1 + 1e-9) continue;
        c.line({Xl(lv), top}, {Xl(lv), bottom}, m == 1 ? grid : Stroke{0xF1F2F4FF, 0.4, {}});
        if (m == 1) c.text({Xl(lv), bottom + 10}, logLabel(std::pow(10.0, e)), 7.5, kMuted, Align::Centre);
      }
    }
  } else {
    const auto xt = niceTicks(x0, x1, std::max(3, static_cast<int>(pw / 70)));
    const double xstep = xt.size() > 1 ? xt[1] - xt[0] : 1;
    // Every tick has its grid line; a label that would touch the one before is left out.
    double labelled_to = -std::numeric_limits<double>::infinity();
    for (double v : xt) {
      if (v < x0 - 1e-12 || v > x1 + 1e-12) continue;
      c.line({X(v), top}, {X(v), bottom}, grid);
      const std::string label = tickLabel(v, xstep);
      const double half = 0.5 * textWidth(label, 7.5);
      if (X(v) - half < labelled_to + 3) continue;
      c.text({X(v), bottom + 10}, label, 7.5, kMuted, Align::Centre);
      labelled_to = X(v) + half;
    }
  }
  if (spec.log_y) {
    for (int e = static_cast<int>(std::floor(y0)); e <= static_cast<int>(std::ceil(y1)); ++e) {
      for (int m = 1; m <= 9; ++m) {
        const double lv = e + std::log10(m);
        if (lv < y0 - 1e-9 || lv > y1 + 1e-9) continue;
        c.line({left, Yl(lv)}, {right, Yl(lv)}, m == 1 ? grid : Stroke{0xF1F2F4FF, 0.4, {}});
        if (m == 1) c.text({left - 4, Yl(lv) + 2.6}, logLabel(std::pow(10.0, e)), 7.5, kMuted, Align::Right);
      }
    }
  } else {
    const auto yt = niceTicks(y0, y1, std::max(3, static_cast<int>(ph / 45)));
    const double ystep = yt.size() > 1 ? yt[1] - yt[0] : 1;
    for (double v : yt) {
      if (v < y0 - 1e-12 || v > y1 + 1e-12) continue;
      c.line({left, Yl(v)}, {right, Yl(v)}, grid);
      c.text({left - 4, Yl(v) + 2.6}, tickLabel(v, ystep), 7.5, kMuted, Align::Right);
    }
  }
  if (!spec.xlabel.empty()) c.text({right, bottom + 22}, spec.xlabel, 8, kMuted, Align::Right);

  // Data, clipped to the plot area.
  c.pushClip(left, top, pw, ph);
  for (double v : spec.vlines)
    if (fx(v) >= x0 && fx(v) <= x1) c.line({X(v), top}, {X(v), bottom}, Stroke{0xB8BCC4FF, 0.6, {2, 2}});
  for (const auto& l : spec.hlines) {
    const double yy = Y(l.y);
    if (std::isfinite(yy)) c.line({left, yy}, {right, yy}, l.stroke);
  }
  for (const auto& s : spec.series) {
    std::vector<Pt> pts;
    const std::size_t n = std::min(s.x.size(), s.y.size());
    pts.reserve(n);
    auto flush = [&]() {
      if (pts.size() >= 2) c.polyline(pts, s.stroke);
      if (s.markers)
        for (const auto& p : pts) c.circle(p, std::max(1.2, 1.2 * s.stroke.width), s.stroke.colour, std::nullopt);
      pts.clear();
    };
    for (std::size_t i = 0; i < n; ++i) {
      const double px = X(s.x[i]), py = Y(s.y[i]);
      if (!std::isfinite(px) || !std::isfinite(py)) {
        flush();
        continue;
      }
      // Skip points closer than a tenth of a point to the last one kept (dense series).
      if (!pts.empty() && i + 1 < n && std::abs(px - pts.back().x) < 0.1 && std::abs(py - pts.back().y) < 0.1) continue;
      pts.push_back({px, py});
    }
    flush();
  }
  c.popClip();
  for (const auto& l : spec.hlines) {
    const double yy = Y(l.y);
    if (!l.label.empty() && std::isfinite(yy) && yy >= top - 1 && yy <= bottom + 1)
      c.text({right - 3, yy > top + 10 ? yy - 2.5 : yy + 8.5}, l.label, 7, l.stroke.colour, Align::Right);
  }
  c.rect(left, top, pw, ph, std::nullopt, Stroke{kAxis, 0.7, {}});
}

}  // namespace spacearm::render::detail
