#include "painter_canvas.hpp"

#include <QBuffer>
#include <QCoreApplication>
#include <QFontMetricsF>
#include <QGuiApplication>
#include <QPainter>
#include <QPainterPath>
#include <QSvgGenerator>

#include <cstdlib>
#include <mutex>

namespace spacearm::render::detail {
namespace {

QPen penOf(const Stroke& s) {
  QPen pen(colourOf(s.colour), s.width);
  pen.setJoinStyle(Qt::RoundJoin);
  pen.setCapStyle(s.dash.empty() ? Qt::RoundCap : Qt::FlatCap);
  if (!s.dash.empty() && s.width > 0) {
    // QPen's dash pattern is in multiples of the pen's width.
    QList<qreal> pattern;
    for (double d : s.dash) pattern << d / s.width;
    if (pattern.size() % 2) pattern << pattern.back();
    pen.setDashPattern(pattern);
  }
  return pen;
}

QPolygonF polygonOf(const std::vector<Pt>& pts) {
  QPolygonF poly;
  poly.reserve(static_cast<int>(pts.size()));
  for (const auto& p : pts) poly << QPointF(p.x, p.y);
  return poly;
}

/// The 72-dpi device text is measured on, whatever it is drawn on.
const QImage& measuringDevice() {
  static const QImage device = [] {
    QImage im(1, 1, QImage::Format_ARGB32_Premultiplied);
    setDocumentResolution(im);
    return im;
  }();
  return device;
}

}  // namespace

QColor colourOf(std::uint32_t rgba) {
  return QColor((rgba >> 24) & 0xFF, (rgba >> 16) & 0xFF, (rgba >> 8) & 0xFF, rgba & 0xFF);
}

void setDocumentResolution(QImage& image) {
  const int dots_per_metre = static_cast<int>(std::lround(72.0 / 0.0254));
  image.setDotsPerMeterX(dots_per_metre);
  image.setDotsPerMeterY(dots_per_metre);
}

void ensureGuiApplication() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (QCoreApplication::instance()) return;
    // No display is needed or wanted: documents and images only.
    setenv("QT_QPA_PLATFORM", "offscreen", 1);
    static int argc = 1;
    static char name[] = "spacearm";
    static char* argv[] = {name, nullptr};
    // Lives as long as the process, like an application object in main().
    new QGuiApplication(argc, argv);
  });
}

QFont documentFont(double size, bool bold) {
  QFont f(QStringLiteral("DejaVu Sans"));
  f.setStyleHint(QFont::SansSerif);
  // The condensed face: about Helvetica's widths, so tables of numbers fit an A4 column.
  f.setStretch(QFont::Condensed);
  f.setPointSizeF(size);
  f.setBold(bold);
  // Unhinted outlines: the same advances on the measuring device, in the PDF and in SVG.
  f.setHintingPreference(QFont::PreferNoHinting);
  // No ligatures: "ﬁ" would make a PDF's "modification" unsearchable.
  f.setStyleStrategy(QFont::PreferNoShaping);
  return f;
}

double textWidth(const std::string& utf8, double size, bool bold) {
  ensureGuiApplication();
  const QFontMetricsF fm(documentFont(size, bold), &measuringDevice());
  return fm.horizontalAdvance(QString::fromStdString(utf8));
}

void PainterCanvas::polyline(const std::vector<Pt>& pts, const Stroke& s) {
  if (pts.size() < 2) return;
  p_.setPen(penOf(s));
  p_.setBrush(Qt::NoBrush);
  p_.drawPolyline(polygonOf(pts));
}

void PainterCanvas::polygon(const std::vector<Pt>& pts, std::optional<std::uint32_t> fill, std::optional<Stroke> stroke) {
  if (pts.size() < 3) return;
  p_.setPen(stroke ? penOf(*stroke) : QPen(Qt::NoPen));
  p_.setBrush(fill ? QBrush(colourOf(*fill)) : QBrush(Qt::NoBrush));
  p_.drawPolygon(polygonOf(pts));
}

void PainterCanvas::circle(Pt c, double r, std::optional<std::uint32_t> fill, std::optional<Stroke> stroke) {
  p_.setPen(stroke ? penOf(*stroke) : QPen(Qt::NoPen));
  p_.setBrush(fill ? QBrush(colourOf(*fill)) : QBrush(Qt::NoBrush));
  p_.drawEllipse(QPointF(c.x, c.y), r, r);
}

void PainterCanvas::text(Pt baseline, const std::string& utf8, double size, std::uint32_t colour, Align align, bool bold) {
  const QString s = QString::fromStdString(utf8);
  const QFont font = documentFont(size, bold);
  double x = baseline.x;
  if (align != Align::Left) {
    const double w = QFontMetricsF(font, &measuringDevice()).horizontalAdvance(s);
    x -= align == Align::Centre ? 0.5 * w : w;
  }
  p_.setFont(font);
  p_.setPen(colourOf(colour));
  p_.drawText(QPointF(x, baseline.y), s);
}

void PainterCanvas::pushClip(double x, double y, double w, double h) {
  p_.save();
  ++saved_;
  p_.setClipRect(QRectF(x, y, w, h), Qt::IntersectClip);
}

void PainterCanvas::popClip() {
  if (saved_ == 0) return;
  p_.restore();
  --saved_;
}

void PainterCanvas::image(double x, double y, double w, double h, const Image& im) {
  p_.save();
  p_.setRenderHint(QPainter::SmoothPixmapTransform);
  p_.drawImage(QRectF(x, y, w, h), toQImage(im));
  p_.restore();
}

QImage toQImage(const Image& im) {
  QImage q(im.rgba.data(), im.width, im.height, im.width * 4, QImage::Format_RGBA8888);
  QImage copy = q.copy();
  setDocumentResolution(copy);
  return copy;
}

Image fromQImage(const QImage& q) {
  const QImage c = q.convertToFormat(QImage::Format_RGBA8888);
  Image im;
  im.width = c.width();
  im.height = c.height();
  im.rgba.resize(static_cast<std::size_t>(im.width) * im.height * 4);
  for (int y = 0; y < im.height; ++y)
    std::copy_n(c.constScanLine(y), static_cast<std::size_t>(im.width) * 4, im.rgba.data() + static_cast<std::size_t>(y) * im.width * 4);
  return im;
}

std::string svgOf(double w, double h, const std::string& title, const std::string& id_prefix,
                  const std::function<void(Canvas&)>& draw) {
  ensureGuiApplication();
  QBuffer buffer;
  buffer.open(QIODevice::WriteOnly);
  QSvgGenerator svg;
  svg.setOutputDevice(&buffer);
  svg.setResolution(72);
  svg.setSize(QSize(static_cast<int>(std::ceil(w)), static_cast<int>(std::ceil(h))));
  svg.setViewBox(QRectF(0, 0, w, h));
  svg.setTitle(QString::fromStdString(title));
  svg.setDescription(QString());
  {
    QPainter p(&svg);
    p.setRenderHint(QPainter::Antialiasing);
    PainterCanvas canvas(p);
    draw(canvas);
  }
  std::string s = buffer.data().toStdString();
  // Inline in HTML: from the <svg> element on, as wide as its container.
  s.erase(0, std::min(s.size(), s.find("<svg")));
  const auto rootEnd = s.find('>');
  std::string root = s.substr(0, rootEnd);
  for (const char* attr : {" width=\"", " height=\""}) {
    const auto at = root.find(attr);
    if (at != std::string::npos) root.erase(at, root.find('"', at + std::string(attr).size()) + 1 - at);
  }
  s = root + " width=\"100%\"" + s.substr(rootEnd);
  // The generator numbers its clip paths from 1 in every file; the page holds many.
  for (const std::string from : {"id=\"clip", "url(#clip"}) {
    const std::string to = from.substr(0, from.size() - 4) + id_prefix + "clip";
    for (auto at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) s.replace(at, from.size(), to);
  }
  return s;
}

}  // namespace spacearm::render::detail
