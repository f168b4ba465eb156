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
#include <optional>
#include <spacearm/dynamics.hpp>
#include <spacearm/controller.hpp>
#include <spacearm/parameters.hpp>
#include <spacearm/ui/parameter_editor.hpp>
#include <spacearm/ui/scenario_document.hpp>
#include <spacearm/ui/theme.hpp>
#include <spacearm/ui/types.hpp>

namespace spacearm::ui {

namespace {

/// For a group of one controller type's settings ("NMPC", "MSAC", "PD", …): whether they
/// apply to s, i.e. whether it is the selected type; nothing for any other group.
std::optional<bool> controllerGroupApplies(const QString& group, const Scenario& s) {
  std::optional<bool> out;
  for (const Parameter& p : scenarioParameters())
    if (QString::fromStdString(p.group) == group && p.key.rfind("controller.", 0) == 0 && p.key != "controller.type")
      out = out.value_or(false) || p.appliesTo(s);
  return out;
}

}  // namespace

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

const QString kS = QStringLiteral("s");

/// The rows of the declared parameters in `params` whose key begins with one of `prefixes`,
/// in their order.
void declared(std::vector<ParamSpec>& out, const std::vector<Parameter>& params, std::initializer_list<const char*> prefixes) {
  for (const Parameter& d : params) {
    if (d.isTemplate() || std::none_of(prefixes.begin(), prefixes.end(),
                                       [&](const char* p) { return d.key.rfind(p, 0) == 0; }))
      continue;
    ParamSpec p;
    p.key = qs(d.key);
    p.group = QObject::tr(d.group.c_str());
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
      p.get_text = [get = d.get_text](const Scenario& sc) { return qs(get(sc)); };
      p.set_text = [set = d.set_text](Scenario& sc, const QString& v) { set(sc, v.toStdString()); };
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
  const std::vector<Parameter> applicable = parametersOf(s);
  if (sections == Sections::Model) {
    declared(out, applicable, {"system."});
    out.push_back(flag(
        "plant", tr("Plant mismatch"), tr("Plant differs from model"),
        [](const Scenario& sc) { return sc.plant || sc.spatial_plant ? 1.0 : 0.0; },
        [](Scenario& sc, double v) {
          if (sc.spatial) {
            if (v > 0.5 && !sc.spatial_plant) sc.spatial_plant = sc.spatial;
            if (v < 0.5) sc.spatial_plant.reset();
            return;
          }
          if (v > 0.5 && !sc.plant) sc.plant = sc.system;
          if (v < 0.5) sc.plant.reset();
        },
        tr("Simulate a real system whose masses and inertias differ from the controller's model")));
    declared(out, applicable, {"plant.", "initial_state."});
    // Every controller type's settings, whichever is selected, so that any can be tuned;
    // those of this dimension (the studio's scenarios are planar).
    std::vector<Parameter> tunable;
    for (const Parameter& p : scenarioParameters()) {
      bool applies = false;
      for (const std::string& type : registeredControllers()) {
        Scenario probe = s;
        probe.controller.type = type;
        applies = applies || p.appliesTo(probe);
      }
      if (applies) tunable.push_back(p);
    }
    declared(out, tunable, {"controller.", "simulation."});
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
    declared(out, applicable, {"reference."});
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
      for (auto it = groups_.begin(); it != groups_.end(); ++it)
        if (const auto applies = controllerGroupApplies(it.key(), doc_->scenario())) it.value()->setExpanded(*applies);
    }
  });
  controller_type_ = doc_->scenario().controller.type;
  rebuild();
}

QString ParameterEditor::structureKey(const Scenario& s) const {
  return QStringLiteral("%1/%2/%3/%4")
      .arg(s.joints())
      .arg(s.plant || s.spatial_plant ? 1 : 0)
      .arg(qs(s.reference.type))
      .arg(s.spatial ? 3 : 2);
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
  notes_.clear();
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
      if (const auto applies = controllerGroupApplies(it.key(), s)) open = *applies;
      if (it.key() == tr("Plant mismatch") && !s.plant && !s.spatial_plant) open = true;
    }
    it.value()->setExpanded(open);
  }
  refresh();
}

void ParameterEditor::refresh() {
  for (const ParamSpec& p : specs_) showValue(p);
  updateDerivedNotes();
}

QHash<QString, QString> ParameterEditor::derivedNotes(const Scenario& s) {
  // What the scenario's values imply but no field says: the period the controller really
  // runs at, and the NMPC's shooting interval.
  QHash<QString, QString> notes;
  double own = 0;
  try {
    own = makeController(s)->period();
  } catch (const std::exception&) {
    return notes;  // a scenario the core refuses: the fields say why
  }
  const QString name = controllerLabel(s);
  const double period = s.simulation.control_period;
  if (own > 0 && std::abs(own - period) > 1e-12)
    notes.insert(QStringLiteral("simulation.control_period"),
                 tr("%1 runs every %2 s, its own period: this one is not used").arg(name, fmt(own)));
  else if (s.controller.type == "nmpc")
    notes.insert(QStringLiteral("simulation.control_period"), tr("%1 re-plans every %2 s").arg(name, fmt(period)));
  if (s.controller.type == "nmpc" && s.controller.nmpc.intervals > 0) {
    const QString interval = tr("Shooting interval T/N = %1 s").arg(fmt(s.controller.nmpc.horizon / s.controller.nmpc.intervals));
    notes.insert(QStringLiteral("controller.horizon"), interval);
    notes.insert(QStringLiteral("controller.intervals"), interval);
  }
  return notes;
}

void ParameterEditor::updateDerivedNotes() {
  const QHash<QString, QString> notes = derivedNotes(doc_->scenario());
  for (auto it = notes_.begin(); it != notes_.end();) {
    if (!notes.contains(it.key()) || !items_.contains(it.key())) {
      delete it.value();
      it = notes_.erase(it);
    } else {
      ++it;
    }
  }
  for (auto it = notes.begin(); it != notes.end(); ++it) {
    QTreeWidgetItem* field = items_.value(it.key());
    if (!field) continue;
    QTreeWidgetItem*& note = notes_[it.key()];
    if (!note) {
      note = new QTreeWidgetItem(field);
      note->setFirstColumnSpanned(true);
      note->setFlags(Qt::ItemIsEnabled);
      QFont f = note->font(0);
      f.setItalic(true);
      note->setFont(0, f);
      note->setForeground(0, theme::dimText());
      field->setExpanded(true);
    }
    note->setText(0, it.value());
    note->setToolTip(0, it.value());
  }
}

QString ParameterEditor::derivedNote(const QString& key) const {
  const QTreeWidgetItem* note = notes_.value(key);
  return note ? note->text(0) : QString();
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
  if (s.spatial || !P.target_is_ee || P.target_ee.norm() > 0) return;  // a spatial target has its own default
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
