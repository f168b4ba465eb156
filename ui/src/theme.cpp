#include <qcustomplot.h>

#include <QApplication>
#include <QPainter>
#include <QPainterPath>
#include <QPalette>
#include <QStyleFactory>
#include <cmath>
#include <spacearm/render/scene.hpp>
#include <spacearm/ui/theme.hpp>

namespace spacearm::ui::theme {

QColor window() { return QColor(0x1b, 0x20, 0x29); }
QColor base() { return QColor(0x12, 0x16, 0x1d); }
QColor text() { return QColor(0xd8, 0xdd, 0xe6); }
QColor dimText() { return QColor(0x8a, 0x94, 0xa6); }
QColor grid() { return QColor(0x2a, 0x31, 0x3d); }
QColor accent() { return QColor(0x3d, 0x8b, 0xfd); }
QColor run(int lane) { return fromRgba(render::Palette::run(lane)); }
QColor baseline() { return QColor(0xb8, 0xbe, 0xc8); }
QColor better() { return QColor(0x7c, 0xe0, 0x8a); }
QColor worse() { return QColor(0xff, 0x8a, 0x80); }
QColor reference() { return QColor(0x7c, 0xfc, 0x8a); }
QColor predicted() { return QColor(0xff, 0xf0, 0x6a); }
QColor limit() { return QColor(0xff, 0x5c, 0x5c); }
QColor warning() { return QColor(0xff, 0xb8, 0x4d); }
QColor error() { return QColor(0xff, 0x6b, 0x6b); }
QColor fromRgba(unsigned rgba) {
  return QColor((rgba >> 24) & 0xff, (rgba >> 16) & 0xff, (rgba >> 8) & 0xff, rgba & 0xff);
}

void apply(QApplication& app) {
  app.setStyle(QStyleFactory::create(QStringLiteral("Fusion")));
  QPalette p;
  p.setColor(QPalette::Window, window());
  p.setColor(QPalette::WindowText, text());
  p.setColor(QPalette::Base, base());
  p.setColor(QPalette::AlternateBase, QColor(0x18, 0x1d, 0x26));
  p.setColor(QPalette::ToolTipBase, QColor(0x26, 0x2c, 0x37));
  p.setColor(QPalette::ToolTipText, text());
  p.setColor(QPalette::PlaceholderText, dimText());
  p.setColor(QPalette::Text, text());
  p.setColor(QPalette::Button, QColor(0x26, 0x2c, 0x37));
  p.setColor(QPalette::ButtonText, text());
  p.setColor(QPalette::BrightText, QColor(0xff, 0xff, 0xff));
  p.setColor(QPalette::Light, QColor(0x3a, 0x42, 0x50));
  p.setColor(QPalette::Midlight, QColor(0x30, 0x37, 0x44));
  p.setColor(QPalette::Mid, grid());
  p.setColor(QPalette::Dark, QColor(0x0e, 0x11, 0x16));
  p.setColor(QPalette::Shadow, QColor(0x05, 0x06, 0x08));
  p.setColor(QPalette::Highlight, accent());
  p.setColor(QPalette::HighlightedText, QColor(0xff, 0xff, 0xff));
  p.setColor(QPalette::Link, accent().lighter(130));
  for (auto role : {QPalette::WindowText, QPalette::Text, QPalette::ButtonText})
    p.setColor(QPalette::Disabled, role, QColor(0x5c, 0x64, 0x72));
  app.setPalette(p);
  app.setStyleSheet(QStringLiteral(
      "QToolTip { border: 1px solid #3a4250; padding: 3px; }"
      "QDockWidget::title { background: #232934; padding: 4px 6px; }"
      "QDockWidget { titlebar-close-icon: none; }"
      "QTabBar::tab { padding: 5px 12px; }"
      "QHeaderView::section { background: #232934; color: #c9d1dc; border: 0; border-right: 1px solid #2a313d;"
      " border-bottom: 1px solid #2a313d; padding: 3px 6px; }"
      "QTreeView, QTableView { gridline-color: #2a313d; }"
      "QLineEdit[invalid=\"true\"] { border: 1px solid #ff6b6b; background: #2a1618; }"
      "QStatusBar QLabel { padding: 0 6px; }"));
}

void styleAxisRect(QCPAxisRect* rect) {
  QFont tick = rect->parentPlot()->font();
  tick.setPointSizeF(8.5);
  for (QCPAxis* axis : rect->axes()) {
    axis->setBasePen(QPen(dimText(), 1));
    axis->setTickPen(QPen(dimText(), 1));
    axis->setSubTickPen(QPen(dimText(), 1));
    axis->setTickLabelColor(text());
    axis->setTickLabelFont(tick);
    axis->setLabelColor(text());
    axis->grid()->setPen(QPen(grid(), 1, Qt::SolidLine));
    axis->grid()->setSubGridPen(QPen(grid().darker(130), 1, Qt::DotLine));
    axis->grid()->setZeroLinePen(QPen(grid().lighter(140), 1));
  }
  rect->setBackground(QBrush(base()));
}

void setStreamingLook(QCustomPlot* plot, bool streaming) {
  plot->setPlottingHint(QCP::phFastPolylines, streaming);
  plot->setNotAntialiasedElements(streaming ? QCP::aeAxes | QCP::aeGrid | QCP::aePlottables | QCP::aeScatters
                                            : QCP::aeAxes | QCP::aeGrid);
}

void stylePlot(QCustomPlot* plot) {
  plot->setBackground(QBrush(base()));
  plot->setAntialiasedElements(QCP::aeAll);
  setStreamingLook(plot, false);
  styleAxisRect(plot->axisRect());
  plot->legend->setBrush(QBrush(QColor(0x1b, 0x20, 0x29, 220)));
  plot->legend->setBorderPen(QPen(grid()));
  plot->legend->setTextColor(text());
  QFont lf = plot->font();
  lf.setPointSizeF(8.5);
  plot->legend->setFont(lf);
}

namespace {

// Icons are drawn on a 24 x 24 grid and rendered at several sizes so they stay sharp.
void drawIcon(QPainter& p, const QString& name) {
  const QColor fg(0xd8, 0xdd, 0xe6);
  const QColor go(0x5c, 0xd6, 0x7a), stopc(0xff, 0x6b, 0x6b), blue(0x4d, 0xd2, 0xff), pink(0xff, 0x66, 0xcc),
      amber(0xff, 0xc1, 0x4d);
  QPen pen(fg, 1.8, Qt::SolidLine, Qt::RoundCap, Qt::RoundJoin);
  p.setPen(pen);
  p.setBrush(Qt::NoBrush);
  if (name == QLatin1String("run")) {
    QPainterPath tri;
    tri.moveTo(7, 4.5);
    tri.lineTo(19.5, 12);
    tri.lineTo(7, 19.5);
    tri.closeSubpath();
    p.setPen(QPen(go.darker(115), 1.2, Qt::SolidLine, Qt::RoundCap, Qt::RoundJoin));
    p.setBrush(go);
    p.drawPath(tri);
  } else if (name == QLatin1String("pause")) {
    p.setPen(Qt::NoPen);
    p.setBrush(amber);
    p.drawRoundedRect(QRectF(6, 5, 4, 14), 1, 1);
    p.drawRoundedRect(QRectF(14, 5, 4, 14), 1, 1);
  } else if (name == QLatin1String("stop")) {
    p.setPen(Qt::NoPen);
    p.setBrush(stopc);
    p.drawRoundedRect(QRectF(6, 6, 12, 12), 2, 2);
  } else if (name == QLatin1String("reset")) {
    p.drawArc(QRectF(5, 5, 14, 14), 100 * 16, 290 * 16);
    QPainterPath head;
    head.moveTo(10.5, 2.5);
    head.lineTo(14.5, 5.2);
    head.lineTo(10.5, 8.2);
    p.drawPath(head);
  } else if (name == QLatin1String("compare")) {
    QPainterPath a, b;
    a.moveTo(3, 18);
    a.cubicTo(8, 4, 13, 4, 21, 10);
    b.moveTo(3, 14);
    b.cubicTo(9, 20, 15, 18, 21, 5);
    p.setPen(QPen(blue, 2.0, Qt::SolidLine, Qt::RoundCap));
    p.drawPath(a);
    p.setPen(QPen(pink, 2.0, Qt::SolidLine, Qt::RoundCap));
    p.drawPath(b);
  } else if (name == QLatin1String("live")) {
    QPainterPath bolt;
    bolt.moveTo(13.5, 2.5);
    bolt.lineTo(6, 13.5);
    bolt.lineTo(11.5, 13.5);
    bolt.lineTo(10, 21.5);
    bolt.lineTo(18, 10);
    bolt.lineTo(12.5, 10);
    bolt.closeSubpath();
    p.setPen(QPen(amber.darker(120), 1.0));
    p.setBrush(amber);
    p.drawPath(bolt);
  } else if (name == QLatin1String("open")) {
    QPainterPath f;
    f.moveTo(3, 19);
    f.lineTo(3, 6);
    f.lineTo(9, 6);
    f.lineTo(11, 8);
    f.lineTo(19, 8);
    f.lineTo(19, 11);
    p.drawPath(f);
    QPainterPath front;
    front.moveTo(3, 19);
    front.lineTo(6.5, 11);
    front.lineTo(22, 11);
    front.lineTo(18.5, 19);
    front.closeSubpath();
    p.setBrush(QColor(0x4d, 0x8b, 0xd8));
    p.drawPath(front);
  } else if (name == QLatin1String("save") || name == QLatin1String("save-as")) {
    p.setBrush(QColor(0x3d, 0x8b, 0xfd));
    p.drawRoundedRect(QRectF(4, 4, 16, 16), 2, 2);
    p.setBrush(fg);
    p.setPen(Qt::NoPen);
    p.drawRect(QRectF(8, 4.8, 8, 5));
    p.setBrush(QColor(0x12, 0x16, 0x1d));
    p.drawRect(QRectF(7, 13, 10, 6));
    if (name == QLatin1String("save-as")) {
      p.setPen(QPen(amber, 2.2, Qt::SolidLine, Qt::RoundCap));
      p.drawLine(QPointF(14, 22), QPointF(22, 14));
    }
  } else if (name == QLatin1String("export")) {
    p.drawRoundedRect(QRectF(4, 9, 16, 11), 2, 2);
    p.setPen(QPen(blue, 2.0, Qt::SolidLine, Qt::RoundCap, Qt::RoundJoin));
    p.drawLine(QPointF(12, 15), QPointF(12, 3));
    p.drawLine(QPointF(8, 7), QPointF(12, 3));
    p.drawLine(QPointF(16, 7), QPointF(12, 3));
  } else if (name == QLatin1String("report")) {
    QPainterPath d;
    d.moveTo(6, 3);
    d.lineTo(15, 3);
    d.lineTo(19, 7);
    d.lineTo(19, 21);
    d.lineTo(6, 21);
    d.closeSubpath();
    p.setBrush(QColor(0x26, 0x2c, 0x37));
    p.drawPath(d);
    p.setPen(QPen(blue, 1.6));
    p.drawLine(QPointF(9, 17), QPointF(11.5, 13));
    p.drawLine(QPointF(11.5, 13), QPointF(13.5, 15));
    p.drawLine(QPointF(13.5, 15), QPointF(16.5, 10));
    p.setPen(QPen(fg, 1.4));
    p.drawLine(QPointF(9, 7), QPointF(13, 7));
  } else if (name == QLatin1String("undo") || name == QLatin1String("redo")) {
    if (name == QLatin1String("redo")) {
      p.translate(24, 0);
      p.scale(-1, 1);
    }
    QPainterPath a;
    a.moveTo(5, 10);
    a.lineTo(15, 10);
    a.cubicTo(22, 10, 22, 20, 15, 20);
    a.lineTo(10, 20);
    p.drawPath(a);
    p.drawLine(QPointF(5, 10), QPointF(9, 6));
    p.drawLine(QPointF(5, 10), QPointF(9, 14));
  } else if (name == QLatin1String("select")) {
    QPainterPath c;
    c.moveTo(6, 3);
    c.lineTo(6, 19);
    c.lineTo(10, 15);
    c.lineTo(13, 21);
    c.lineTo(15.5, 20);
    c.lineTo(12.5, 14);
    c.lineTo(18, 14);
    c.closeSubpath();
    p.setBrush(fg);
    p.setPen(QPen(QColor(0x12, 0x16, 0x1d), 1.0));
    p.drawPath(c);
  } else if (name == QLatin1String("waypoint")) {
    p.setPen(QPen(QColor(0x7c, 0xfc, 0x8a), 1.6, Qt::DashLine));
    p.drawLine(QPointF(3, 20), QPointF(10, 12));
    p.setPen(QPen(fg, 1.6));
    p.setBrush(QColor(0x7c, 0xfc, 0x8a));
    p.drawEllipse(QPointF(10, 12), 3.2, 3.2);
    p.setPen(QPen(fg, 2.0, Qt::SolidLine, Qt::RoundCap));
    p.drawLine(QPointF(18, 3), QPointF(18, 11));
    p.drawLine(QPointF(14, 7), QPointF(22, 7));
  } else if (name == QLatin1String("obstacle")) {
    p.setPen(QPen(stopc, 1.8));
    p.setBrush(QColor(0xc0, 0x39, 0x2b, 110));
    p.drawEllipse(QPointF(10, 14), 7, 7);
    p.setPen(QPen(fg, 2.0, Qt::SolidLine, Qt::RoundCap));
    p.drawLine(QPointF(19, 2), QPointF(19, 10));
    p.drawLine(QPointF(15, 6), QPointF(23, 6));
  } else if (name == QLatin1String("delete")) {
    p.setPen(QPen(stopc, 2.4, Qt::SolidLine, Qt::RoundCap));
    p.drawLine(QPointF(6, 6), QPointF(18, 18));
    p.drawLine(QPointF(18, 6), QPointF(6, 18));
  } else if (name == QLatin1String("fit")) {
    for (int i = 0; i < 4; ++i) {
      p.save();
      p.translate(12, 12);
      p.rotate(90 * i);
      p.drawLine(QPointF(-9, -5), QPointF(-9, -9));
      p.drawLine(QPointF(-9, -9), QPointF(-5, -9));
      p.restore();
    }
    p.setPen(QPen(blue, 1.6));
    p.drawEllipse(QPointF(12, 12), 3.5, 3.5);
  } else if (name == QLatin1String("square")) {
    p.setPen(QPen(QColor(0x7c, 0xfc, 0x8a), 2.0));
    p.drawRect(QRectF(5, 5, 14, 14));
    p.setBrush(fg);
    p.setPen(Qt::NoPen);
    p.drawEllipse(QPointF(19, 5), 2.4, 2.4);
  } else if (name == QLatin1String("circle")) {
    p.setPen(QPen(QColor(0x7c, 0xfc, 0x8a), 2.0));
    p.drawEllipse(QPointF(12, 12), 7.5, 7.5);
    p.setBrush(fg);
    p.setPen(Qt::NoPen);
    p.drawEllipse(QPointF(19.5, 12), 2.4, 2.4);
  } else if (name == QLatin1String("app")) {
    p.setPen(Qt::NoPen);
    p.setBrush(QColor(0x12, 0x16, 0x1d));
    p.drawRoundedRect(QRectF(0.5, 0.5, 23, 23), 5, 5);
    p.setBrush(QColor(0x2f, 0x5f, 0xa8));
    p.drawRect(QRectF(3, 9.5, 3, 5));
    p.drawRect(QRectF(12, 9.5, 3, 5));
    p.setBrush(QColor(0xb8, 0xbe, 0xc8));
    p.drawRect(QRectF(6, 8.5, 6, 7));
    p.setPen(QPen(QColor(0xf2, 0xa3, 0x3a), 2.0, Qt::SolidLine, Qt::RoundCap));
    p.drawLine(QPointF(12, 12), QPointF(17, 7));
    p.drawLine(QPointF(17, 7), QPointF(21, 11));
    p.setPen(Qt::NoPen);
    p.setBrush(QColor(0xff, 0x4d, 0x4d));
    p.drawEllipse(QPointF(21, 11), 1.6, 1.6);
  }
}

}  // namespace

QIcon icon(const QString& name) {
  QIcon out;
  for (int size : {16, 20, 24, 32, 48, 64}) {
    QPixmap pm(size, size);
    pm.fill(Qt::transparent);
    QPainter p(&pm);
    p.setRenderHint(QPainter::Antialiasing);
    p.scale(size / 24.0, size / 24.0);
    drawIcon(p, name);
    p.end();
    out.addPixmap(pm);
    // Disabled: the same shape, faded.
    QPixmap dim(size, size);
    dim.fill(Qt::transparent);
    QPainter d(&dim);
    d.setOpacity(0.35);
    d.drawPixmap(0, 0, pm);
    d.end();
    out.addPixmap(dim, QIcon::Disabled);
  }
  return out;
}

}  // namespace spacearm::ui::theme
