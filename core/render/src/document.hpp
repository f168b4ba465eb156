#pragma once
// The reports' document model (headings, text, tables, plots, snapshot grids), laid out
// twice: as HTML with inline SVG and as an A4 PDF with vector plots.
#include <spacearm/render/report.hpp>

#include "canvas.hpp"
#include "plot.hpp"

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace spacearm::render::detail {

inline constexpr std::uint32_t kInk = 0x1E2430FF, kMutedInk = 0x5F6673FF, kGood = 0x1E8449FF, kBad = 0xC0392BFF,
                        kRefInk = 0x333333FF, kLimit = 0xC0392BFF, kRule = 0xD5D9E0FF, kHeaderBg = 0xEEF0F3FF,
                        kZebra = 0xF7F8FAFF, kAccent = 0x2F5FA8FF;

inline std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

/// A number with about 3 significant digits, no exponent for ordinary magnitudes.
inline std::string sig(double v) {
  if (!std::isfinite(v)) return "–";
  const double a = std::abs(v);
  if (a == 0) return "0";
  if (a >= 1e6 || a < 1e-5) return fmt("%.2e", v);
  if (a < 1e-3) return fmt("%.2g", v);
  if (a >= 100) return fmt("%.0f", v);
  if (a >= 10) return fmt("%.1f", v);
  if (a >= 1) return fmt("%.2f", v);
  return fmt("%.3f", v);
}

// ---------------------------------------------------------------------------------------
// The document model.

struct Span {
  std::string text;
  std::uint32_t colour = kInk;
  bool bold = false;
};
using Line = std::vector<Span>;

struct Cell {
  std::string text;
  std::uint32_t colour = kInk;
  bool bold = false;
};

struct Table {
  std::vector<Cell> header;
  std::vector<std::vector<Cell>> rows;
  std::vector<double> widths;  ///< relative column widths
  std::vector<int> sections;   ///< row indices that are section titles (first cell only)
};

struct Snap {
  Image image;
  std::string png;  // encoded once, for the HTML
  std::string caption;
};

struct Block {
  enum Kind { Heading, Paragraph, Bullets, TableBlock, PlotBlock, PlotRow, SnapGrid, PageBreak } kind;
  explicit Block(Kind k) : kind(k) {}
  int level = 1;
  Line text;
  std::vector<Line> bullets;
  Table table;
  PlotSpec plot;
  std::vector<PlotSpec> row;  ///< plots side by side
  double height = 0;  ///< plots: height in points at the full text width
  std::vector<Snap> snaps;
  int columns = 3;
};

struct Document {
  std::string title;
  std::vector<Block> blocks;
  void heading(const std::string& t, int level = 2) {
    Block b(Block::Heading);
    b.level = level;
    b.text = {{t}};
    blocks.push_back(b);
  }
  void paragraph(Line l) {
    Block b(Block::Paragraph);
    b.text = std::move(l);
    blocks.push_back(b);
  }
  void bullets(std::vector<Line> l) {
    Block b(Block::Bullets);
    b.bullets = std::move(l);
    blocks.push_back(b);
  }
  void table(Table t) {
    Block b(Block::TableBlock);
    b.table = std::move(t);
    blocks.push_back(b);
  }
  void plot(PlotSpec p, double h) {
    Block b(Block::PlotBlock);
    b.plot = std::move(p);
    b.height = h;
    blocks.push_back(b);
  }
  void plotRow(std::vector<PlotSpec> p, double h) {
    Block b(Block::PlotRow);
    b.row = std::move(p);
    b.height = h;
    blocks.push_back(b);
  }
  void snaps(std::vector<Snap> s, int columns) {
    Block b(Block::SnapGrid);
    b.snaps = std::move(s);
    b.columns = columns;
    blocks.push_back(b);
  }
  void pageBreak() { blocks.push_back(Block(Block::PageBreak)); }
};

/// The document as a self-contained HTML page linking to `pdfName`.
std::string renderHtml(const Document& doc, const std::string& pdfName);
/// The document laid out on A4 pages drawn on `canvas` (`next_page` starts each new one),
/// each with `footer` and "page i of `total`"; the page count.
int renderPdf(Canvas& canvas, const std::function<void()>& next_page, const Document& doc, const std::string& footer,
              int total);
/// The document as a PDF file (A4, vector plots, fonts embedded); `pages` gets the count.
std::string pdfBytes(const Document& doc, const std::string& footer, int& pages);
/// Writes report.html and report.pdf into `dir` (created if missing, before any work): the
/// document `build` makes, with `footer` on every PDF page. Both files are complete under
/// temporary names before either is renamed; if anything fails, the folders made for them
/// are removed again and the error propagates.
ReportFiles writeReportFiles(const std::string& dir, const std::function<Document(std::string& footer)>& build);
/// The time now, "YYYY-MM-DD HH:MM UTC".
std::string utcNow();

}  // namespace spacearm::render::detail
