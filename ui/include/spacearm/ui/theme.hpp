#pragma once
/// The studio's look: a dark theme matched to the scene renderer's palette, the styling
/// of every QCustomPlot, the colours of runs, and the toolbar icons (drawn as vectors).
#include <QColor>
#include <QIcon>
#include <QString>

class QApplication;
class QCustomPlot;
class QCPAxisRect;

namespace spacearm::ui::theme {

/// Fusion style with the dark palette below.
void apply(QApplication& app);

QColor window();
QColor base();
QColor text();
QColor dimText();
QColor grid();
QColor accent();
/// Colour of the run in a lane (render::Palette::run: the reports use the same): 0 = the
/// primary run (blue), 1 = the compared run (pink).
QColor run(int lane);
/// The pinned baseline run: a neutral grey, so it reads as "before".
QColor baseline();
/// A metric better or worse than the baseline's.
QColor better();
QColor worse();
QColor reference();
QColor predicted();
QColor limit();
QColor warning();
QColor error();
/// 0xRRGGBBAA (the renderer's Palette) as a QColor.
QColor fromRgba(unsigned rgba);

/// Axes, grid, legend and background of a plot in the theme.
void stylePlot(QCustomPlot* plot);
/// While samples stream in, series drawn without antialiasing and with fast polylines (a
/// replot takes a fraction of the time); smooth otherwise.
void setStreamingLook(QCustomPlot* plot, bool streaming);
/// The axes, grid and background of one axis rect (a plot's strips beyond its first).
void styleAxisRect(QCPAxisRect* rect);

/// Toolbar and designer icons by name: open, save, save-as, export, report, run, pause,
/// stop, reset, compare, live, undo, redo, select, waypoint, obstacle, delete, fit, square,
/// circle, app.
QIcon icon(const QString& name);

}  // namespace spacearm::ui::theme
