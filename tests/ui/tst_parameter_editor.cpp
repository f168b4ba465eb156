// The parameter editor: edits reach the scenario; invalid values are refused with a message
// and the scenario stays valid.
#include <QAction>
#include <QComboBox>
#include <QLabel>
#include <QLineEdit>
#include <QUndoStack>
#include <spacearm/ui/parameter_editor.hpp>

#include "ui_test_support.hpp"

using namespace spacearm;
using namespace spacearm::ui;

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
  void loadsThePaperScenario() {
    test::Fixture f;
    QString error;
    QVERIFY2(f.w().openFile(test::paperPath(), &error), qPrintable(error));
    const Scenario& s = f.doc().scenario();
    QCOMPARE(s.system.satellite.mass, 12.9);
    QCOMPARE(s.controller.horizon, 1.0);
    QCOMPARE(s.controller.intervals, 20);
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
    QCOMPARE(f.doc().scenario().controller.horizon, 2.5);
    QCOMPARE(changed.count(), 1);
    QVERIFY(f.doc().isModified());
    QVERIFY(f.w().isWindowModified());
    QVERIFY(f.w().editor()->message().isEmpty());
    // The edit is one undoable step.
    f.doc().undoStack()->undo();
    QCOMPARE(f.doc().scenario().controller.horizon, 1.0);
    QCOMPARE(edit->text(), QStringLiteral("1"));
    f.doc().undoStack()->redo();
    QCOMPARE(f.doc().scenario().controller.horizon, 2.5);
    // Integer parameters take whole numbers.
    auto* n = qobject_cast<QLineEdit*>(f.w().editor()->field(QStringLiteral("controller.intervals")));
    type(n, QStringLiteral("40"));
    QCOMPARE(f.doc().scenario().controller.intervals, 40);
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
    QCOMPARE(f.doc().scenario().controller.intervals, 20);
    QCOMPARE(f.doc().scenario().controller.horizon, 1.0);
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
