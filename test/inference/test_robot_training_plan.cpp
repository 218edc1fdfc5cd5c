// The robot-model training (scripts/train_robot_models.sh, issue 14) takes core-hours, so the tests
// run its --dry-run: the plan of every render, training and evaluation is printed without running any.
// Every flag the plan passes to padepth must be one of that verb's options in `padepth <verb> --help`
// of the binary under test, and --threads must reach every training and evaluation: a renamed flag or
// a lost option fails here instead of hours into a run.
#include <gtest/gtest.h>

#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "eval_test_support.h"

namespace pose_aware_depth {
namespace {

using eval_test::quote;
using eval_test::runCommand;
using eval_test::scratch;

struct PlannedCommand {
  std::string verb;
  std::vector<std::string> flags;
  std::string line;
};

// The plan's padepth command lines ("    <padepth> <verb> --flag value ...").
std::vector<PlannedCommand> plannedPadepthCommands(const std::string& output) {
  std::vector<PlannedCommand> out;
  const std::string prefix = std::string(PADEPTH_EXE) + " ";
  std::istringstream lines(output);
  std::string line;
  while (std::getline(lines, line)) {
    const std::size_t at = line.find(prefix);
    if (at == std::string::npos || line.find_first_not_of(' ') != at) continue;
    std::istringstream words(line.substr(at + prefix.size()));
    PlannedCommand c;
    c.line = line;
    words >> c.verb;
    for (std::string w; words >> w;)
      if (w.rfind("--", 0) == 0) c.flags.push_back(w);
    out.push_back(c);
  }
  return out;
}

// The options `padepth <verb> --help` lists: lines that start with spaces then "--name".
std::set<std::string> helpOptions(const std::string& verb) {
  const eval_test::CommandResult help = eval_test::runPadepth(verb + " --help");
  EXPECT_EQ(help.exit_code, 0) << verb << ": " << help.output;
  std::set<std::string> options;
  const std::regex option_line(R"(^\s+(--[a-z0-9-]+))");
  std::istringstream lines(help.output);
  std::string line;
  std::smatch m;
  while (std::getline(lines, line))
    if (std::regex_search(line, m, option_line)) options.insert(m[1].str());
  return options;
}

TEST(RobotTrainingPlan, EveryFlagExistsAndThreadsReachEveryTrainingAndEvaluation) {
  const std::string work = scratch("robot_plan_work");
  const eval_test::CommandResult r = runCommand("PADEPTH=" + quote(PADEPTH_EXE) + " " +
                                                quote(std::string(PADEPTH_SOURCE_DIR) +
                                                      "/scripts/train_robot_models.sh") +
                                                " --dry-run --threads 3 --work " + quote(work));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::vector<PlannedCommand> plan = plannedPadepthCommands(r.output);
  std::map<std::string, int> per_verb;
  for (const PlannedCommand& c : plan) ++per_verb[c.verb];
  // Four renders (Natural and Uniform training data, the two test sets; the merge is a python
  // script), two stages of each fast depth model and two cycles of the quality model; one pose
  // regressor; six evaluations (two tests x three ranges) of each of the four depth models.
  EXPECT_EQ(per_verb["synth"], 4) << r.output;
  EXPECT_EQ(per_verb["train"], 6) << r.output;
  EXPECT_EQ(per_verb["train-pose"], 1) << r.output;
  EXPECT_EQ(per_verb["eval"], 24) << r.output;
  EXPECT_EQ(per_verb.size(), 4u) << r.output;

  std::map<std::string, std::set<std::string>> options;
  for (const PlannedCommand& c : plan) {
    if (!options.count(c.verb)) options[c.verb] = helpOptions(c.verb);
    for (const std::string& f : c.flags)
      EXPECT_TRUE(options[c.verb].count(f)) << "`padepth " << c.verb << " --help` has no " << f << " (" << c.line
                                            << ")";
    if (c.verb != "synth")
      EXPECT_NE(c.line.find(" --threads 3 "), std::string::npos) << "--threads 3 did not reach: " << c.line;
  }
  // A dry run must not start a work folder (a later real run would think it had begun).
  EXPECT_FALSE(eval_test::fs::exists(work)) << work;
}

}  // namespace
}  // namespace pose_aware_depth
