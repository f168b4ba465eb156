// The parameter editor: edits reach the scenario; invalid values are refused with a message
// and the scenario stays valid; a refused entry goes on Escape or leaving the field.
#include <QAction>
#include <QComboBox>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QLabel>
#include <QLineEdit>
#include <QUndoStack>
#include <spacearm/controller.hpp>
#include <spacearm/parameters.hpp>
#include <spacearm/ui/parameter_editor.hpp>
#include <spacearm/ui/trajectory_designer.hpp>

#include <spacearm/dynamics.hpp>

#include <spacearm/reach.hpp>

#include "ui_test_support.hpp"

using namespace spacearm;
using namespace spacearm::ui;

namespace {

/// The leaf key paths under `prefix` of a scenario's JSON, arrays by index.
void leafKeys(const QJsonValue& v, const QString& prefix, QStringList& out) {
  if (v.isObject()) {
    const QJsonObject o = v.toObject();
    for (auto it = o.begin(); it != o.end(); ++it) leafKeys(it.value(), prefix + QLatin1Char('.') + it.key(), out);
  } else if (v.isArray()) {
    const QJsonArray a = v.toArray();
    for (int i = 0; i < a.size(); ++i) leafKeys(a[i], prefix + QLatin1Char('.') + QString::number(i), out);
  } else {
    out << prefix;
  }
}

QStringList scenarioKeys(const Scenario& s, const QString& section) {
  const QJsonObject root = QJsonDocument::fromJson(QByteArray::fromStdString(scenarioToJson(s))).object();
  QStringList keys;
  leafKeys(root.value(section), section, keys);
  return keys;
}

/// The editor names a 2-vector's elements x and y; every other array by index.
bool editorHasKey(const QStringList& editor_keys, const QString& key) {
  if (editor_keys.contains(key)) return true;
  for (const auto& [index, axis] : {std::pair{".0", ".x"}, std::pair{".1", ".y"}}) {
    const QString suffix = QLatin1String(index);
    if (key.endsWith(suffix) && editor_keys.contains(key.chopped(suffix.size()) + QLatin1String(axis))) return true;
  }
  return false;
}

/// Picks a value in a choice field as the user does: the combo box's entry, then activated.
bool pick(ParameterEditor* e, const QString& key, const QString& value) {
  auto* combo = qobject_cast<QComboBox*>(e->field(key));
  if (!combo) return false;
  const int i = combo->findData(value);
  if (i < 0) return false;
  combo->setCurrentIndex(i);
  Q_EMIT combo->activated(i);
  return true;
}

QStringList choiceValues(ParameterEditor* e, const QString& key) {
  QStringList values;
  if (auto* combo = qobject_cast<QComboBox*>(e->field(key)))
    for (int i = 0; i < combo->count(); ++i) values << combo->itemData(i).toString();
  return values;
}

}  // namespace

class TestParameterEditor : public QObject {
  Q_OBJECT
 private:
  static void type(QLineEdit* edit, const QString& text) {
    edit->setFocus();
    edit->selectAll();
    QTest::keyClicks(edit, text);
    QTest::keyClick(edit, Qt::Key_Return);
  }

 private Q_SLOTS:
  void switchingToThePlannerProposesAReachableTarget() {
    // The planner's unset target (0, 0) is the satellite's centre: the switch proposes one
    // a tenth of a metre from the end effector, which the planner accepts.
    test::Fixture f;
    QVERIFY(f.w().openFile(test::paperPath()));
    ParameterEditor* e = f.w().designer()->referenceEditor();
    QString refused;
    connect(e, &ParameterEditor::refused, this, [&](const QString&, const QString& msg) { refused = msg; });
    QVERIFY2(e->commit(QStringLiteral("reference.type"), QStringLiteral("planned")), qPrintable(refused));
    const Scenario& s = f.doc().scenario();
    QCOMPARE(QString::fromStdString(s.reference.type), QStringLiteral("planned"));
    const Vector2d ee = endEffector(s.system, s.initial.q);
    QVERIFY(std::abs((s.reference.planner.target_ee - ee).norm() - 0.1) < 1e-12);
    QVERIFY(computeReach(s.system, s.initial.q).contains(s.reference.planner.target_ee));
    QVERIFY((s.reference.planner.target_ee - s.initial.q.head<2>()).norm() > s.system.satellite.mount.norm());
  }

  void thePeriodInForceAndTheShootingIntervalAreShownBesideTheFields() {
    test::Fixture f;
    QVERIFY(f.w().openFile(test::paperPath()));
    ParameterEditor* e = f.w().editor();
    // The paper's NMPC: T = 1 s over N = 20, re-planning every 0.05 s.
    QCOMPARE(e->derivedNote(QStringLiteral("controller.horizon")), QStringLiteral("Shooting interval T/N = 0.05 s"));
    QVERIFY2(e->derivedNote(QStringLiteral("simulation.control_period")).contains(QStringLiteral("re-plans every 0.05 s")),
             qPrintable(e->derivedNote(QStringLiteral("simulation.control_period"))));
    // T = 2 s: the note follows the edit.
    QVERIFY(e->commit(QStringLiteral("controller.horizon"), QStringLiteral("2")));
    QCOMPARE(e->derivedNote(QStringLiteral("controller.intervals")), QStringLiteral("Shooting interval T/N = 0.1 s"));
    // MSAC with a period of its own: the control period field says it is not the one used.
    Scenario msac = f.doc().scenario();
    msac.controller.type = "msac";
    msac.controller.msac.gains.period = 0.002;
    QVERIFY(f.doc().apply(msac, QStringLiteral("msac")));
    const QString note = e->derivedNote(QStringLiteral("simulation.control_period"));
    QVERIFY2(note.contains(QStringLiteral("every 0.002 s")) && note.contains(QStringLiteral("not used")), qPrintable(note));
    QVERIFY(e->derivedNote(QStringLiteral("controller.horizon")).isEmpty());
    // Its own period equal to the control period: nothing to say.
    msac.controller.msac.gains.period = msac.simulation.control_period;
    QVERIFY(f.doc().apply(msac, QStringLiteral("same period")));
    QVERIFY(e->derivedNote(QStringLiteral("simulation.control_period")).isEmpty());
  }

  void loadsThePaperScenario() {
    test::Fixture f;
    QString error;
    QVERIFY2(f.w().openFile(test::paperPath(), &error), qPrintable(error));
    const Scenario& s = f.doc().scenario();
    QCOMPARE(s.system.satellite.mass, 12.9);
    QCOMPARE(s.controller.nmpc.horizon, 1.0);
    QCOMPARE(s.controller.nmpc.intervals, 20);
    auto* edit = qobject_cast<QLineEdit*>(f.w().editor()->field(QStringLiteral("controller.horizon")));
    QVERIFY(edit);
    QCOMPARE(edit->text(), QStringLiteral("1"));
    QVERIFY(!f.doc().isModified());
  }

  void linksAreAddedAndRemovedAsUndoableSteps() {
    test::Fixture f(true);
    QVERIFY(f.w().openFile(test::paperPath()));
    auto* add = f.w().findChild<QAction*>(QStringLiteral("addLinkAction"));
    auto* remove = f.w().findChild<QAction*>(QStringLiteral("removeLinkAction"));
    QVERIFY(add && remove);
    add->trigger();
    QCOMPARE(f.doc().scenario().system.joints(), 3);
    QCOMPARE(int(f.doc().scenario().initial.q.size()), 6);
    QVERIFY(f.w().editor()->field(QStringLiteral("system.links.2.mass")));
    f.doc().undoStack()->undo();
    QCOMPARE(f.doc().scenario().system.joints(), 2);
    QVERIFY(!f.w().editor()->field(QStringLiteral("system.links.2.mass")));
    remove->trigger();
    QCOMPARE(f.doc().scenario().system.joints(), 1);
    remove->trigger();  // the last link stays, with a message
    QCOMPARE(f.doc().scenario().system.joints(), 1);
  }

  void horizonEditChangesTheScenario() {
    test::Fixture f(true);
    QVERIFY(f.w().openFile(test::paperPath()));
    QSignalSpy changed(f.doc().undoStack(), &QUndoStack::indexChanged);
    auto* edit = qobject_cast<QLineEdit*>(f.w().editor()->field(QStringLiteral("controller.horizon")));
    QVERIFY(edit);
    type(edit, QStringLiteral("2.5"));
    QCOMPARE(f.doc().scenario().controller.nmpc.horizon, 2.5);
    QCOMPARE(changed.count(), 1);
    QVERIFY(f.doc().isModified());
    QVERIFY(f.w().isWindowModified());
    QVERIFY(f.w().editor()->message().isEmpty());
    // The edit is one undoable step.
    f.doc().undoStack()->undo();
    QCOMPARE(f.doc().scenario().controller.nmpc.horizon, 1.0);
    QCOMPARE(edit->text(), QStringLiteral("1"));
    f.doc().undoStack()->redo();
    QCOMPARE(f.doc().scenario().controller.nmpc.horizon, 2.5);
    // Integer parameters take whole numbers.
    auto* n = qobject_cast<QLineEdit*>(f.w().editor()->field(QStringLiteral("controller.intervals")));
    type(n, QStringLiteral("40"));
    QCOMPARE(f.doc().scenario().controller.nmpc.intervals, 40);
  }

  void negativeMassIsRefused() {
    test::Fixture f(true);
    QVERIFY(f.w().openFile(test::paperPath()));
    QSignalSpy refused(f.w().editor(), &ParameterEditor::refused);
    auto* edit = qobject_cast<QLineEdit*>(f.w().editor()->field(QStringLiteral("system.satellite.mass")));
    QVERIFY(edit);
    type(edit, QStringLiteral("-3"));
    QCOMPARE(refused.count(), 1);
    QCOMPARE(f.doc().scenario().system.satellite.mass, 12.9);
    QVERIFY(!f.doc().isModified());
    const QString msg = f.w().editor()->message();
    QVERIFY2(msg.contains(QStringLiteral("mass")), qPrintable(msg));
    QVERIFY2(msg.contains(QStringLiteral("greater than 0")), qPrintable(msg));
    QVERIFY(edit->property("invalid").toBool());
    QVERIFY(ScenarioDocument::validate(f.doc().scenario()).isEmpty());
    // The message is visible to the user.
    auto* label = f.w().editor()->findChild<QLabel*>(QStringLiteral("validationMessage"));
    QVERIFY(label && label->isVisible());
    QCOMPARE(label->text(), msg);
    // Correcting the value clears the mark.
    type(edit, QStringLiteral("13.5"));
    QCOMPARE(f.doc().scenario().system.satellite.mass, 13.5);
    QVERIFY(!edit->property("invalid").toBool());
    QVERIFY(f.w().editor()->message().isEmpty());
  }

  void refusedValueGoesOnEscapeOrLeavingTheField() {
    test::Fixture f(true);
    QVERIFY(f.w().openFile(test::paperPath()));
    QApplication::setActiveWindow(&f.w());
    QVERIFY(QTest::qWaitForWindowActive(&f.w()));
    ParameterEditor* e = f.w().editor();
    auto* mass = qobject_cast<QLineEdit*>(e->field(QStringLiteral("system.satellite.mass")));
    auto* horizon = qobject_cast<QLineEdit*>(e->field(QStringLiteral("controller.horizon")));
    QVERIFY(mass && horizon);
    QVERIFY(e->showField(QStringLiteral("system.satellite.mass")));
    // As the user does: double-click into the field, replace the value, Enter.
    QTest::mouseDClick(mass, Qt::LeftButton, Qt::NoModifier, mass->rect().center());
    QVERIFY(mass->hasFocus());
    mass->selectAll();
    QTest::keyClicks(mass, QStringLiteral("-5"));
    QTest::keyClick(mass, Qt::Key_Return);
    QCOMPARE(f.doc().scenario().system.satellite.mass, 12.9);
    QCOMPARE(mass->text(), QStringLiteral("-5"));  // refused, shown marked until given up
    QVERIFY(mass->property("invalid").toBool());
    const QString msg = e->message();
    QVERIFY(!msg.isEmpty());
    // Escape gives the refused value up: the field shows the scenario's value again.
    QTest::keyClick(mass, Qt::Key_Escape);
    QCOMPARE(mass->text(), QStringLiteral("12.9"));
    QVERIFY(!mass->property("invalid").toBool());
    QCOMPARE(e->message(), msg);  // the explanation stays until the next edit
    // ... and the field lets go of the keyboard: later typing does not land in it.
    QVERIFY(!mass->hasFocus());
    QWidget* target = QApplication::focusWidget() ? QApplication::focusWidget() : &f.w();
    QTest::keyClicks(target, QStringLiteral("77"));
    QTest::keyClick(target, Qt::Key_Return);
    QCOMPARE(mass->text(), QStringLiteral("12.9"));
    QCOMPARE(f.doc().scenario().system.satellite.mass, 12.9);
    QVERIFY(!f.doc().isModified());

    // Leaving the field after a refused value: Horizon T = 0, then on to another field.
    QVERIFY(e->showField(QStringLiteral("controller.horizon")));
    QTest::mouseDClick(horizon, Qt::LeftButton, Qt::NoModifier, horizon->rect().center());
    QVERIFY(horizon->hasFocus());
    horizon->selectAll();
    QSignalSpy refused(e, &ParameterEditor::refused);
    QTest::keyClicks(horizon, QStringLiteral("0"));
    QTest::keyClick(horizon, Qt::Key_Return);
    QCOMPARE(f.doc().scenario().controller.nmpc.horizon, 1.0);
    QVERIFY(horizon->property("invalid").toBool());
    QCOMPARE(refused.count(), 1);
    auto* intervals = qobject_cast<QLineEdit*>(e->field(QStringLiteral("controller.intervals")));
    QVERIFY(intervals);
    intervals->setFocus(Qt::MouseFocusReason);
    QVERIFY(intervals->hasFocus());
    QCOMPARE(horizon->text(), QStringLiteral("1"));
    QVERIFY(!horizon->property("invalid").toBool());
    QCOMPARE(refused.count(), 1);  // refused once, not again on the way out
    // Typed and left without Enter: committed on the way out, refused, and not left behind.
    horizon->setFocus(Qt::MouseFocusReason);
    horizon->selectAll();
    QTest::keyClicks(horizon, QStringLiteral("-2"));
    mass->setFocus(Qt::MouseFocusReason);
    QVERIFY(e->message().contains(QStringLiteral("-2")));
    QCOMPARE(horizon->text(), QStringLiteral("1"));
    QVERIFY(!horizon->property("invalid").toBool());
    QCOMPARE(f.doc().scenario().controller.nmpc.horizon, 1.0);
  }

  void otherBadValuesAreRefused() {
    test::Fixture f;
    QVERIFY(f.w().openFile(test::paperPath()));
    ParameterEditor* e = f.w().editor();
    QVERIFY(!e->commit(QStringLiteral("controller.intervals"), QStringLiteral("0")));
    QVERIFY(e->message().contains(QStringLiteral("at least 1")));
    QVERIFY(!e->commit(QStringLiteral("controller.intervals"), QStringLiteral("2.5")));
    QVERIFY(e->message().contains(QStringLiteral("whole number")));
    QVERIFY(!e->commit(QStringLiteral("controller.horizon"), QStringLiteral("0")));
    QVERIFY(!e->commit(QStringLiteral("controller.horizon"), QStringLiteral("abc")));
    QVERIFY(e->message().contains(QStringLiteral("not a number")));
    QVERIFY(!e->commit(QStringLiteral("controller.horizon"), QStringLiteral("nan")));
    QVERIFY(!e->commit(QStringLiteral("controller.weights.ee_position.x"), QStringLiteral("-1")));
    QVERIFY(!e->commit(QStringLiteral("system.links.1.length"), QStringLiteral("-0.6")));
    QCOMPARE(f.doc().scenario().controller.nmpc.intervals, 20);
    QCOMPARE(f.doc().scenario().controller.nmpc.horizon, 1.0);
    QVERIFY(!f.doc().isModified());
    // A unicode minus and a decimal comma are read as the user meant them.
    QVERIFY(e->commit(QStringLiteral("initial_state.joints.1"), QStringLiteral("\u22120,25")));
    QCOMPARE(f.doc().scenario().initial.q(4), -0.25);
  }

  void choicesAndFlags() {
    test::Fixture f;
    QVERIFY(f.w().openFile(test::paperPath()));
    ParameterEditor* e = f.w().editor();
    QVERIFY(e->commit(QStringLiteral("controller.type"), QStringLiteral("msac")));
    QCOMPARE(f.doc().scenario().controller.type, std::string("msac"));
    auto* combo = qobject_cast<QComboBox*>(e->field(QStringLiteral("controller.type")));
    QVERIFY(combo);
    QCOMPARE(combo->currentData().toString(), QStringLiteral("msac"));
    QVERIFY(!e->commit(QStringLiteral("controller.type"), QStringLiteral("pid")));
    QVERIFY(e->commit(QStringLiteral("plant"), QStringLiteral("1")));
    QVERIFY(f.doc().scenario().plant.has_value());
    // The plant's rows appear once it exists.
    QVERIFY(e->field(QStringLiteral("plant.satellite.mass")));
    QVERIFY(e->commit(QStringLiteral("plant.satellite.mass"), QStringLiteral("14")));
    QCOMPARE(f.doc().scenario().plant->satellite.mass, 14.0);
    QCOMPARE(f.doc().scenario().system.satellite.mass, 12.9);
    QVERIFY(!e->commit(QStringLiteral("plant.links.0.mass"), QStringLiteral("0")));
  }

  void solverChoicesReachTheScenario() {
    test::Fixture f(true);
    QVERIFY(f.w().openFile(test::paperPath()));
    ParameterEditor* e = f.w().editor();
    QCOMPARE(choiceValues(e, QStringLiteral("controller.solver.method")),
             QStringList({QStringLiteral("ipopt"), QStringLiteral("rti"), QStringLiteral("sqp")}));
    QCOMPARE(choiceValues(e, QStringLiteral("controller.solver.budget")),
             QStringList({QStringLiteral("iterations"), QStringLiteral("wall_clock")}));
    QCOMPARE(choiceValues(e, QStringLiteral("controller.solver.prediction")),
             QStringList({QStringLiteral("reduced"), QStringLiteral("full")}));
    auto solver = [&f]() -> const NmpcSolverSpec& { return f.doc().scenario().controller.nmpc.solver; };
    for (const char* method : {"rti", "sqp", "ipopt"}) {
      QVERIFY2(pick(e, QStringLiteral("controller.solver.method"), QLatin1String(method)), method);
      QCOMPARE(solver().method, std::string(method));
      QVERIFY2(QString::fromStdString(scenarioToJson(f.doc().scenario()))
                   .contains(QStringLiteral("\"method\": \"%1\"").arg(QLatin1String(method))),
               method);
    }
    QVERIFY(pick(e, QStringLiteral("controller.solver.budget"), QStringLiteral("wall_clock")));
    QCOMPARE(solver().budget, std::string("wall_clock"));
    QVERIFY(pick(e, QStringLiteral("controller.solver.budget"), QStringLiteral("iterations")));
    QCOMPARE(solver().budget, std::string("iterations"));
    QVERIFY(pick(e, QStringLiteral("controller.solver.prediction"), QStringLiteral("full")));
    QCOMPARE(solver().prediction, std::string("full"));
    QVERIFY(pick(e, QStringLiteral("controller.solver.prediction"), QStringLiteral("reduced")));
    QCOMPARE(solver().prediction, std::string("reduced"));
    QVERIFY(!e->commit(QStringLiteral("controller.solver.method"), QStringLiteral("newton")));
    QVERIFY2(e->message().contains(QStringLiteral("ipopt, rti, sqp")), qPrintable(e->message()));
    // Each pick is one undoable step.
    f.doc().undoStack()->undo();
    QCOMPARE(solver().prediction, std::string("full"));
  }

  void solverCombinationsAreCheckedByTheCore() {
    test::Fixture f(true);
    QVERIFY(f.w().openFile(test::paperPath()));
    ParameterEditor* e = f.w().editor();
    // The exact Hessian needs the full prediction model: the core says so, the combo stays.
    QCOMPARE(f.doc().scenario().controller.nmpc.solver.prediction, std::string("reduced"));
    QSignalSpy refused(e, &ParameterEditor::refused);
    QVERIFY(pick(e, QStringLiteral("controller.solver.hessian"), QStringLiteral("exact")));
    QCOMPARE(refused.count(), 1);
    QCOMPARE(f.doc().scenario().controller.nmpc.solver.hessian, std::string("gauss_newton"));
    QVERIFY2(e->message().contains(QStringLiteral("prediction")) && e->message().contains(QStringLiteral("full")),
             qPrintable(e->message()));
    auto* hessian = qobject_cast<QComboBox*>(e->field(QStringLiteral("controller.solver.hessian")));
    QCOMPARE(hessian->currentData().toString(), QStringLiteral("gauss_newton"));
    QVERIFY(e->commit(QStringLiteral("controller.solver.prediction"), QStringLiteral("full")));
    QVERIFY(e->commit(QStringLiteral("controller.solver.hessian"), QStringLiteral("exact")));
    QCOMPARE(f.doc().scenario().controller.nmpc.solver.hessian, std::string("exact"));
    // A wall-clock budget must fit in the control period (50 ms).
    QVERIFY(e->commit(QStringLiteral("controller.solver.budget"), QStringLiteral("wall_clock")));
    QVERIFY(!e->commit(QStringLiteral("controller.solver.max_time_ms"), QStringLiteral("80")));
    QVERIFY2(e->message().contains(QStringLiteral("control period")), qPrintable(e->message()));
    QCOMPARE(f.doc().scenario().controller.nmpc.solver.max_time_ms, 40.0);
    // NMPC refuses a control period longer than its shooting interval T/N = 0.05 s.
    QVERIFY(!e->commit(QStringLiteral("simulation.control_period"), QStringLiteral("0.1")));
    QVERIFY2(e->message().contains(QStringLiteral("shooting interval")), qPrintable(e->message()));
    QCOMPARE(f.doc().scenario().simulation.control_period, 0.05);
    qInfo("refused: %s", qPrintable(e->message()));
  }

  void delayChoicesReachTheScenario() {
    test::Fixture f(true);
    QVERIFY(f.w().openFile(test::paperPath()));
    ParameterEditor* e = f.w().editor();
    auto sim = [&f]() -> const SimulationSpec& { return f.doc().scenario().simulation; };
    QCOMPARE(choiceValues(e, QStringLiteral("simulation.delay")),
             QStringList({QStringLiteral("none"), QStringLiteral("one_period"), QStringLiteral("seconds")}));
    auto* seconds = qobject_cast<QLineEdit*>(e->field(QStringLiteral("simulation.delay_seconds")));
    QVERIFY(seconds);
    QCOMPARE(sim().delay, std::string("none"));

    QVERIFY(pick(e, QStringLiteral("simulation.delay"), QStringLiteral("one_period")));
    QCOMPARE(sim().delay, std::string("one_period"));
    QVERIFY(QString::fromStdString(scenarioToJson(f.doc().scenario()))
                .contains(QStringLiteral("\"delay\": \"one_period\"")));

    // A fixed delay starts at one control period and is edited in seconds.
    QVERIFY(pick(e, QStringLiteral("simulation.delay"), QStringLiteral("seconds")));
    QCOMPARE(sim().delay, std::string("seconds"));
    QCOMPARE(sim().delay_seconds, 0.05);
    QCOMPARE(seconds->text(), QStringLiteral("0.05"));
    type(seconds, QStringLiteral("0.02"));
    QCOMPARE(sim().delay_seconds, 0.02);
    QVERIFY(QString::fromStdString(scenarioToJson(f.doc().scenario())).contains(QStringLiteral("\"delay\": 0.02")));
    // Off the plant step: refused with the core's reason.
    type(seconds, QStringLiteral("0.0015"));
    QCOMPARE(sim().delay_seconds, 0.02);
    QVERIFY2(e->message().contains(QStringLiteral("multiple of simulation.step")), qPrintable(e->message()));
    QVERIFY(seconds->property("invalid").toBool());
    // Zero seconds is no delay, as in the file.
    type(seconds, QStringLiteral("0"));
    QCOMPARE(sim().delay, std::string("none"));
    auto* delay = qobject_cast<QComboBox*>(e->field(QStringLiteral("simulation.delay")));
    QCOMPARE(delay->currentData().toString(), QStringLiteral("none"));
    // Typing seconds while the choice is none selects a fixed delay.
    type(seconds, QStringLiteral("0.1"));
    QCOMPARE(sim().delay, std::string("seconds"));
    QCOMPARE(delay->currentData().toString(), QStringLiteral("seconds"));
    QVERIFY(pick(e, QStringLiteral("simulation.delay"), QStringLiteral("none")));
    QCOMPARE(sim().delay_seconds, 0.0);
    QCOMPARE(seconds->text(), QStringLiteral("0"));
  }

  void msacPeriodReachesTheScenario() {
    test::Fixture f;
    QVERIFY(f.w().openFile(test::paperPath()));
    ParameterEditor* e = f.w().editor();
    auto* period = qobject_cast<QLineEdit*>(e->field(QStringLiteral("controller.gains.period")));
    QVERIFY(period);
    QCOMPARE(period->text(), QStringLiteral("0.002"));
    QVERIFY(e->commit(QStringLiteral("controller.type"), QStringLiteral("msac")));
    QVERIFY(e->commit(QStringLiteral("controller.gains.period"), QStringLiteral("0.005")));
    QCOMPARE(f.doc().scenario().controller.msac.gains.period, 0.005);
    QVERIFY(!e->commit(QStringLiteral("controller.gains.period"), QStringLiteral("0")));
    QVERIFY2(e->message().contains(QStringLiteral("MSAC period must be greater than 0")), qPrintable(e->message()));
  }

  void everyScenarioKeyHasAField() {
    // Every key the scenario file holds for each controller type and the simulation can be
    // edited in the studio.
    test::Fixture f;
    const QStringList editor_keys = f.w().editor()->keys();
    Scenario nmpc = paperScenario();
    nmpc.controller.type = "nmpc";
    QStringList keys = scenarioKeys(nmpc, QStringLiteral("simulation"));
    // Every registered controller type's section, each declared with its factory.
    for (const std::string& type : registeredControllers()) {
      Scenario s = paperScenario();
      s.controller.type = type;
      keys += scenarioKeys(s, QStringLiteral("controller"));
    }
    QVERIFY(keys.contains(QStringLiteral("controller.pd.kp")));
    keys.removeDuplicates();
    QVERIFY(keys.contains(QStringLiteral("controller.solver.method")));
    QVERIFY(keys.contains(QStringLiteral("controller.gains.period")));
    QVERIFY(keys.contains(QStringLiteral("simulation.delay")));
    QStringList missing;
    for (const QString& k : keys)
      if (!editorHasKey(editor_keys, k)) missing << k;
    QVERIFY2(missing.isEmpty(),
             qPrintable(QStringLiteral("no editor field for ") + missing.join(QStringLiteral(", "))));
    // And every field of these sections stands for a key of the file.
    for (const QString& k : editor_keys) {
      if (!k.startsWith(QLatin1String("controller.")) && !k.startsWith(QLatin1String("simulation."))) continue;
      if (k == QLatin1String("simulation.delay_seconds")) continue;  // the number of simulation.delay
      bool found = false;
      for (const QString& file_key : keys) found = found || editorHasKey({k}, file_key);
      QVERIFY2(found, qPrintable(k));
    }
    qInfo("%lld file keys of controller and simulation, all in the editor", qint64(keys.size()));
  }

  void statusBarShowsTheSolverInForce() {
    test::Fixture f(true);
    QVERIFY(f.w().openFile(test::paperPath()));
    auto* label = f.w().findChild<QLabel*>(QStringLiteral("solverLabel"));
    QVERIFY(label);
    QVERIFY2(label->text().contains(QStringLiteral("RTI")), qPrintable(label->text()));
    QVERIFY2(label->text().contains(QStringLiteral("budget: iterations")), qPrintable(label->text()));
    ParameterEditor* e = f.w().editor();
    QVERIFY(e->commit(QStringLiteral("controller.solver.method"), QStringLiteral("ipopt")));
    QVERIFY2(label->text().contains(QStringLiteral("Ipopt")), qPrintable(label->text()));
    QVERIFY(e->commit(QStringLiteral("controller.solver.method"), QStringLiteral("rti")));
    QVERIFY(e->commit(QStringLiteral("controller.solver.budget"), QStringLiteral("wall_clock")));
    QVERIFY2(label->text().contains(QStringLiteral("RTI")), qPrintable(label->text()));
    QVERIFY2(label->text().contains(QStringLiteral("wall clock 40 ms")), qPrintable(label->text()));
    QVERIFY(label->isVisible());
    // MSAC has no solver to show.
    QVERIFY(e->commit(QStringLiteral("controller.type"), QStringLiteral("msac")));
    QVERIFY(!label->isVisible());
  }

  void declaredParametersHaveTheirFieldsAndRanges() {
    // The controller's and the simulation's declared parameters, and the reference's that
    // apply, are in the editor with the declaration's range, unit and kind.
    test::Fixture f;
    const Scenario& s = f.doc().scenario();
    std::vector<ParamSpec> specs = ParameterEditor::specs(s, ParameterEditor::Sections::Model);
    const auto reference = ParameterEditor::specs(s, ParameterEditor::Sections::Reference);
    specs.insert(specs.end(), reference.begin(), reference.end());
    // The scenario's own parameters (every link's, the plant's once there is one), and both
    // controllers' whichever is selected.
    // (Those of a planar scenario: the studio's are.)
    std::vector<Parameter> expected = parametersOf(s);
    for (const Parameter& d : scenarioParameters()) {
      bool planar = false;
      for (const std::string& type : registeredControllers()) {
        Scenario probe = s;
        probe.controller.type = type;
        planar = planar || d.appliesTo(probe);
      }
      if (!d.isTemplate() && !d.appliesTo(s) && planar &&
          (d.key.rfind("controller.", 0) == 0 || d.key.rfind("simulation.", 0) == 0))
        expected.push_back(d);
    }
    int checked = 0;
    for (const Parameter& d : expected) {
      if (d.group == "Disturbances") continue;  // set in the file; not edited in the studio
      const auto it = std::find_if(specs.begin(), specs.end(),
                                   [&](const ParamSpec& p) { return p.key == QString::fromStdString(d.key); });
      QVERIFY2(it != specs.end(), d.key.c_str());
      QCOMPARE(it->unit, QString::fromStdString(d.unit));
      QCOMPARE(it->min, d.min);
      QCOMPARE(it->max, d.max);
      QCOMPARE(it->min_exclusive, d.min_exclusive);
      QCOMPARE(it->kind == ParamSpec::Kind::Choice, d.type == Parameter::Type::Choice);
      ++checked;
    }
    QVERIFY(checked > 60);
  }

  void everyFieldShowsItsUnitAndRange() {
    test::Fixture f;
    ParameterEditor* e = f.w().editor();
    QVERIFY(e->keys().size() > 30);
    for (const ParamSpec& p : ParameterEditor::specs(f.doc().scenario(), ParameterEditor::Sections::Model)) {
      QWidget* w = e->field(p.key);
      QVERIFY2(w, qPrintable(p.key));
      if (p.kind == ParamSpec::Kind::Real) QVERIFY2(w->toolTip().contains(QStringLiteral("Range")), qPrintable(p.key));
    }
  }
};

QTEST_MAIN(TestParameterEditor)
#include "tst_parameter_editor.moc"
