#include "canvas.hpp"

#include "files.hpp"

#include <atomic>
#include <cmath>
#include <cstdio>

namespace spacearm::render::detail {
namespace {

// Advance widths (1/1000 em) of the standard Helvetica fonts, ASCII 32–126.
constexpr short kHelvetica[95] = {
    278, 278, 355, 556, 556, 889, 667, 191, 333, 333, 389, 584, 278, 333, 278, 278,  // ' '…'/'
    556, 556, 556, 556, 556, 556, 556, 556, 556, 556, 278, 278, 584, 584, 584, 556,  // 0…?
    1015, 667, 667, 722, 722, 667, 611, 778, 722, 278, 500, 667, 556, 833, 722, 778,  // @…O
    667, 778, 722, 667, 611, 722, 667, 944, 667, 667, 611, 278, 278, 278, 469, 556,  // P…_
    333, 556, 556, 500, 556, 556, 278, 556, 556, 222, 222, 500, 222, 833, 556, 556,  // `…o
    556, 556, 333, 500, 278, 556, 500, 722, 500, 500, 500, 334, 260, 334, 584};      // p…~
constexpr short kHelveticaBold[95] = {
    278, 333, 474, 556, 556, 889, 722, 238, 333, 333, 389, 584, 278, 333, 278, 278,
    556, 556, 556, 556, 556, 556, 556, 556, 556, 556, 333, 333, 584, 584, 584, 611,
    975, 722, 722, 722, 722, 667, 611, 778, 722, 278, 556, 722, 611, 833, 722, 778,
    667, 778, 722, 667, 611, 722, 667, 944, 667, 667, 611, 333, 278, 333, 584, 556,
    333, 556, 611, 556, 611, 556, 333, 611, 611, 278, 278, 556, 278, 889, 611, 611,
    611, 611, 389, 556, 333, 611, 556, 778, 556, 556, 500, 389, 280, 389, 584};

int charWidth(unsigned char c, bool bold) {
  if (c >= 32 && c <= 126) return (bold ? kHelveticaBold : kHelvetica)[c - 32];
  switch (c) {
    case 0x95: return 350;                 // bullet
    case 0x96: return 556;                 // en dash
    case 0x97: return 1000;                // em dash
    case 0x85: return 1000;                // ellipsis
    case 0xB0: return 400;                 // degree
    case 0xB1: case 0xD7: return 584;      // plus-minus, times
    case 0xB2: case 0xB3: return 333;      // superscripts
    case 0xB5: return bold ? 611 : 556;    // micro
    case 0xB7: return 278;                 // middle dot
    case 0xA0: return 278;
    default: return 556;
  }
}

/// Decodes one UTF-8 code point at s[i], advancing i; invalid bytes give U+FFFD.
unsigned nextCodePoint(const std::string& s, std::size_t& i) {
  const auto c = static_cast<unsigned char>(s[i++]);
  if (c < 0x80) return c;
  int extra = c >= 0xF0 ? 3 : c >= 0xE0 ? 2 : c >= 0xC0 ? 1 : -1;
  if (extra < 0) return 0xFFFD;
  unsigned cp = c & (0x3F >> extra);
  for (int k = 0; k < extra; ++k) {
    if (i >= s.size() || (static_cast<unsigned char>(s[i]) & 0xC0) != 0x80) return 0xFFFD;
    cp = (cp << 6) | (static_cast<unsigned char>(s[i++]) & 0x3F);
  }
  return cp;
}

}  // namespace

std::u32string decodeUtf8(const std::string& utf8) {
  std::u32string out;
  for (std::size_t i = 0; i < utf8.size();) out += static_cast<char32_t>(nextCodePoint(utf8, i));
  return out;
}

/// Greek letters, super- and subscripts the base-14 fonts lack, spelled out ("J_M^T",
/// "Gamma_pP") rather than lost.
static const char* transliteration(unsigned cp) {
  switch (cp) {
    case 0x0393: return "Gamma";
    case 0x0394: return "Delta";
    case 0x0398: return "Theta";
    case 0x03A3: return "Sigma";
    case 0x03A6: return "Phi";
    case 0x03B1: return "alpha";
    case 0x03B3: return "gamma";
    case 0x03B4: return "delta";
    case 0x03B8: return "theta";
    case 0x03BB: return "lambda";
    case 0x03C3: return "sigma";
    case 0x03C4: return "tau";
    case 0x03C6: return "phi";
    case 0x03C9: return "omega";
    case 0x1D40: return "^T";
    case 0x207B: return "^-";
    case 0x2070: return "0";
    case 0x2192: return "->";
    default: return nullptr;
  }
}

std::string toWinAnsi(const std::string& utf8) {
  std::string out;
  for (std::size_t i = 0; i < utf8.size();) {
    const unsigned cp = nextCodePoint(utf8, i);
    if (cp < 0x80 || (cp >= 0xA0 && cp <= 0xFF))
      out += static_cast<char>(cp);
    else if (cp == 0x2013)
      out += '\x96';
    else if (cp == 0x2014)
      out += '\x97';
    else if (cp == 0x2022)
      out += '\x95';
    else if (cp == 0x2026)
      out += '\x85';
    else if (cp == 0x2212)
      out += '-';
    else if (cp == 0x2248)
      out += '~';
    else if (cp == 0x2264)
      out += "<=";
    else if (cp == 0x2265)
      out += ">=";
    else if (cp == 0x22C5)
      out += '\xB7';
    else if (const char* latin = transliteration(cp))
      out += latin;
    else
      out += '?';
  }
  return out;
}

double textWidth(const std::string& utf8, double size, bool bold) {
  double w = 0;
  for (unsigned char c : toWinAnsi(utf8)) w += charWidth(c, bold);
  return w * size / 1000.0;
}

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

std::string cssColour(std::uint32_t c) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%06x", static_cast<unsigned>(c >> 8));
  return buf;
}

std::string num(double v) {
  if (!std::isfinite(v)) v = 0;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  std::string s = buf;
  while (!s.empty() && s.back() == '0') s.pop_back();
  if (!s.empty() && s.back() == '.') s.pop_back();
  if (s == "-0") s = "0";
  return s;
}

namespace {

std::string strokeAttrs(const Stroke& s) {
  std::string a = " stroke=\"" + cssColour(s.colour) + "\" stroke-width=\"" + num(s.width) +
                  "\" stroke-linejoin=\"round\" stroke-linecap=\"" + (s.dash.empty() ? "round" : "butt") + "\"";
  if (!s.dash.empty()) {
    a += " stroke-dasharray=\"";
    for (std::size_t i = 0; i < s.dash.size(); ++i) a += (i ? " " : "") + num(s.dash[i]);
    a += "\"";
  }
  return a;
}

std::string points(const std::vector<Pt>& pts) {
  std::string s;
  for (const auto& p : pts) s += num(p.x) + "," + num(p.y) + " ";
  if (!s.empty()) s.pop_back();
  return s;
}

}  // namespace

void SvgCanvas::polyline(const std::vector<Pt>& pts, const Stroke& s) {
  if (pts.size() < 2) return;
  body_ += "<polyline fill=\"none\"" + strokeAttrs(s) + " points=\"" + points(pts) + "\"/>\n";
}

void SvgCanvas::polygon(const std::vector<Pt>& pts, std::optional<std::uint32_t> fill, std::optional<Stroke> stroke) {
  if (pts.size() < 3) return;
  body_ += "<polygon fill=\"" + (fill ? cssColour(*fill) : std::string("none")) + "\"" +
           (stroke ? strokeAttrs(*stroke) : std::string()) + " points=\"" + points(pts) + "\"/>\n";
}

void SvgCanvas::circle(Pt c, double r, std::optional<std::uint32_t> fill, std::optional<Stroke> stroke) {
  body_ += "<circle cx=\"" + num(c.x) + "\" cy=\"" + num(c.y) + "\" r=\"" + num(r) + "\" fill=\"" +
           (fill ? cssColour(*fill) : std::string("none")) + "\"" + (stroke ? strokeAttrs(*stroke) : std::string()) +
           "/>\n";
}

void SvgCanvas::text(Pt p, const std::string& utf8, double size, std::uint32_t colour, Align align, bool bold) {
  const char* anchor = align == Align::Left ? "start" : align == Align::Centre ? "middle" : "end";
  body_ += "<text x=\"" + num(p.x) + "\" y=\"" + num(p.y) + "\" font-size=\"" + num(size) + "\" fill=\"" +
           cssColour(colour) + "\" text-anchor=\"" + anchor + "\"" + (bold ? " font-weight=\"bold\"" : "") + ">" +
           xmlEscape(utf8) + "</text>\n";
}

void SvgCanvas::pushClip(double x, double y, double w, double h) {
  // Ids must be unique over the whole HTML page, which holds many plots.
  static std::atomic<unsigned> next{0};
  const std::string id = "clip" + std::to_string(next++);
  ++clips_;
  defs_ += "<clipPath id=\"" + id + "\"><rect x=\"" + num(x) + "\" y=\"" + num(y) + "\" width=\"" + num(w) +
           "\" height=\"" + num(h) + "\"/></clipPath>\n";
  body_ += "<g clip-path=\"url(#" + id + ")\">\n";
  ++open_;
}

void SvgCanvas::popClip() {
  if (open_ == 0) return;
  body_ += "</g>\n";
  --open_;
}

void SvgCanvas::image(double x, double y, double w, double h, const Image& im) {
  body_ += "<image x=\"" + num(x) + "\" y=\"" + num(y) + "\" width=\"" + num(w) + "\" height=\"" + num(h) +
           "\" href=\"data:image/png;base64," + base64(encodePng(im)) + "\"/>\n";
}

std::string SvgCanvas::str() const {
  std::string s = "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 " + num(w_) + " " + num(h_) +
                  "\" width=\"100%\" font-family=\"Helvetica, Arial, sans-serif\">\n";
  if (!defs_.empty()) s += "<defs>\n" + defs_ + "</defs>\n";
  s += body_;
  for (int i = 0; i < open_; ++i) s += "</g>\n";
  s += "</svg>\n";
  return s;
}

}  // namespace spacearm::render::detail
