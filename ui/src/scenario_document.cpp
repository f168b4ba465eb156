#include <QCoreApplication>
#include <QDir>
#include <QFileInfo>
#include <QUndoCommand>
#include <spacearm/ui/scenario_document.hpp>

namespace spacearm::ui {

/// One undoable step: the whole scenario before and after (scenarios are small).
class SetScenarioCommand : public QUndoCommand {
 public:
  SetScenarioCommand(ScenarioDocument* doc, Scenario before, Scenario after, const QString& text)
      : QUndoCommand(text), doc_(doc), before_(std::move(before)), after_(std::move(after)) {}
  void undo() override { doc_->set(before_, true); }
  void redo() override { doc_->set(after_, true); }

 private:
  ScenarioDocument* doc_;
  Scenario before_, after_;
};

ScenarioDocument::ScenarioDocument(QObject* parent) : QObject(parent) {
  scenario_ = paperScenario();
  connect(&undo_, &QUndoStack::cleanChanged, this, [this](bool clean) { Q_EMIT modifiedChanged(!clean); });
}

QString ScenarioDocument::displayName() const {
  if (!path_.isEmpty()) return QFileInfo(path_).fileName();
  return scenario_.name.empty() ? QStringLiteral("untitled") : QString::fromStdString(scenario_.name);
}

QString ScenarioDocument::validate(const Scenario& s) {
  try {
    if (s.spatial) {
      s.spatial->validate();
      if (s.spatial_plant) s.spatial_plant->validate();
    } else {
      s.system.validate();
      if (s.plant) s.plant->validate();
    }
    // The reader is the authority on what a scenario may hold: the same checks as a file.
    parseScenario(scenarioToJson(s), s.base_dir);
    return {};
  } catch (const std::exception& e) {
    return QString::fromStdString(e.what());
  }
}

bool ScenarioDocument::apply(const Scenario& proposed, const QString& what, QString* error) {
  Scenario s = proposed;
  if (normalizer_) normalizer_(scenario_, s);
  const QString why = validate(s);
  if (!why.isEmpty()) {
    if (error) *error = why;
    return false;
  }
  undo_.push(new SetScenarioCommand(this, scenario_, s, what));
  return true;
}

void ScenarioDocument::reset(const Scenario& s, const QString& path) {
  undo_.clear();
  Q_EMIT replaced();
  set(s, false);
  if (path != path_) {
    path_ = path;
    Q_EMIT filePathChanged(path_);
  }
  baseline_ = scenario_;
  undo_.setClean();
  Q_EMIT modifiedChanged(false);
}

bool ScenarioDocument::open(const QString& path, QString* error, const std::vector<std::string>& overrides) {
  try {
    const Scenario s = loadScenario(QDir::toNativeSeparators(path).toStdString(), overrides);
    reset(s, QFileInfo(path).absoluteFilePath());
    return true;
  } catch (const std::exception& e) {
    if (error) *error = QString::fromStdString(e.what());
    return false;
  }
}

bool ScenarioDocument::save(const QString& path, QString* error) {
  const QString target = path.isEmpty() ? path_ : QFileInfo(path).absoluteFilePath();
  if (target.isEmpty()) {
    if (error) *error = tr("No file name given");
    return false;
  }
  try {
    saveScenario(scenario_, target.toStdString());
  } catch (const std::exception& e) {
    if (error) *error = QString::fromStdString(e.what());
    return false;
  }
  if (target != path_) {
    path_ = target;
    Q_EMIT filePathChanged(path_);
  }
  baseline_ = scenario_;
  undo_.setClean();
  return true;
}

void ScenarioDocument::set(const Scenario& s, bool edit) {
  scenario_ = s;
  Q_EMIT scenarioChanged();
  if (edit) Q_EMIT edited();
}

namespace {
/// Where the shipped scenarios may be: installed, next to the build, or in the sources.
QStringList scenarioFolderCandidates() {
  const QString app_dir = QCoreApplication::applicationDirPath();
  return {app_dir + QStringLiteral("/../share/spacearm/scenarios"), app_dir + QStringLiteral("/../resources/scenarios"),
          app_dir + QStringLiteral("/../../resources/scenarios"),
          QStringLiteral(SPACEARM_SOURCE_DIR "/resources/scenarios")};
}
}  // namespace

QStringList shippedScenarioFolders() {
  QStringList folders;
  for (const QString& c : scenarioFolderCandidates()) {
    const QString dir = QFileInfo(c).canonicalFilePath();
    if (!dir.isEmpty() && QFileInfo(dir).isDir() && !folders.contains(dir)) folders << dir;
  }
  return folders;
}

bool isShippedScenario(const QString& path) {
  if (path.isEmpty()) return false;
  // The folder holding the file, with links resolved (the file itself may not exist yet).
  const QString dir = QFileInfo(QFileInfo(path).absolutePath()).canonicalFilePath();
  if (dir.isEmpty()) return false;
  for (const QString& shipped : shippedScenarioFolders())
    if (dir == shipped || dir.startsWith(shipped + QLatin1Char('/'))) return true;
  return false;
}

Scenario defaultScenario(QString* path) {
  QStringList candidates;
  for (const QString& dir : scenarioFolderCandidates()) candidates << dir + QStringLiteral("/paper_square.json");
  for (const QString& c : candidates) {
    if (!QFileInfo::exists(c)) continue;
    try {
      Scenario s = loadScenario(c.toStdString());
      if (path) *path = QFileInfo(c).absoluteFilePath();
      return s;
    } catch (const std::exception&) {
      // fall through to the built-in scenario
    }
  }
  if (path) path->clear();
  return paperScenario();
}

}  // namespace spacearm::ui
