// The paper reproduction (scripts/reproduce_paper.sh, issue 7) takes hours, so the tests run its
// --dry-run: the whole plan is built, every flag it passes is checked against `padepth <verb> --help`
// of the binary under test, and the results collector runs its selftest on a made-up work folder.
// A renamed flag or a broken collector fails here instead of hours into a run.
#include <gtest/gtest.h>

#include <string>

#include "eval_test_support.h"

namespace pose_aware_depth {
namespace {

using eval_test::quote;
using eval_test::runCommand;
using eval_test::scratch;

std::string script(const std::string& name) { return std::string(PADEPTH_SOURCE_DIR) + "/scripts/" + name; }

TEST(PaperReproduction, FullPlanUsesOnlyExistingFlagsAndTheCollectorWorks) {
  const std::string work = scratch("paper_full_work");
  const eval_test::CommandResult r = runCommand("PADEPTH=" + quote(PADEPTH_EXE) + " " +
                                                quote(script("reproduce_paper.sh")) + " --dry-run --work " +
                                                quote(work));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // The full plan as issue 7 asks: 3 seeds of Vanilla / PDA / CPP / Both on Natural and Restricted,
  // one of the rest, the pose regressor; every table's evaluations.
  EXPECT_NE(r.output.find("plan: 32 trainings, 122 evaluations"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("paper_results selftest: ok"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("reproduce_paper --dry-run: ok"), std::string::npos) << r.output;
  // A dry run must not start a work folder (a later real run would think it had begun).
  EXPECT_FALSE(eval_test::fs::exists(work)) << work;
}

TEST(PaperReproduction, SideExperimentRefusesAWorkFolderWithoutAFinishedRun) {
  const std::string work = scratch("paper_empty_work");
  eval_test::fs::create_directories(work);
  eval_test::writeText(work + "/config.txt", "MODE=full\nSTEPS=1000\nBASE=16\nPOOLINGS=3\nW=128\nH=96\n"
                                             "VAL_EVERY=200\nBATCH=8\nLR=1e-3\nSEEDS_MAIN=1 2 3\n");
  const std::string cmd = "PADEPTH=" + quote(PADEPTH_EXE) + " " + quote(script("pda_training_length.sh")) +
                          " --work " + quote(work) + " --out " + quote(scratch("paper_side_out"));
  // Not longer than the run it continues: nothing to learn, refused before anything runs.
  const eval_test::CommandResult short_steps = runCommand(cmd + " --steps 1000");
  EXPECT_EQ(short_steps.exit_code, 2) << short_steps.output;
  EXPECT_NE(short_steps.output.find("must be a whole number above the full run's 1000"), std::string::npos)
      << short_steps.output;
  // No finished seed-1 models in the work folder: the message names the model and the fix.
  const eval_test::CommandResult no_models = runCommand(cmd + " --steps 2000");
  EXPECT_EQ(no_models.exit_code, 1) << no_models.output;
  EXPECT_NE(no_models.output.find("natural-unet-vanilla-s1.pt is not finished yet"), std::string::npos)
      << no_models.output;
  EXPECT_NE(no_models.output.find("reproduce_paper.sh"), std::string::npos) << no_models.output;
}

TEST(PaperReproduction, SideExperimentStopsWhenATrainingFailsAndScoresNothing) {
  const std::string work = scratch("paper_failing_work");
  const std::string out = scratch("paper_failing_out");
  eval_test::fs::create_directories(work + "/models");
  eval_test::writeText(work + "/config.txt", "MODE=full\nSTEPS=1000\nBASE=16\nPOOLINGS=3\nW=128\nH=96\n"
                                             "VAL_EVERY=200\nBATCH=8\nLR=1e-3\n");
  for (const char* mode : {"vanilla", "pda"}) {
    const std::string m = work + "/models/natural-unet-" + std::string(mode) + "-s1.pt";
    for (const char* ext : {"", ".ckpt", ".done"}) eval_test::writeText(m + ext, "stand-in");
  }
  // A padepth whose trainings fail the way an interrupted one does (exit 130) and whose eval would
  // leave a JSON behind, so that scoring after a failed training is visible. It records each training's
  // argv, one argument per line.
  const std::string fake = scratch("fake_padepth.sh");
  const std::string argv_log = scratch("fake_padepth_argv");
  eval_test::writeText(fake, "#!/bin/sh\n[ \"$1\" = train ] && { printf '%s\\n' \"$@\" >> " + quote(argv_log) +
                                 "; exit 130; }\n"
                             "for a; do case \"$prev\" in --json) echo '{}' > \"$a\" ;; esac; prev=\"$a\"; done\n");
  eval_test::fs::permissions(fake, eval_test::fs::perms::owner_all);
  const eval_test::CommandResult r = runCommand("PADEPTH=" + quote(fake) + " " +
                                                quote(script("pda_training_length.sh")) + " --work " +
                                                quote(work) + " --out " + quote(out) + " --steps 2000");
  EXPECT_EQ(r.exit_code, 130) << r.output;
  EXPECT_NE(r.output.find("a training stopped (exit 130"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("rerun the same command"), std::string::npos) << r.output;
  // The continued trainings get the full run's command (scripts/paper_commands.sh) with the sizes
  // of its config.txt, the longer step budget, and --resume.
  const std::string argv = "\n" + eval_test::readText(argv_log);
  for (const char* flag : {"\n--base\n16\n", "\n--poolings\n3\n", "\n--width\n128\n", "\n--height\n96\n",
                           "\n--val-every\n200\n", "\n--batch\n8\n", "\n--lr\n1e-3\n", "\n--seed\n1\n",
                           "\n--max-steps\n2000\n", "\n--arch\nunet\n", "\n--mode\nvanilla\n", "\n--mode\npda\n",
                           "/natural_train.txt\n", "/natural_val.txt\n", "\n--resume\n"}) {
    EXPECT_NE(argv.find(flag), std::string::npos) << "missing " << flag << " in\n" << argv;
  }
  EXPECT_EQ(argv.find("--quiet"), std::string::npos) << "the validation table needs the training's progress lines";
  for (const auto& e : eval_test::fs::directory_iterator(out)) {
    EXPECT_EQ(e.path().string().find(".json"), std::string::npos) << "scored after a failed training: " << e.path();
    EXPECT_EQ(e.path().string().find(".done.2000"), std::string::npos) << "marked done after a failure: " << e.path();
  }
}

}  // namespace
}  // namespace pose_aware_depth
