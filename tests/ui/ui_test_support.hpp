#pragma once
// Shared set-up of the UI tests: a main window with settings in a temporary INI file (never
// the user's), the paper scenario, short scenarios, and a count of the process's threads.
#include <QDir>
#include <QSettings>
#include <QTemporaryDir>
#include <QtTest>
#include <algorithm>
#include <csignal>
#include <memory>
#include <sys/resource.h>
#include <spacearm/controller.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/ui/main_window.hpp>
#include <spacearm/ui/scenario_document.hpp>

namespace spacearm::ui::test {

inline QString paperPath() { return QStringLiteral(SPACEARM_SOURCE_DIR "/resources/scenarios/paper_square.json"); }

struct Fixture {
  QTemporaryDir dir;
  std::unique_ptr<QSettings> settings;
  std::unique_ptr<MainWindow> window;

  explicit Fixture(bool show = false) {
    settings = std::make_unique<QSettings>(dir.filePath(QStringLiteral("settings.ini")), QSettings::IniFormat);
    window = std::make_unique<MainWindow>(settings.get());
    window->setUnsavedPrompt([] { return QMessageBox::Discard; });
    if (show) {
      window->resize(1400, 900);
      window->show();
      QVERIFY(QTest::qWaitForWindowExposed(window.get()));
    }
  }
  ~Fixture() {
    window.reset();  // joins the worker threads
  }
  MainWindow& w() { return *window; }
  ScenarioDocument& doc() { return *window->document(); }
};

/// Whether the core can build this controller for the paper's system.
inline bool hasController(const std::string& type) {
  try {
    Scenario s = loadScenario(paperPath().toStdString());
    s.controller.type = type;
    return makeController(s) != nullptr;
  } catch (const std::exception&) {
    return false;
  }
}

/// The paper's scenario with another controller and duration (MSAC runs in well under a
/// second; NMPC takes a few ms per call).
inline Scenario shortScenario(const std::string& controller, double duration) {
  Scenario s = loadScenario(paperPath().toStdString());
  s.controller.type = controller;
  s.simulation.duration = duration;
  return s;
}

/// While alive, writes past `bytes` in any file fail with EFBIG (RLIMIT_FSIZE, SIGXFSZ
/// ignored), as on a full disk.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    previous_handler_ = std::signal(SIGXFSZ, SIG_IGN);
    getrlimit(RLIMIT_FSIZE, &previous_);
    rlimit l = previous_;
    l.rlim_cur = bytes;
    setrlimit(RLIMIT_FSIZE, &l);
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &previous_);
    std::signal(SIGXFSZ, previous_handler_);
  }
  FileSizeLimit(const FileSizeLimit&) = delete;
  FileSizeLimit& operator=(const FileSizeLimit&) = delete;

 private:
  rlimit previous_{};
  void (*previous_handler_)(int) = nullptr;
};

/// Threads of this process (Linux: entries of /proc/self/task).
inline int threadCount() {
  return int(QDir(QStringLiteral("/proc/self/task")).entryList(QDir::Dirs | QDir::NoDotAndDotDot).size());
}

}  // namespace spacearm::ui::test
