// The reports' document model laid out as HTML (inline SVG plots, snapshots as data: URIs)
// and as an A4 PDF with vector plots and embedded fonts.
#include "document.hpp"

#include "files.hpp"
#include "painter_canvas.hpp"

#include <QBuffer>
#include <QByteArray>
#include <QPageLayout>
#include <QPageSize>
#include <QPainter>
#include <QPdfWriter>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <sstream>

namespace spacearm::render::detail {
namespace {

// ---------------------------------------------------------------------------------------
// HTML.

/// Escapes &, <, >, " for XML and HTML.
std::string xmlEscape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

/// "#rrggbb" of a 0xRRGGBBAA colour.
std::string cssColour(std::uint32_t c) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%06x", static_cast<unsigned>(c >> 8));
  return buf;
}

std::string base64(const std::string& data) {
  return QByteArray::fromRawData(data.data(), static_cast<int>(data.size())).toBase64().toStdString();
}

std::string htmlLine(const Line& l) {
  std::string s;
  for (const auto& sp : l) {
    if (sp.colour == kInk && !sp.bold) {
      s += xmlEscape(sp.text);
      continue;
    }
    s += "<span style=\"color:" + cssColour(sp.colour) + (sp.bold ? ";font-weight:bold" : "") + "\">" + xmlEscape(sp.text) +
         "</span>";
  }
  return s;
}

std::string htmlCell(const Cell& c, const char* tag, const std::string& extra = "") {
  std::string style;
  if (c.colour != kInk) style += "color:" + cssColour(c.colour) + ";";
  if (c.bold) style += "font-weight:bold;";
  return std::string("<") + tag + extra + (style.empty() ? "" : " style=\"" + style + "\"") + ">" + xmlEscape(c.text) + "</" +
         tag + ">";
}

}  // namespace

std::string renderHtml(const Document& doc, const std::string& pdfName) {
  std::string h = R"(<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>)" + xmlEscape(doc.title) + R"(</title>
<style>
body { font-family: "DejaVu Sans", Helvetica, Arial, sans-serif; color: #1e2430; background: #f4f5f7; margin: 0; }
main { max-width: 940px; margin: 0 auto; background: #fff; padding: 28px 40px 48px; }
h1 { font-size: 26px; margin: 8px 0 4px; }
h2 { font-size: 19px; margin: 30px 0 10px; padding-bottom: 4px; border-bottom: 1px solid #d5d9e0; }
h3 { font-size: 15px; margin: 18px 0 8px; }
p, li { font-size: 14px; line-height: 1.5; }
ul.glance { background: #f7f8fa; border-left: 4px solid #2f5fa8; padding: 10px 14px 10px 32px; }
table { border-collapse: collapse; width: 100%; font-size: 13px; margin: 6px 0 14px; }
th, td { padding: 4px 8px; border-bottom: 1px solid #e4e6ea; text-align: left; }
th { background: #eef0f3; }
td.num, th.num { text-align: right; font-variant-numeric: tabular-nums; }
tr.section td { color: #2f5fa8; font-weight: bold; background: #fafbfc; }
figure.plot { margin: 8px 0 18px; }
.snaps { display: grid; grid-template-columns: repeat(3, 1fr); gap: 10px; margin-bottom: 14px; }
.snaps figure { margin: 0; }
.snaps img { width: 100%; display: block; border-radius: 3px; }
figcaption { font-size: 12px; color: #5f6673; margin-top: 3px; }
.muted { color: #5f6673; font-size: 13px; }
</style></head><body><main>
)";
  bool first = true, glance = false;
  int figures = 0;
  for (const auto& b : doc.blocks) {
    const std::string figureId = "f" + std::to_string(figures) + "_";
    switch (b.kind) {
      case Block::Heading: {
        const int level = first ? 1 : std::clamp(b.level, 2, 3);
        first = false;
        h += "<h" + std::to_string(level) + ">" + htmlLine(b.text) + "</h" + std::to_string(level) + ">\n";
        glance = b.text.front().text == "At a glance";
        if (level == 1) h += "<p class=\"muted\">Also as <a href=\"" + xmlEscape(pdfName) + "\">" + xmlEscape(pdfName) + "</a> (A4).</p>\n";
        break;
      }
      case Block::Paragraph:
        h += "<p>" + htmlLine(b.text) + "</p>\n";
        break;
      case Block::Bullets:
        h += glance ? "<ul class=\"glance\">\n" : "<ul>\n";
        for (const auto& l : b.bullets) h += "<li>" + htmlLine(l) + "</li>\n";
        h += "</ul>\n";
        break;
      case Block::TableBlock: {
        const Table& t = b.table;
        h += "<table>\n<tr>";
        for (std::size_t i = 0; i < t.header.size(); ++i) h += htmlCell(t.header[i], "th", i ? " class=\"num\"" : "");
        h += "</tr>\n";
        for (std::size_t r = 0; r < t.rows.size(); ++r) {
          const bool section = std::find(t.sections.begin(), t.sections.end(), static_cast<int>(r)) != t.sections.end();
          if (section) {
            h += "<tr class=\"section\"><td colspan=\"" + std::to_string(t.header.size()) + "\">" + xmlEscape(t.rows[r][0].text) +
                 "</td></tr>\n";
            continue;
          }
          h += "<tr>";
          for (std::size_t i = 0; i < t.rows[r].size(); ++i) h += htmlCell(t.rows[r][i], "td", i ? " class=\"num\"" : "");
          h += "</tr>\n";
        }
        h += "</table>\n";
        break;
      }
      case Block::PlotBlock:
        ++figures;
        h += "<figure class=\"plot\">" +
             svgOf(495, b.height, b.plot.title, figureId, [&](Canvas& c) { drawPlot(c, b.plot, 0, 0, 495, b.height); }) + "</figure>\n";
        break;
      case Block::PlotRow: {
        ++figures;
        const double gap = 10, w = (495 - gap * (b.row.size() - 1)) / std::max<std::size_t>(1, b.row.size());
        h += "<figure class=\"plot\">" + svgOf(495, b.height, b.row.empty() ? std::string() : b.row.front().title, figureId, [&](Canvas& c) {
               for (std::size_t i = 0; i < b.row.size(); ++i) drawPlot(c, b.row[i], i * (w + gap), 0, w, b.height);
             }) + "</figure>\n";
        break;
      }
      case Block::SnapGrid:
        h += "<div class=\"snaps\">\n";
        for (const auto& s : b.snaps)
          h += "<figure><img alt=\"" + xmlEscape(s.caption) + "\" src=\"data:image/png;base64," + base64(s.png) +
               "\"><figcaption>" + xmlEscape(s.caption) + "</figcaption></figure>\n";
        h += "</div>\n";
        break;
      case Block::PageBreak:
        break;
    }
  }
  h += "</main></body></html>\n";
  return h;
}

namespace {

// ---------------------------------------------------------------------------------------
// PDF.

/// Flows blocks down A4 pages drawn on `canvas`; `next_page` starts a new one. Each page
/// gets the footer and "page i of total" when it is left.
class PdfLayout {
 public:
  static constexpr double kMarginX = 50, kTop = 54, kBottom = 58;
  static constexpr double kPageWidth = 595.28, kPageHeight = 841.89;  // A4 in points
  PdfLayout(Canvas& canvas, std::function<void()> next_page, std::string footer, int total)
      : canvas_(canvas), next_page_(std::move(next_page)), footer_(std::move(footer)), total_(total) {}
  double width() const { return kPageWidth - 2 * kMarginX; }
  void newPage() {
    drawFooter();
    next_page_();
    ++page_;
    y_ = kTop;
  }
  void finish() { drawFooter(); }
  void ensure(double h) {
    if (y_ + h > kPageHeight - kBottom && y_ > kTop + 1) newPage();
  }
  bool atTop() const { return y_ <= kTop + 1; }
  Canvas& page() { return canvas_; }
  double& y() { return y_; }
  int pages() const { return page_; }

 private:
  void drawFooter() {
    const double x0 = kMarginX, W = width(), y = kPageHeight - 30;
    canvas_.line({x0, y - 10}, {x0 + W, y - 10}, Stroke{kRule, 0.5, {}});
    const std::string page = "page " + std::to_string(page_) + " of " + std::to_string(total_);
    // The footer gives way to the page number: cut with an ellipsis where it would overlap.
    std::string left = footer_;
    const double room = W - textWidth(page, 7.5) - 12;
    if (textWidth(left, 7.5) > room) {
      while (!left.empty() && textWidth(left + "…", 7.5) > room) {
        left.pop_back();
        while (!left.empty() && (static_cast<unsigned char>(left.back()) & 0xC0) == 0x80) left.pop_back();  // whole UTF-8 characters
        if (!left.empty() && (static_cast<unsigned char>(left.back()) & 0x80)) left.pop_back();
      }
      left += "…";
    }
    canvas_.text({x0, y}, left, 7.5, kMutedInk);
    canvas_.text({x0 + W, y}, page, 7.5, kMutedInk, Align::Right);
  }
  Canvas& canvas_;
  std::function<void()> next_page_;
  std::string footer_;
  int total_ = 0, page_ = 1;
  double y_ = kTop;
};

/// Word-wraps styled text into lines no wider than `width`.
std::vector<Line> wrap(const Line& text, double size, double width) {
  std::vector<Line> lines(1);
  double x = 0;
  for (const auto& sp : text) {
    std::size_t i = 0;
    while (i < sp.text.size()) {
      std::size_t j = sp.text.find(' ', i);
      std::string word = sp.text.substr(i, j == std::string::npos ? std::string::npos : j - i + 1);
      i = j == std::string::npos ? sp.text.size() : j + 1;
      std::string trimmed = word;
      while (!trimmed.empty() && trimmed.back() == ' ') trimmed.pop_back();
      const double ww = textWidth(word, size, sp.bold), tw = textWidth(trimmed, size, sp.bold);
      if (x + tw > width && x > 0) {
        lines.emplace_back();
        x = 0;
      }
      auto& l = lines.back();
      if (!l.empty() && l.back().colour == sp.colour && l.back().bold == sp.bold)
        l.back().text += word;
      else
        l.push_back({word, sp.colour, sp.bold});
      x += ww;
    }
  }
  return lines;
}

void drawLine(Canvas& pg, double x, double y, const Line& l, double size) {
  for (const auto& sp : l) {
    pg.text({x, y}, sp.text, size, sp.colour, Align::Left, sp.bold);
    x += textWidth(sp.text, size, sp.bold);
  }
}

double drawTable(PdfLayout& L, const Table& t) {
  const double W = L.width(), x0 = PdfLayout::kMarginX, rowH = 13.5, size = 8;
  double total = 0;
  for (double w : t.widths) total += w;
  std::vector<double> cx{x0};
  for (double w : t.widths) cx.push_back(cx.back() + W * w / total);
  // Header cells too wide for their column break after a ':' (e.g. "msac:" over
  // "dynamic_inverse"), then shrink until they fit.
  const double headerRoom = 8;
  std::vector<std::vector<std::string>> headerLines;
  bool twoLines = false;
  for (std::size_t i = 0; i < t.header.size(); ++i) {
    const std::string& text = t.header[i].text;
    const double room = cx[i + 1] - cx[i] - headerRoom;
    const auto colon = text.find(':');
    if (i > 0 && textWidth(text, size, true) > room && colon != std::string::npos && colon + 1 < text.size()) {
      headerLines.push_back({text.substr(0, colon + 1), text.substr(colon + 1)});
      twoLines = true;
    } else {
      headerLines.push_back({text});
    }
  }
  const double headerH = twoLines ? 2 * rowH - 3 : rowH;
  auto header = [&]() {
    Canvas& pg = L.page();
    pg.rect(x0, L.y(), W, headerH, kHeaderBg);
    for (std::size_t i = 0; i < t.header.size(); ++i) {
      const Cell& c = t.header[i];
      const double room = cx[i + 1] - cx[i] - headerRoom;
      const auto& lines = headerLines[i];
      for (std::size_t k = 0; k < lines.size(); ++k) {
        double s = size;
        while (s > 5.5 && textWidth(lines[k], s, true) > room) s -= 0.25;
        const double y = L.y() + 9.5 + (headerH - rowH) * (lines.size() == 1 ? 1.0 : static_cast<double>(k));
        if (i == 0) pg.text({cx[i] + 4, y}, lines[k], s, c.colour, Align::Left, true);
        else pg.text({cx[i + 1] - 4, y}, lines[k], s, c.colour, Align::Right, true);
      }
    }
    L.y() += headerH;
  };
  L.ensure(rowH * std::min<std::size_t>(4, t.rows.size() + 1));
  header();
  // A cell's text that does not fit its column shrinks a little; beyond that it wraps,
  // left-aligned, and its row grows by a line for each line more.
  const double smallest = 7, lineH = 10;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const bool section = std::find(t.sections.begin(), t.sections.end(), static_cast<int>(r)) != t.sections.end();
    std::vector<double> sizes;
    std::vector<std::vector<Line>> wrapped;
    std::size_t most = 1;
    if (!section) {
      for (std::size_t i = 0; i < t.rows[r].size() && i + 1 < cx.size(); ++i) {
        const Cell& c = t.rows[r][i];
        const double room = cx[i + 1] - cx[i] - 8;
        double s = size;
        while (s > smallest && textWidth(c.text, s, c.bold) > room) s -= 0.25;
        sizes.push_back(s);
        wrapped.push_back(textWidth(c.text, s, c.bold) > room ? wrap({{c.text, c.colour, c.bold}}, s, room)
                                                                : std::vector<Line>{});
        most = std::max(most, wrapped.back().size());
      }
    }
    const double h = rowH + lineH * static_cast<double>(most - 1);
    if (L.y() + h > PdfLayout::kPageHeight - PdfLayout::kBottom) {
      L.newPage();
      header();
    }
    Canvas& pg = L.page();
    if (section) {
      pg.text({x0 + 4, L.y() + 10}, t.rows[r][0].text, size, t.rows[r][0].colour, Align::Left, true);
    } else {
      if (r % 2 == 1) pg.rect(x0, L.y(), W, h, kZebra);
      for (std::size_t i = 0; i < sizes.size(); ++i) {
        const Cell& c = t.rows[r][i];
        if (!wrapped[i].empty()) {
          for (std::size_t k = 0; k < wrapped[i].size(); ++k)
            drawLine(pg, cx[i] + 4, L.y() + 9.5 + lineH * static_cast<double>(k), wrapped[i][k], sizes[i]);
        } else if (i == 0) {
          pg.text({cx[i] + 4, L.y() + 9.5}, c.text, sizes[i], c.colour, Align::Left, c.bold);
        } else {
          pg.text({cx[i + 1] - 4, L.y() + 9.5}, c.text, sizes[i], c.colour, Align::Right, c.bold);
        }
      }
    }
    pg.line({x0, L.y() + h}, {x0 + W, L.y() + h}, Stroke{kRule, 0.4, {}});
    L.y() += h;
  }
  L.y() += 8;
  return 0;
}

}  // namespace

int renderPdf(Canvas& canvas, const std::function<void()>& next_page, const Document& d, const std::string& footer,
              int total) {
  PdfLayout L(canvas, next_page, footer, total);
  const double x0 = PdfLayout::kMarginX, W = L.width();
  bool first = true, glance = false;
  for (std::size_t bi = 0; bi < d.blocks.size(); ++bi) {
    const Block& b = d.blocks[bi];
    switch (b.kind) {
      case Block::Heading: {
        const bool title = first;
        first = false;
        glance = b.text.front().text == "At a glance";
        const double size = title ? 18 : b.level <= 2 ? 13 : 10.5;
        const double before = title ? 0 : b.level <= 2 ? 14 : 8;
        // Keep a heading with (the start of) what follows it.
        double next = 60;
        if (bi + 1 < d.blocks.size()) {
          const Block& nb = d.blocks[bi + 1];
          if (nb.kind == Block::PlotBlock || nb.kind == Block::PlotRow) next = nb.height + 8;
          if (nb.kind == Block::SnapGrid) next = (W - 16) / 3 * 0.75 + 16;
          if (nb.kind == Block::Paragraph && bi + 2 < d.blocks.size() && d.blocks[bi + 2].kind == Block::SnapGrid)
            next = 40 + (W - 16) / 3 * 0.75 + 16;
        }
        // A heading too long for the line (a long scenario name) wraps.
        const std::vector<Line> lines =
            wrap({{b.text.front().text, title ? kInk : b.level <= 2 ? kInk : kAccent, true}}, size, W);
        const double extra = (lines.size() - 1) * 1.2 * size;
        L.ensure(before + size + extra + 10 + next);
        if (!L.atTop()) L.y() += before;
        for (std::size_t i = 0; i < lines.size(); ++i) {
          L.y() += i == 0 ? size : 1.2 * size;
          drawLine(L.page(), x0, L.y(), lines[i], size);
        }
        if (b.level <= 2 && !title) L.page().line({x0, L.y() + 4}, {x0 + W, L.y() + 4}, Stroke{kRule, 0.6, {}});
        L.y() += title ? 8 : 10;
        break;
      }
      case Block::Paragraph: {
        const double size = 8.5, lh = 11.5;
        for (const auto& l : wrap(b.text, size, W)) {
          L.ensure(lh);
          L.y() += lh;
          drawLine(L.page(), x0, L.y() - 2.5, l, size);
        }
        L.y() += 6;
        break;
      }
      case Block::Bullets: {
        const double size = 9, lh = 12.5, indent = 12;
        double top = L.y();
        Canvas* pg = &L.page();
        std::vector<std::vector<Line>> wrapped;
        double total = 8;
        for (const auto& l : b.bullets) {
          wrapped.push_back(wrap(l, size, W - indent - 10));
          total += wrapped.back().size() * lh + 3;
        }
        L.ensure(total);
        top = L.y();
        pg = &L.page();
        if (glance) pg->rect(x0, top, W, total, 0xF4F6F9FF), pg->rect(x0, top, 3, total, kAccent);
        L.y() += 4;
        for (const auto& lines : wrapped) {
          for (std::size_t i = 0; i < lines.size(); ++i) {
            L.y() += lh;
            if (i == 0) pg->text({x0 + indent - 2, L.y() - 3}, "\xE2\x80\xA2", size, kAccent, Align::Right, true);
            drawLine(*pg, x0 + indent + 4, L.y() - 3, lines[i], size);
          }
          L.y() += 3;
        }
        L.y() = top + total + 8;
        break;
      }
      case Block::TableBlock:
        drawTable(L, b.table);
        break;
      case Block::PlotBlock:
        L.ensure(b.height);
        drawPlot(L.page(), b.plot, x0, L.y(), W, b.height);
        L.y() += b.height + 8;
        break;
      case Block::PlotRow: {
        L.ensure(b.height);
        const double gap = 10, w = (W - gap * (b.row.size() - 1)) / std::max<std::size_t>(1, b.row.size());
        for (std::size_t i = 0; i < b.row.size(); ++i) drawPlot(L.page(), b.row[i], x0 + i * (w + gap), L.y(), w, b.height);
        L.y() += b.height + 8;
        break;
      }
      case Block::SnapGrid: {
        const int cols = std::max(1, b.columns);
        const double gap = 8, iw = (W - gap * (cols - 1)) / cols;
        for (std::size_t i = 0; i < b.snaps.size(); i += cols) {
          const Image& im0 = b.snaps[i].image;
          const double ih = iw * im0.height / std::max(1, im0.width), rowH = ih + 16;
          L.ensure(rowH);
          for (int c = 0; c < cols && i + c < b.snaps.size(); ++c) {
            const Snap& s = b.snaps[i + c];
            const double x = x0 + c * (iw + gap);
            L.page().image(x, L.y(), iw, ih, s.image);
            L.page().text({x + 1, L.y() + ih + 10}, s.caption, 7.5, kMutedInk);
          }
          L.y() += rowH;
        }
        L.y() += 4;
        break;
      }
      case Block::PageBreak:
        if (!L.atTop()) L.newPage();
        break;
    }
  }
  L.finish();
  return L.pages();
}

std::string pdfBytes(const Document& doc, const std::string& footer, int& pages) {
  ensureGuiApplication();
  // A first pass counts the pages, so that every footer can say "page i of n".
  NullCanvas none;
  pages = renderPdf(none, [] {}, doc, footer, 0);
  QByteArray bytes;
  QBuffer buffer(&bytes);
  buffer.open(QIODevice::WriteOnly);
  QPdfWriter writer(&buffer);
  writer.setPdfVersion(QPagedPaintDevice::PdfVersion_1_4);
  writer.setTitle(QString::fromStdString(doc.title));
  writer.setCreator(QStringLiteral("spacearm"));
  writer.setPageLayout(QPageLayout(QPageSize(QPageSize::A4), QPageLayout::Portrait, QMarginsF(0, 0, 0, 0), QPageLayout::Point));
  writer.setResolution(72);
  QPainter painter;
  if (!painter.begin(&writer)) throw std::runtime_error("the PDF writer could not start a page");
  painter.setRenderHint(QPainter::Antialiasing);
  PainterCanvas canvas(painter);
  renderPdf(canvas, [&] { writer.newPage(); }, doc, footer, pages);
  painter.end();
  return bytes.toStdString();
}

std::string utcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[40];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", &tm);
  return buf;
}

ReportFiles writeReportFiles(const std::string& dir, const std::function<Document(std::string& footer)>& build) {
  namespace fs = std::filesystem;
  const auto created = prepareOutputDir(dir);
  try {
    std::string footer;
    const Document doc = build(footer);
    int pages = 0;
    const std::string pdf = pdfBytes(doc, footer, pages);
    const fs::path base(dir);
    ReportFiles files{(base / "report.html").string(), (base / "report.pdf").string(), pages};
    PendingFile htmlFile(files.html, renderHtml(doc, "report.pdf"));
    PendingFile pdfFile(files.pdf, pdf);
    pdfFile.commit();
    htmlFile.commit();
    return files;
  } catch (...) {
    std::error_code ec;
    for (auto it = created.rbegin(); it != created.rend(); ++it) fs::remove(*it, ec);
    throw;
  }
}

}  // namespace spacearm::render::detail
