#include <QCheckBox>
#include <QComboBox>
#include <QFocusEvent>
#include <QHeaderView>
#include <QKeyEvent>
#include <QLabel>
#include <QLineEdit>
#include <QLocale>
#include <QStyle>
#include <QTreeWidget>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <spacearm/dynamics.hpp>
#include <spacearm/parameters.hpp>
#include <spacearm/ui/parameter_editor.hpp>
#include <spacearm/ui/scenario_document.hpp>
#include <spacearm/ui/theme.hpp>

namespace spacearm::ui {

namespace {

using Kind = ParamSpec::Kind;

ParamSpec real(const QString& key, const QString& group, const QString& label, const QString& unit, double min,
               double max, bool min_exclusive, std::function<double(const Scenario&)> get,
               std::function<void(Scenario&, double)> set, const QString& help = {}) {
  ParamSpec p;
  p.key = key;
  p.group = group;
  p.label = label;
  p.unit = unit;
  p.kind = Kind::Real;
  p.min = min;
  p.max = max;
  p.min_exclusive = min_exclusive;
  p.get = std::move(get);
  p.set = std::move(set);
  p.help = help;
  return p;
}

ParamSpec flag(const QString& key, const QString& group, const QString& label,
               std::function<double(const Scenario&)> get, std::function<void(Scenario&, double)> set,
               const QString& help = {}) {
  ParamSpec p = real(key, group, label, QString(), 0, 1, false, std::move(get), std::move(set), help);
  p.kind = Kind::Flag;
  return p;
}

ParamSpec choice(const QString& key, const QString& group, const QString& label, QStringList values, QStringList labels,
                 std::function<QString(const Scenario&)> get, std::function<void(Scenario&, const QString&)> set,
                 const QString& help = {}) {
  ParamSpec p;
  p.key = key;
  p.group = group;
  p.label = label;
  p.kind = Kind::Choice;
  p.choices = std::move(values);
  p.choice_labels = std::move(labels);
  p.get_text = std::move(get);
  p.set_text = std::move(set);
  p.help = help;
  return p;
}

/// A number field. Escape, or leaving the field, gives up a refused entry: `give_up` puts
/// the scenario's value back, so the field never shows a number the scenario does not hold.
class ValueEdit : public QLineEdit {
 public:
  std::function<void()> give_up;

 protected:
  void keyPressEvent(QKeyEvent* event) override {
    if (event->key() == Qt::Key_Escape && event->modifiers() == Qt::NoModifier) {
      if (give_up) give_up();
      clearFocus();  // typing meant elsewhere must not land here
      return;
    }
    QLineEdit::keyPressEvent(event);
  }
  void focusOutEvent(QFocusEvent* event) override {
    QLineEdit::focusOutEvent(event);  // commits what was typed (editingFinished)
    // A context menu of the field itself is not leaving it.
    if (event->reason() != Qt::PopupFocusReason && property("invalid").toBool() && give_up) give_up();
  }
};

QString fmt(double v) {
  if (v == 0) return QStringLiteral("0");
  return QLocale::c().toString(v, 'g', 7);
}

QString qs(const std::string& s) { return QString::fromStdString(s); }

const QString kRad = QStringLiteral("rad");
const QString kM = QStringLiteral("m");
const QString kKg = QStringLiteral("kg");
const QString kKgM2 = QStringLiteral("kg\u00b7m\u00b2");
const QString kNm = QStringLiteral("N\u00b7m");
const QString kS = QStringLiteral("s");

void systemSpecs(std::vector<ParamSpec>& out, const Scenario& s, bool plant) {
  const QString prefix = plant ? QStringLiteral("plant") : QStringLiteral("system");
  const QString gsat = plant ? QObject::tr("Plant mismatch") : QObject::tr("Satellite");
  auto sys = [plant](Scenario& sc) -> SystemParams& { return plant ? *sc.plant : sc.system; };
  auto csys = [plant](const Scenario& sc) -> const SystemParams& { return plant ? *sc.plant : sc.system; };
  const QString who = plant ? QObject::tr("Plant ") : QString();
  out.push_back(real(
      prefix + ".satellite.mass", gsat, who + QObject::tr("Satellite mass m_s"), kKg, 0, 1e6, true,
      [=](const Scenario& sc) { return csys(sc).satellite.mass; },
      [=](Scenario& sc, double v) { sys(sc).satellite.mass = v; }));
  out.push_back(real(
      prefix + ".satellite.inertia", gsat, who + QObject::tr("Satellite inertia I_s"), kKgM2, 0, 1e6, true,
      [=](const Scenario& sc) { return csys(sc).satellite.inertia; },
      [=](Scenario& sc, double v) { sys(sc).satellite.inertia = v; },
      QObject::tr("About the satellite's centre of mass")));
  if (!plant) {
    out.push_back(real(
        "system.satellite.mount.x", gsat, QObject::tr("Mount r_g x"), kM, -20, 20, false,
        [](const Scenario& sc) { return sc.system.satellite.mount.x(); },
        [](Scenario& sc, double v) { sc.system.satellite.mount.x() = v; },
        QObject::tr("First joint in the satellite frame")));
    out.push_back(real(
        "system.satellite.mount.y", gsat, QObject::tr("Mount r_g y"), kM, -20, 20, false,
        [](const Scenario& sc) { return sc.system.satellite.mount.y(); },
        [](Scenario& sc, double v) { sc.system.satellite.mount.y() = v; }));
  }
  const int n = plant ? s.plant->joints() : s.system.joints();
  for (int i = 0; i < n; ++i) {
    const QString g = plant ? gsat : QObject::tr("Link %1").arg(i + 1);
    const QString k = QStringLiteral("%1.links.%2").arg(prefix).arg(i);
    const QString l = plant ? QObject::tr("Link %1 ").arg(i + 1) : QString();
    out.push_back(real(
        k + ".mass", g, who + l + QObject::tr("mass m_%1").arg(i + 1), kKg, 0, 1e6, true,
        [=](const Scenario& sc) { return csys(sc).links[i].mass; },
        [=](Scenario& sc, double v) { sys(sc).links[i].mass = v; }));
    out.push_back(real(
        k + ".inertia", g, who + l + QObject::tr("inertia I_%1").arg(i + 1), kKgM2, 0, 1e6, true,
        [=](const Scenario& sc) { return csys(sc).links[i].inertia; },
        [=](Scenario& sc, double v) { sys(sc).links[i].inertia = v; }, QObject::tr("About the link's centre of mass")));
    if (plant) continue;
    out.push_back(real(
        k + ".length", g, QObject::tr("length l_%1").arg(i + 1), kM, 0, 50, true,
        [=](const Scenario& sc) { return sc.system.links[i].length; },
        [=](Scenario& sc, double v) { sc.system.links[i].length = v; },
        QObject::tr("Joint to the next joint (or the end effector)")));
    out.push_back(real(
        k + ".com", g, QObject::tr("centre of mass c_%1").arg(i + 1), kM, 0, 50, false,
        [=](const Scenario& sc) { return sc.system.links[i].com; },
        [=](Scenario& sc, double v) { sc.system.links[i].com = v; },
        QObject::tr("Distance of the centre of mass from the link's own joint")));
    out.push_back(real(
        QStringLiteral("system.torque_limit.%1").arg(i), g, QObject::tr("torque limit |u_%1|").arg(i + 1), kNm, 0, 1e5,
        true, [=](const Scenario& sc) { return i < sc.system.torque_limit.size() ? sc.system.torque_limit(i) : 0.0; },
        [=](Scenario& sc, double v) {
          if (sc.system.torque_limit.size() != sc.system.joints())
            sc.system.torque_limit = VectorXd::Constant(sc.system.joints(), v);
          sc.system.torque_limit(i) = v;
          if (sc.plant && sc.plant->torque_limit.size() == sc.system.torque_limit.size()) sc.plant->torque_limit(i) = v;
        }));
  }
}

/// The rows of the parameters declared in core for `groups`, in their declared order;
/// with `applicable_only`, only those that apply to s (a reference type's own settings).
void declared(std::vector<ParamSpec>& out, const Scenario& s, std::initializer_list<const char*> groups,
              bool applicable_only) {
  for (const char* group : groups)
    for (const Parameter& d : scenarioParameters()) {
      if (d.group != group || (applicable_only && !d.appliesTo(s))) continue;
      ParamSpec p;
      p.key = qs(d.key);
      p.group = QObject::tr(group);
      p.label = qs(d.label);
      p.unit = qs(d.unit);
      p.min = d.min;
      p.max = d.max;
      p.min_exclusive = d.min_exclusive;
      p.help = qs(d.doc);
      switch (d.type) {
        case Parameter::Type::Number: p.kind = Kind::Real; break;
        case Parameter::Type::Integer: p.kind = Kind::Integer; break;
        case Parameter::Type::Boolean: p.kind = Kind::Flag; break;
        case Parameter::Type::Choice: p.kind = Kind::Choice; break;
      }
      if (d.type == Parameter::Type::Choice) {
        for (const auto& c : d.choices) p.choices << qs(c);
        for (const auto& c : d.choice_labels) p.choice_labels << qs(c);
        p.get_text = [&d](const Scenario& sc) { return qs(d.get_text(sc)); };
        p.set_text = [&d](Scenario& sc, const QString& v) { d.set_text(sc, v.toStdString()); };
      } else {
        p.get = d.get;
        p.set = d.set;
      }
      out.push_back(std::move(p));
    }
}

}  // namespace

std::vector<ParamSpec> ParameterEditor::specs(const Scenario& s, Sections sections) {
  std::vector<ParamSpec> out;
  if (sections == Sections::Model) {
    systemSpecs(out, s, false);

    const QString gp = tr("Plant mismatch");
    out.push_back(flag(
        "plant", gp, tr("Plant differs from model"), [](const Scenario& sc) { return sc.plant ? 1.0 : 0.0; },
        [](Scenario& sc, double v) {
          if (v > 0.5 && !sc.plant) sc.plant = sc.system;
          if (v < 0.5) sc.plant.reset();
        },
        tr("Simulate a real system whose masses and inertias differ from the controller's model")));
    if (s.plant) systemSpecs(out, s, true);

    const QString gi = tr("Initial state");
    const char* base_names[3] = {"x_s", "y_s", "\u0398_s"};
    for (int k = 0; k < s.system.dofs(); ++k) {
      const bool angle = k >= 2;
      QString label =
          k < 3 ? tr("Satellite %1").arg(QString::fromUtf8(base_names[k])) : tr("Joint angle \u03b8_%1").arg(k - 2);
      const QString key =
          k < 3 ? QStringLiteral("initial_state.base.%1").arg(k) : QStringLiteral("initial_state.joints.%1").arg(k - 3);
      out.push_back(real(
          key, gi, label, angle ? kRad : kM, angle ? -2 * M_PI : -1e3, angle ? 2 * M_PI : 1e3, false,
          [k](const Scenario& sc) { return k < sc.initial.q.size() ? sc.initial.q(k) : 0.0; },
          [k](Scenario& sc, double v) {
            if (sc.initial.q.size() != sc.system.dofs()) sc.initial.q = VectorXd::Zero(sc.system.dofs());
            sc.initial.q(k) = v;
          },
          tr("Generalized position at t = 0 (the system starts at rest)")));
    }

    declared(out, s, {"Controller", "NMPC", "MSAC", "Simulation"}, false);
    const QString gs = tr("Simulation");
    out.push_back(choice(
        "simulation.delay", gs, tr("Actuation delay"), {"none", "one_period", "seconds"},
        {tr("None"), tr("One period"), tr("Fixed (below)")},
        [](const Scenario& sc) { return qs(sc.simulation.delay); },
        [](Scenario& sc, const QString& v) {
          sc.simulation.delay = v.toStdString();
          if (v != QLatin1String("seconds")) {
            sc.simulation.delay_seconds = 0.0;
          } else if (sc.simulation.delay_seconds <= 0) {
            // A fixed delay of zero is no delay: start from one control period, on a plant step.
            const double step = sc.simulation.step;
            sc.simulation.delay_seconds = std::max(1.0, std::round(sc.simulation.control_period / step)) * step;
          }
        },
        tr("The torque computed at a control instant acts from that instant plus the delay; one controller "
           "period is MSAC's own period under MSAC, else the control period")));
    out.push_back(real(
        "simulation.delay_seconds", gs, tr("Delay"), kS, 0, 10, false,
        [](const Scenario& sc) { return sc.simulation.delay == "seconds" ? sc.simulation.delay_seconds : 0.0; },
        [](Scenario& sc, double v) {
          // As in the file: a number of seconds is a fixed delay, and zero is none.
          sc.simulation.delay = v > 0 ? "seconds" : "none";
          sc.simulation.delay_seconds = v > 0 ? v : 0.0;
        },
        tr("The fixed actuation delay (a whole multiple of the plant step); in the file, simulation.delay "
           "as a number")));
  } else {
    declared(out, s, {"Reference", "Planner"}, true);
    const QString gr = tr("Reference");
    const std::string& t = s.reference.type;
    if (t == "joint") {
      for (int i = 0; i < s.system.joints(); ++i)
        out.push_back(real(
            QStringLiteral("reference.target_joints.%1").arg(i), gr, tr("Target \u03b8_%1").arg(i + 1), kRad, -2 * M_PI,
            2 * M_PI, false,
            [i](const Scenario& sc) {
              return i < sc.reference.target_joints.size() ? sc.reference.target_joints(i) : 0.0;
            },
            [i](Scenario& sc, double v) {
              if (sc.reference.target_joints.size() != sc.system.joints())
                sc.reference.target_joints = sc.initial.q.tail(sc.system.joints());
              sc.reference.target_joints(i) = v;
            }));
    } else if (t == "planned") {
      const QString gpl = tr("Planner");
      out.push_back(real(
          "reference.planner.target_ee.x", gpl, tr("Target x"), kM, -1e3, 1e3, false,
          [](const Scenario& sc) { return sc.reference.planner.target_ee.x(); },
          [](Scenario& sc, double v) { sc.reference.planner.target_ee.x() = v; }));
      out.push_back(real(
          "reference.planner.target_ee.y", gpl, tr("Target y"), kM, -1e3, 1e3, false,
          [](const Scenario& sc) { return sc.reference.planner.target_ee.y(); },
          [](Scenario& sc, double v) { sc.reference.planner.target_ee.y() = v; }));
    }
  }
  return out;
}

QString ParameterEditor::checkValue(const ParamSpec& spec, const QString& raw, double* value) {
  QString text = raw.trimmed();
  text.replace(QChar(0x2212), QLatin1Char('-'));
  if (!text.contains(QLatin1Char('.')) && text.count(QLatin1Char(',')) == 1)
    text.replace(QLatin1Char(','), QLatin1Char('.'));
  const QString unit = spec.unit.isEmpty() ? QString() : QStringLiteral(" ") + spec.unit;
  if (text.isEmpty()) return tr("%1 needs a value.").arg(spec.label);
  bool ok = false;
  const double v = QLocale::c().toDouble(text, &ok);
  if (!ok) return tr("%1: \u201c%2\u201d is not a number.").arg(spec.label, raw.trimmed());
  if (!std::isfinite(v)) return tr("%1 must be a finite number.").arg(spec.label);
  if (spec.kind == Kind::Integer && std::floor(v) != v)
    return tr("%1 must be a whole number (entered %2).").arg(spec.label, text);
  if (spec.min_exclusive ? v <= spec.min : v < spec.min) {
    if (spec.min_exclusive)
      return tr("%1 must be greater than %2%3 (entered %4).").arg(spec.label, fmt(spec.min), unit, text);
    return tr("%1 must be at least %2%3 (entered %4).").arg(spec.label, fmt(spec.min), unit, text);
  }
  if (v > spec.max) return tr("%1 must be at most %2%3 (entered %4).").arg(spec.label, fmt(spec.max), unit, text);
  if (value) *value = v;
  return {};
}

ParameterEditor::ParameterEditor(ScenarioDocument* doc, Sections sections, QWidget* parent)
    : QWidget(parent), doc_(doc), sections_(sections) {
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->setSpacing(4);
  tree_ = new QTreeWidget(this);
  tree_->setColumnCount(3);
  tree_->setHeaderLabels({tr("Parameter"), tr("Value"), tr("Unit")});
  tree_->setRootIsDecorated(true);
  tree_->setUniformRowHeights(true);
  tree_->setSelectionMode(QAbstractItemView::NoSelection);
  tree_->setFocusPolicy(Qt::NoFocus);
  tree_->setIndentation(12);
  tree_->header()->setStretchLastSection(false);
  tree_->header()->setSectionResizeMode(0, QHeaderView::Interactive);
  tree_->header()->setSectionResizeMode(1, QHeaderView::Stretch);
  tree_->header()->setSectionResizeMode(2, QHeaderView::ResizeToContents);
  tree_->setColumnWidth(0, 178);
  // Room for the three columns (name, a value of about ten digits, the widest unit) and
  // the scroll bar: a narrower dock would hide values and units.
  tree_->setMinimumWidth(178 + 72 + 56 + 16);
  layout->addWidget(tree_, 1);
  message_label_ = new QLabel(this);
  message_label_->setWordWrap(true);
  message_label_->setObjectName(QStringLiteral("validationMessage"));
  message_label_->setMargin(6);
  message_label_->hide();
  layout->addWidget(message_label_);
  connect(doc_, &ScenarioDocument::scenarioChanged, this, [this] {
    if (structureKey(doc_->scenario()) != structure_)
      rebuild();
    else
      refresh();
    showMessage({}, false);
    // Unfold the selected controller's settings, fold the other's.
    const std::string& type = doc_->scenario().controller.type;
    if (type != controller_type_) {
      controller_type_ = type;
      if (auto* g = groups_.value(tr("NMPC"))) g->setExpanded(type == "nmpc");
      if (auto* g = groups_.value(tr("MSAC"))) g->setExpanded(type == "msac");
    }
  });
  controller_type_ = doc_->scenario().controller.type;
  rebuild();
}

QString ParameterEditor::structureKey(const Scenario& s) const {
  return QStringLiteral("%1/%2/%3").arg(s.system.joints()).arg(s.plant ? 1 : 0).arg(qs(s.reference.type));
}

QStringList ParameterEditor::keys() const {
  QStringList k;
  for (const auto& s : specs_) k << s.key;
  return k;
}

QWidget* ParameterEditor::field(const QString& key) const { return fields_.value(key, nullptr); }

bool ParameterEditor::showField(const QString& key) {
  QTreeWidgetItem* item = items_.value(key, nullptr);
  if (!item) return false;
  if (item->parent()) item->parent()->setExpanded(true);
  tree_->scrollToItem(item, QAbstractItemView::PositionAtCenter);
  return true;
}

const ParamSpec* ParameterEditor::spec(const QString& key) const {
  for (const auto& s : specs_)
    if (s.key == key) return &s;
  return nullptr;
}

void ParameterEditor::rebuild() {
  // Keep the groups the user collapsed collapsed.
  QHash<QString, bool> expanded;
  for (auto it = groups_.begin(); it != groups_.end(); ++it) expanded[it.key()] = it.value()->isExpanded();
  tree_->clear();
  fields_.clear();
  items_.clear();
  groups_.clear();
  const Scenario& s = doc_->scenario();
  specs_ = specs(s, sections_);
  structure_ = structureKey(s);
  for (const ParamSpec& p : specs_) {
    QTreeWidgetItem* group = groups_.value(p.group, nullptr);
    if (!group) {
      group = new QTreeWidgetItem(tree_, {p.group});
      group->setFirstColumnSpanned(true);
      QFont f = group->font(0);
      f.setBold(true);
      group->setFont(0, f);
      group->setForeground(0, theme::accent().lighter(125));
      groups_.insert(p.group, group);
    }
    auto* item = new QTreeWidgetItem(group, {p.label, QString(), p.unit});
    item->setForeground(2, theme::dimText());
    QString tip = p.help;
    if (p.kind == Kind::Real || p.kind == Kind::Integer) {
      const QString low = p.min_exclusive ? tr(">") : tr("\u2265");
      const QString range = std::isinf(p.min)   ? tr("Range: any %1").arg(p.unit)
                            : std::isinf(p.max) ? tr("Range: %1 %2 %3").arg(low, fmt(p.min), p.unit)
                                                : tr("Range: %1 %2 \u2026 %3 %4").arg(low, fmt(p.min), fmt(p.max), p.unit);
      tip = tip.isEmpty() ? range : tip + QStringLiteral("\n") + range;
    }
    tip += QStringLiteral("\n") + tr("Key: %1").arg(p.key);
    item->setToolTip(0, tip);
    QWidget* w = nullptr;
    const QString key = p.key;
    if (p.kind == Kind::Choice) {
      auto* combo = new QComboBox;
      for (int i = 0; i < p.choices.size(); ++i) combo->addItem(p.choice_labels.value(i, p.choices[i]), p.choices[i]);
      connect(combo, QOverload<int>::of(&QComboBox::activated), this,
              [this, key, combo](int) { commit(key, combo->currentData().toString()); });
      w = combo;
    } else if (p.kind == Kind::Flag) {
      auto* box = new QCheckBox;
      QPalette pal = box->palette();
      pal.setColor(QPalette::Base, QColor(0x2a, 0x31, 0x3d));  // the box stands out from the tree
      pal.setColor(QPalette::Window, QColor(0x2a, 0x31, 0x3d));
      box->setPalette(pal);
      connect(box, &QCheckBox::clicked, this,
              [this, key](bool on) { commit(key, on ? QStringLiteral("1") : QStringLiteral("0")); });
      w = box;
    } else {
      auto* edit = new ValueEdit;
      edit->setFrame(false);
      edit->setAlignment(Qt::AlignRight | Qt::AlignVCenter);
      connect(edit, &QLineEdit::editingFinished, this, [this, key, edit] {
        // Leaving a field also finishes it: commit only what was typed since the last time,
        // so a refused entry is not refused (and reported) twice.
        if (refreshing_ || !edit->isModified()) return;
        edit->setModified(false);
        commit(key, edit->text());
      });
      edit->give_up = [this, key] { showValue(key); };
      w = edit;
    }
    w->setObjectName(key);
    w->setToolTip(tip);
    w->setAutoFillBackground(p.kind != Kind::Flag);
    tree_->setItemWidget(item, 1, w);
    fields_.insert(key, w);
    items_.insert(key, item);
  }
  for (auto it = groups_.begin(); it != groups_.end(); ++it) {
    bool open = expanded.value(it.key(), true);
    // The controller that is not selected starts folded.
    if (!expanded.contains(it.key())) {
      if (it.key() == tr("MSAC") && s.controller.type != "msac") open = false;
      if (it.key() == tr("NMPC") && s.controller.type != "nmpc") open = false;
      if (it.key() == tr("Plant mismatch") && !s.plant) open = true;
    }
    it.value()->setExpanded(open);
  }
  refresh();
}

void ParameterEditor::refresh() {
  for (const ParamSpec& p : specs_) showValue(p);
}

void ParameterEditor::showValue(const ParamSpec& p) {
  QWidget* w = fields_.value(p.key);
  if (!w) return;
  const bool was_refreshing = refreshing_;
  refreshing_ = true;
  const Scenario& s = doc_->scenario();
  if (auto* combo = qobject_cast<QComboBox*>(w)) {
    const int i = combo->findData(p.get_text(s));
    combo->setCurrentIndex(i);
  } else if (auto* box = qobject_cast<QCheckBox*>(w)) {
    box->setChecked(p.get(s) > 0.5);
  } else if (auto* edit = qobject_cast<QLineEdit*>(w)) {
    const double v = p.get(s);
    edit->setText(p.kind == Kind::Integer ? QString::number(qint64(std::llround(v))) : fmt(v));
    edit->setCursorPosition(0);
    setInvalid(edit, false);
  }
  refreshing_ = was_refreshing;
}

void ParameterEditor::showValue(const QString& key) {
  if (const ParamSpec* p = spec(key)) showValue(*p);
}

void ParameterEditor::proposePlannerTarget(Scenario& s) {
  // An unset target is (0, 0), inside the satellite: start from where the end effector is
  // and go a tenth of a metre along the square's heading instead, a point the user drags on.
  PlannerSpec& P = s.reference.planner;
  if (!P.target_is_ee || P.target_ee.norm() > 0) return;
  const double a = s.reference.heading_deg * M_PI / 180.0;
  P.target_ee = endEffector(s.system, s.initial.q) + 0.1 * Vector2d(std::cos(a), std::sin(a));
}

bool ParameterEditor::commit(const QString& key, const QString& text) {
  const ParamSpec* p = spec(key);
  if (!p) return false;
  QWidget* w = fields_.value(key);
  Scenario s = doc_->scenario();
  QString why;
  if (p->kind == Kind::Choice) {
    if (!p->choices.contains(text)) {
      why = tr("%1: \u201c%2\u201d is not one of %3.").arg(p->label, text, p->choices.join(QStringLiteral(", ")));
    } else {
      if (p->get_text(s) == text) return true;
      try {
        p->set_text(s, text);
        if (key == QLatin1String("reference.type") && text == QLatin1String("planned")) proposePlannerTarget(s);
      } catch (const std::exception& e) {
        why = QString::fromStdString(e.what());
      }
    }
  } else {
    double v = 0;
    if (p->kind == Kind::Flag) {
      v = (text == QLatin1String("1") || text.compare(QLatin1String("true"), Qt::CaseInsensitive) == 0) ? 1.0 : 0.0;
    } else {
      why = checkValue(*p, text, &v);
    }
    if (why.isEmpty()) {
      if (p->get(s) == v) {
        if (auto* edit = qobject_cast<QLineEdit*>(w)) setInvalid(edit, false);
        showMessage({}, false);
        return true;
      }
      p->set(s, v);
    }
  }
  if (why.isEmpty()) {
    QString core_why;
    const QString what = tr("Set %1").arg(p->label);
    if (doc_->apply(s, what, &core_why)) {
      Q_EMIT accepted(key);
      return true;
    }
    why = tr("%1: %2").arg(p->label, core_why);
  }
  // Refused: the scenario keeps its value; the field shows what was typed, marked.
  if (auto* edit = qobject_cast<QLineEdit*>(w)) {
    setInvalid(edit, true);
  } else {
    refreshing_ = true;
    refresh();
    refreshing_ = false;
  }
  showMessage(why + QStringLiteral(" ") + tr("Not applied; the scenario is unchanged."), true);
  Q_EMIT refused(key, message_);
  return false;
}

void ParameterEditor::setInvalid(QWidget* w, bool invalid) {
  if (w->property("invalid").toBool() == invalid) return;
  w->setProperty("invalid", invalid);
  w->style()->unpolish(w);
  w->style()->polish(w);
}

void ParameterEditor::showMessage(const QString& text, bool error) {
  message_ = error ? text : QString();
  if (text.isEmpty()) {
    message_label_->hide();
    return;
  }
  message_label_->setText(text);
  message_label_->setStyleSheet(
      error ? QStringLiteral("QLabel { background: #3a1d20; color: #ffb3b3; border: 1px solid #7a2e33;"
                             " border-radius: 3px; }")
            : QStringLiteral("QLabel { color: #c9d1dc; }"));
  message_label_->show();
}

}  // namespace spacearm::ui
