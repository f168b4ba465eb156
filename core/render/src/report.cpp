// The report of runs: what they say, their parameters, plots and snapshots, as a document
// (document.hpp) written to report.html and report.pdf.
#include <spacearm/render/report.hpp>

#include "document.hpp"
#include "files.hpp"
#include "report_parts.hpp"

#include <string>
#include <vector>

namespace spacearm::render {
namespace {

using namespace detail;
using namespace report_parts;

/// The same controllers on the other admissible square: which way it turns, its summary,
/// metrics and path.
void otherSquare(Document& doc, const Scenario& scenario, const std::vector<RunData>& runs) {
  const ReferenceSpec& other = runs.front().scenario->reference;
  doc.heading("The other admissible square");
  if (scenario.spatial)
    doc.paragraph({{"The same start and corners visited the other way round: the first side along e\xE2\x82\x81 = " +
                    pointText(other.first_axis) + ", the second along e\xE2\x82\x82 = " + pointText(other.second_axis) +
                    " (this report's square: first along " + pointText(scenario.reference.first_axis.normalized()) + ")."}});
  else
    doc.paragraph({{"The same start and corners visited the other way round: " +
                  std::string(other.ccw ? "counter-clockwise" : "clockwise") + ", the first side heading " +
                  sig(other.heading_deg) + "\xC2\xB0 (this report's square: " +
                  (scenario.reference.ccw ? "counter-clockwise" : "clockwise") + ", heading " +
                  sig(scenario.reference.heading_deg) + "\xC2\xB0)."}});
  doc.bullets(summary(runs));
  doc.table(metricsTable(runs));
  pathPlot(doc, runs);
}

/// The paper's claims, each with the condition it was checked in and whether it holds.
void findingsSection(Document& doc, const FindingsResult& f) {
  doc.heading("The paper's findings, checked");
  doc.paragraph({{"Each claim of the paper (Rybus, Seweryn and S\xC4\x85siadek, Archives of Control Sciences 28(1), 2018) "
                  "judged on this scenario by the corner rms error, under these conditions:"}});
  std::vector<Line> conditions;
  for (size_t i = 0; i < f.conditions.size(); ++i) conditions.push_back({{f.conditions[i], kInk, true}, {": " + f.descriptions[i] + "."}});
  doc.bullets(conditions);
  // One line per finding (the measured figures are too long for a table's cells).
  std::vector<Line> lines;
  for (const Finding& x : f.findings)
    lines.push_back({{!x.decided ? "not decided" : x.holds ? "holds" : "does not hold",
                      !x.decided ? kMutedInk : x.holds ? kGood : kBad, true},
                     {" (" + x.condition + "): "}, {x.claim, kInk, true}, {" [" + x.source + "]. " + x.measured + "."}});
  doc.bullets(lines);
}

}  // namespace

void checkReportDir(const std::string& dir) { checkCreatableDir(dir); }

ReportFiles writeReport(const std::string& dir, const Scenario& scenario, const std::vector<ReportRun>& runs,
                        const ReportExtras& extras) {
  if (runs.empty()) throw InputError("report: no runs to report");
  const bool spatial = scenario.spatial.has_value();
  auto check = [&](const ReportRun& r, const std::string& where) {
    if (!(spatial ? r.spatial != nullptr : r.run != nullptr) || (r.run && r.spatial))
      throw InputError("report: run '" + r.label + "'" + where + " has no " + (spatial ? "spatial" : "planar") +
                       " results, as its scenario '" + scenario.name + "' needs");
  };
  for (const auto& r : runs) check(r, "");
  for (const auto& r : extras.other_square) check(r, " on the other square");
  if (extras.findings && spatial) throw InputError("report: the paper's findings are checked on planar scenarios only");
  return writeReportFiles(dir, [&](std::string& footer) {
    std::vector<RunData> data;
    for (std::size_t i = 0; i < runs.size(); ++i) data.push_back(gather(runs[i], static_cast<int>(i)));

    Document doc;
    doc.title = "spacearm report \xE2\x80\x94 " + scenario.name;
    doc.heading(doc.title, 1);
    std::string runsText;
    for (std::size_t i = 0; i < data.size(); ++i) runsText += (i ? ", " : "") + data[i].label;
    doc.paragraph({{"Scenario '" + scenario.name + "', " + std::to_string(data.size()) + (data.size() == 1 ? " run" : " runs") +
                        " (" + runsText + "), " + sig(scenario.simulation.duration) + " s simulated with a " +
                        sig(1000 * scenario.simulation.control_period) + " ms control period. Generated " + utcNow() + ".",
                    kMutedInk}});
    doc.heading("At a glance");
    doc.bullets(summary(data));
    doc.heading("Metrics");
    doc.table(metricsTable(data));
    doc.paragraph({{"Green: the best value of a row; red: a torque at its limit or a failure.", kMutedInk}});
    doc.pageBreak();
    doc.heading("Parameters");
    parameterTables(doc, scenario, data);
    doc.pageBreak();
    plots(doc, data);
    if (!extras.other_square.empty()) {
      std::vector<RunData> other;
      for (std::size_t i = 0; i < extras.other_square.size(); ++i)
        other.push_back(gather(extras.other_square[i], static_cast<int>(i)));
      doc.pageBreak();
      otherSquare(doc, scenario, other);
    }
    if (extras.findings) {
      doc.pageBreak();
      findingsSection(doc, *extras.findings);
    }
    doc.pageBreak();
    if (scenario.spatial) spatialSnapshots(doc, scenario, data);
    else snapshots(doc, scenario, data);
    footer = "spacearm \xE2\x80\x94 " + scenario.name + " \xE2\x80\x94 " + runsText;
    return doc;
  });
}

}  // namespace spacearm::render
