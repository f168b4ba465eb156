#pragma once
/// What the commands of spacearm-cli share (internal to it): the parsed command line, its
/// common options, and the commands, each in the file of its kind: cli_runs.cpp (run,
/// compare, snapshot, report), cli_studies.cpp (sweep, montecarlo, tune, findings, merge) and
/// cli_model.cpp (plan, model).
#include <spacearm/scenario.hpp>
#include <spacearm/study.hpp>

#include <algorithm>
#include <map>
#include <string>
#include <vector>

namespace spacearm::cli {

/// Parsed command line: a subcommand, positionals and --options (repeatable --set).
struct Args {
  std::string command;
  std::vector<std::string> positional;
  std::map<std::string, std::string> options;
  std::vector<std::string> sets;

  static Args parse(int argc, char** argv, const std::vector<std::string>& valued, const std::vector<std::string>& flags) {
    Args a;
    if (argc < 2) throw InputError("missing command (try: spacearm-cli help)");
    a.command = argv[1];
    for (int i = 2; i < argc; ++i) {
      std::string s = argv[i];
      if (s.rfind("--", 0) == 0) {
        std::string key = s.substr(2), value;
        const auto eq = key.find('=');
        const bool inline_value = eq != std::string::npos;
        if (inline_value) { value = key.substr(eq + 1); key = key.substr(0, eq); }
        if (std::find(flags.begin(), flags.end(), key) != flags.end()) {
          a.options[key] = "1";
          continue;
        }
        if (std::find(valued.begin(), valued.end(), key) == valued.end())
          throw InputError("unknown option --" + key + " for '" + a.command + "'");
        if (!inline_value) {
          if (i + 1 >= argc) throw InputError("--" + key + " needs a value");
          value = argv[++i];
        }
        if (key == "set") a.sets.push_back(value);
        else a.options[key] = value;
      } else {
        a.positional.push_back(s);
      }
    }
    return a;
  }
  std::string need(const std::string& key) const {
    auto it = options.find(key);
    if (it == options.end() || it->second.empty()) throw InputError("missing --" + key);
    return it->second;
  }
  std::string scenarioPath() const {
    if (positional.size() != 1) throw InputError("expected one SCENARIO file, got " + std::to_string(positional.size()));
    return positional[0];
  }
};

/// --jobs, or every core.
int jobsOption(const Args& a);
/// A whole-number option from `least` to 10000 into `into`, if given.
void countOption(const Args& a, const char* key, int& into, int least);
/// The controllers of --controllers, or `fallback` without it.
std::vector<ControllerChoice> controllerChoices(const Args& a, const std::vector<ControllerChoice>& fallback);

int cmdRun(int argc, char** argv);
int cmdCompare(int argc, char** argv);
#ifdef SPACEARM_HAVE_RENDER
int cmdSnapshot(int argc, char** argv);
int cmdReport(int argc, char** argv);
#endif
int cmdSweep(int argc, char** argv);
int cmdMonteCarlo(int argc, char** argv);
int cmdTune(int argc, char** argv);
int cmdFindings(int argc, char** argv);
int cmdMerge(int argc, char** argv);
int cmdPlan(int argc, char** argv);
int cmdModel(int argc, char** argv);

}  // namespace spacearm::cli
