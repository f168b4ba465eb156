// The report of a Monte Carlo study: per controller, the spread of the tracking error and
// of the peak torque over the runs (percentiles, histograms, CDFs), so the controllers'
// robustness compares at a glance.
#include <spacearm/render/report.hpp>

#include "document.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace spacearm::render {
namespace {

using namespace detail;

/// A metric of every completed run, and how a report names it.
struct Quantity {
  std::string label, short_label, unit;
  std::vector<double> (*values)(const StudyGroup&);
};

std::vector<double> column(const StudyGroup& g, const std::string& name) {
  const std::vector<double>* v = g.metric(name);
  return v ? *v : std::vector<double>{};
}

std::vector<double> rmsError(const StudyGroup& g) { return column(g, "rms_error_mm"); }
std::vector<double> cornerError(const StudyGroup& g) { return column(g, "corner_rms_error_mm"); }
std::vector<double> torqueRate(const StudyGroup& g) { return column(g, "max_torque_rate"); }
/// The largest |u_i| of each run over the joints.
std::vector<double> peakTorque(const StudyGroup& g) {
  std::vector<double> peak(g.runs, 0.0);
  for (size_t c = 0; c < g.names.size(); ++c) {
    const std::string& n = g.names[c];
    if (n.rfind("max_abs_u", 0) != 0 || n.size() < 4 || n.compare(n.size() - 3, 3, "_Nm") != 0) continue;
    for (size_t k = 0; k < g.values[c].size() && k < peak.size(); ++k) peak[k] = std::max(peak[k], g.values[c][k]);
  }
  return peak;
}

Table spreadTable(const std::vector<StudyGroup>& groups, const std::vector<Quantity>& quantities) {
  Table t;
  t.header = {{"Controller", kInk, true}, {"Runs", kInk, true}, {"Not completed", kInk, true}};
  t.widths = {2.2, 0.8, 1.1};
  for (const auto& q : quantities) {
    t.header.push_back({q.short_label + " [" + q.unit + "]", kInk, true});
    t.widths.push_back(1.7);
  }
  for (size_t i = 0; i < groups.size(); ++i) {
    const StudyGroup& g = groups[i];
    std::vector<Cell> row{{g.label, Palette::run(static_cast<int>(i)), true},
                          {std::to_string(g.runs)},
                          {std::to_string(g.failed), g.failed ? kBad : kInk, g.failed > 0}};
    for (const auto& q : quantities) {
      const std::vector<double> v = q.values(g);
      row.push_back({v.empty() ? "–"
                               : sig(percentile(v, 0.5)) + " / " + sig(percentile(v, 0.95)) + " / " +
                                     sig(*std::max_element(v.begin(), v.end()))});
    }
    t.rows.push_back(row);
  }
  return t;
}

/// The positive values' decades [lo, hi] over all groups (log axes), or none.
bool decades(const std::vector<StudyGroup>& groups, const Quantity& q, double& lo, double& hi) {
  lo = std::numeric_limits<double>::infinity();
  hi = -lo;
  for (const auto& g : groups)
    for (double v : q.values(g))
      if (v > 0 && std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  return hi >= lo;
}

/// Histograms on shared log-spaced bins (the fraction of each controller's runs per bin,
/// drawn as outlines), and the empirical CDFs, side by side.
std::vector<PlotSpec> distributionPlots(const std::vector<StudyGroup>& groups, const Quantity& q) {
  PlotSpec hist, cdf;
  hist.title = "Histogram";
  cdf.title = "Cumulative distribution";
  hist.xlabel = cdf.xlabel = q.label + " [" + q.unit + "], log scale";
  hist.ylabel = "fraction of runs per bin";
  cdf.ylabel = "fraction of runs at or below";
  hist.log_x = cdf.log_x = true;
  cdf.yrange = std::make_pair(0.0, 1.0);
  double lo, hi;
  if (!decades(groups, q, lo, hi)) return {hist, cdf};
  // Twenty bins, widened to a decade when every value is (nearly) the same.
  double l0 = std::log10(lo), l1 = std::log10(hi);
  if (l1 - l0 < 1e-3) l0 -= 0.5, l1 += 0.5;
  constexpr int kBins = 20;
  const double w = (l1 - l0) / kBins;
  for (size_t i = 0; i < groups.size(); ++i) {
    std::vector<double> v = q.values(groups[i]);
    v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !(x > 0) || !std::isfinite(x); }), v.end());
    if (v.empty()) continue;
    const Stroke stroke{Palette::run(static_cast<int>(i)), 1.3, {}};
    std::vector<int> count(kBins, 0);
    for (double x : v) count[std::clamp(static_cast<int>((std::log10(x) - l0) / w), 0, kBins - 1)] += 1;
    Series h;
    h.stroke = stroke;
    h.label = groups[i].label;
    for (int b = 0; b < kBins; ++b) {
      const double a = std::pow(10.0, l0 + b * w), z = std::pow(10.0, l0 + (b + 1) * w);
      const double f = static_cast<double>(count[b]) / v.size();
      if (b == 0) h.x.push_back(a), h.y.push_back(0);
      h.x.insert(h.x.end(), {a, z});
      h.y.insert(h.y.end(), {f, f});
    }
    h.x.push_back(std::pow(10.0, l1));
    h.y.push_back(0);
    hist.series.push_back(h);
    std::sort(v.begin(), v.end());
    Series c;
    c.stroke = stroke;
    c.label = groups[i].label;
    for (size_t k = 0; k < v.size(); ++k) {
      c.x.insert(c.x.end(), {v[k], v[k]});
      c.y.insert(c.y.end(), {static_cast<double>(k) / v.size(), static_cast<double>(k + 1) / v.size()});
    }
    cdf.series.push_back(c);
  }
  hist.y_padding = 0.08;
  return {hist, cdf};
}

}  // namespace

ReportFiles writeMonteCarloReport(const std::string& dir, const std::string& name, const std::string& description,
                                  const std::vector<StudyGroup>& groups) {
  if (groups.empty()) throw InputError("report: the study has no runs");
  return writeReportFiles(dir, [&](std::string& footer) {
    const Quantity rms{"RMS end-effector error", "RMS error", "mm", rmsError},
        corner{"Corner RMS error", "Corner RMS", "mm", cornerError},
        peak{"Peak joint torque", "Peak torque", "N m", peakTorque},
        rate{"Max torque rate", "Max rate", "N m/s", torqueRate};
    Document doc;
    doc.title = "spacearm Monte Carlo study \xE2\x80\x94 " + name;
    doc.heading(doc.title, 1);
    doc.paragraph({{description + " Generated " + utcNow() + ".", kMutedInk}});
    doc.heading("Spread over the runs");
    doc.table(spreadTable(groups, {rms, corner, peak, rate}));
    doc.paragraph({{"Each cell: p50 / p95 / max over the completed runs (p50 and p95 interpolate between the runs' "
                    "values); runs not completed (invalid or failed) are left out of every figure but their count.",
                    kMutedInk}});
    for (const Quantity* q : {&rms, &peak}) {
      doc.heading(q->label);
      doc.plotRow(distributionPlots(groups, *q), 210);
    }
    footer = "spacearm \xE2\x80\x94 Monte Carlo \xE2\x80\x94 " + name;
    return doc;
  });
}

}  // namespace spacearm::render
