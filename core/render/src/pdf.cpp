#include "pdf.hpp"

#include "files.hpp"

#include <cmath>
#include <cstdio>
#include <ctime>

namespace spacearm::render::detail {
namespace {

std::string rgb(std::uint32_t c) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.3f %.3f %.3f", ((c >> 24) & 0xFF) / 255.0, ((c >> 16) & 0xFF) / 255.0,
                ((c >> 8) & 0xFF) / 255.0);
  return buf;
}

/// A PDF literal string: parentheses and backslashes escaped, bytes above 126 in octal.
std::string pdfString(const std::string& bytes) {
  std::string out = "(";
  for (unsigned char c : bytes) {
    if (c == '(' || c == ')' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 32 || c > 126) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\%03o", c);
      out += buf;
    } else {
      out += static_cast<char>(c);
    }
  }
  return out + ")";
}

/// A text string for the document information: UTF-16BE with a byte-order mark.
std::string pdfTextString(const std::string& utf8) {
  std::string out = "<FEFF";
  char buf[8];
  for (char32_t cp : decodeUtf8(utf8)) {
    if (cp > 0xFFFF) {
      cp -= 0x10000;
      std::snprintf(buf, sizeof buf, "%04X", static_cast<unsigned>(0xD800 + (cp >> 10)));
      out += buf;
      cp = 0xDC00 + (cp & 0x3FF);
    }
    std::snprintf(buf, sizeof buf, "%04X", static_cast<unsigned>(cp));
    out += buf;
  }
  return out + ">";
}

}  // namespace

std::string PdfPage::P(Pt p) const { return num(p.x) + " " + num(h_ - p.y); }

void PdfPage::setStroke(const Stroke& s) {
  ops_ += rgb(s.colour) + " RG " + num(s.width) + " w ";
  if (s.dash.empty()) {
    ops_ += "[] 0 d 1 J 1 j\n";
  } else {
    ops_ += "[";
    for (std::size_t i = 0; i < s.dash.size(); ++i) ops_ += (i ? " " : "") + num(s.dash[i]);
    ops_ += "] 0 d 0 J 1 j\n";
  }
}

void PdfPage::setFill(std::uint32_t c) { ops_ += rgb(c) + " rg\n"; }

void PdfPage::polyline(const std::vector<Pt>& pts, const Stroke& s) {
  if (pts.size() < 2) return;
  setStroke(s);
  ops_ += P(pts[0]) + " m\n";
  for (std::size_t i = 1; i < pts.size(); ++i) ops_ += P(pts[i]) + " l\n";
  ops_ += "S\n";
}

void PdfPage::polygon(const std::vector<Pt>& pts, std::optional<std::uint32_t> fill, std::optional<Stroke> stroke) {
  if (pts.size() < 3 || (!fill && !stroke)) return;
  if (fill) setFill(*fill);
  if (stroke) setStroke(*stroke);
  ops_ += P(pts[0]) + " m\n";
  for (std::size_t i = 1; i < pts.size(); ++i) ops_ += P(pts[i]) + " l\n";
  ops_ += fill && stroke ? "b\n" : fill ? "h f\n" : "s\n";
}

void PdfPage::circle(Pt c, double r, std::optional<std::uint32_t> fill, std::optional<Stroke> stroke) {
  if (!(r > 0) || (!fill && !stroke)) return;
  if (fill) setFill(*fill);
  if (stroke) setStroke(*stroke);
  const double k = 0.5523 * r;  // cubic Bézier approximation of a quarter circle
  const double x = c.x, y = h_ - c.y;
  auto pt = [](double a, double b) { return num(a) + " " + num(b) + " "; };
  ops_ += pt(x + r, y) + "m\n";
  ops_ += pt(x + r, y + k) + pt(x + k, y + r) + pt(x, y + r) + "c\n";
  ops_ += pt(x - k, y + r) + pt(x - r, y + k) + pt(x - r, y) + "c\n";
  ops_ += pt(x - r, y - k) + pt(x - k, y - r) + pt(x, y - r) + "c\n";
  ops_ += pt(x + k, y - r) + pt(x + r, y - k) + pt(x + r, y) + "c\n";
  ops_ += fill && stroke ? "b\n" : fill ? "f\n" : "s\n";
}

void PdfPage::text(Pt p, const std::string& utf8, double size, std::uint32_t colour, Align align, bool bold) {
  if (utf8.empty()) return;
  double x = p.x;
  if (align != Align::Left) {
    const double w = textWidth(utf8, size, bold);
    x -= align == Align::Centre ? 0.5 * w : w;
  }
  setFill(colour);
  ops_ += "BT /" + std::string(bold ? "F2 " : "F1 ") + num(size) + " Tf " + num(x) + " " + num(h_ - p.y) + " Td " +
          pdfString(toWinAnsi(utf8)) + " Tj ET\n";
}

void PdfPage::pushClip(double x, double y, double w, double h) {
  ops_ += "q " + num(x) + " " + num(h_ - y - h) + " " + num(w) + " " + num(h) + " re W n\n";
  ++clips_;
}

void PdfPage::popClip() {
  if (clips_ == 0) return;
  ops_ += "Q\n";
  --clips_;
}

void PdfPage::image(double x, double y, double w, double h, const Image& im) {
  const int index = doc_.addImage(im);
  images_.push_back(index);
  ops_ += "q " + num(w) + " 0 0 " + num(h) + " " + num(x) + " " + num(h_ - y - h) + " cm /Im" + std::to_string(index) +
          " Do Q\n";
}

PdfPage& PdfDocument::addPage(double width, double height) {
  pages_.push_back(std::make_unique<PdfPage>(*this, width, height));
  return *pages_.back();
}

int PdfDocument::addImage(const Image& im) {
  std::string rgbData;
  rgbData.reserve(static_cast<std::size_t>(im.width) * im.height * 3);
  for (std::size_t i = 0; i + 3 < im.rgba.size(); i += 4) rgbData.append(reinterpret_cast<const char*>(&im.rgba[i]), 3);
  images_.push_back({im.width, im.height, deflate(rgbData, 6)});
  return static_cast<int>(images_.size()) - 1;
}

std::string PdfDocument::bytes() const {
  // Object numbers: 1 catalog, 2 page tree, 3 Helvetica, 4 Helvetica-Bold, 5 info,
  // then the images, then a page and its content stream for each page.
  const int firstImage = 6;
  const int firstPage = firstImage + static_cast<int>(images_.size());
  const int objects = firstPage + 2 * static_cast<int>(pages_.size());
  std::string out = "%PDF-1.4\n%\xE2\xE3\xCF\xD3\n";
  std::vector<std::size_t> offsets(objects, 0);
  auto begin = [&](int id) {
    offsets[id] = out.size();
    out += std::to_string(id) + " 0 obj\n";
  };
  begin(1);
  out += "<< /Type /Catalog /Pages 2 0 R >>\nendobj\n";
  begin(2);
  out += "<< /Type /Pages /Count " + std::to_string(pages_.size()) + " /Kids [";
  for (std::size_t i = 0; i < pages_.size(); ++i) out += std::to_string(firstPage + 2 * i) + " 0 R ";
  out += "] >>\nendobj\n";
  begin(3);
  out += "<< /Type /Font /Subtype /Type1 /BaseFont /Helvetica /Encoding /WinAnsiEncoding >>\nendobj\n";
  begin(4);
  out += "<< /Type /Font /Subtype /Type1 /BaseFont /Helvetica-Bold /Encoding /WinAnsiEncoding >>\nendobj\n";
  begin(5);
  char date[32];
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  std::strftime(date, sizeof date, "D:%Y%m%d%H%M%SZ", &tm);
  out += "<< /Title " + pdfTextString(title_) + " /Producer (spacearm) /CreationDate (" + date +
         ") >>\nendobj\n";
  for (std::size_t i = 0; i < images_.size(); ++i) {
    const auto& im = images_[i];
    begin(firstImage + static_cast<int>(i));
    out += "<< /Type /XObject /Subtype /Image /Width " + std::to_string(im.width) + " /Height " +
           std::to_string(im.height) + " /ColorSpace /DeviceRGB /BitsPerComponent 8 /Filter /FlateDecode /Length " +
           std::to_string(im.deflated_rgb.size()) + " >>\nstream\n";
    out += im.deflated_rgb;
    out += "\nendstream\nendobj\n";
  }
  for (std::size_t i = 0; i < pages_.size(); ++i) {
    const PdfPage& pg = *pages_[i];
    const int pageId = firstPage + 2 * static_cast<int>(i), contentId = pageId + 1;
    begin(pageId);
    out += "<< /Type /Page /Parent 2 0 R /MediaBox [0 0 " + num(pg.width()) + " " + num(pg.height()) +
           "] /Resources << /ProcSet [/PDF /Text /ImageC] /Font << /F1 3 0 R /F2 4 0 R >>";
    if (!pg.images().empty()) {
      out += " /XObject <<";
      std::vector<int> seen;
      for (int im : pg.images()) {
        bool dup = false;
        for (int s : seen) dup |= s == im;
        if (dup) continue;
        seen.push_back(im);
        out += " /Im" + std::to_string(im) + " " + std::to_string(firstImage + im) + " 0 R";
      }
      out += " >>";
    }
    out += " >> /Contents " + std::to_string(contentId) + " 0 R >>\nendobj\n";
    const std::string stream = deflate(pg.content(), 9);
    begin(contentId);
    out += "<< /Length " + std::to_string(stream.size()) + " /Filter /FlateDecode >>\nstream\n";
    out += stream;
    out += "\nendstream\nendobj\n";
  }
  const std::size_t xref = out.size();
  out += "xref\n0 " + std::to_string(objects) + "\n0000000000 65535 f \n";
  for (int id = 1; id < objects; ++id) {
    char buf[24];
    std::snprintf(buf, sizeof buf, "%010zu 00000 n \n", offsets[id]);
    out += buf;
  }
  out += "trailer\n<< /Size " + std::to_string(objects) + " /Root 1 0 R /Info 5 0 R >>\nstartxref\n" +
         std::to_string(xref) + "\n%%EOF\n";
  return out;
}

}  // namespace spacearm::render::detail
