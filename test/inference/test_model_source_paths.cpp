// Model files name no path of the machine that built them. torch.jit.script records the absolute
// path of every scripted function's source file (code/*.debug_pkl) and padepth train keeps those
// records, so the shipped models carried the trainer's folder layout until
// scripts/model_source_paths.py rewrote them; make_models.py and wrap_model.py now rewrite what they
// write. Checked here: the shipped files, a model fresh from make_models.py, and the rewrite itself
// (its selftest scripts a module from an absolute path, rewrites it and loads it back).
#include <gtest/gtest.h>

#include <string>

#include "eval_test_support.h"

namespace pose_aware_depth {
namespace {

using eval_test::quote;
using eval_test::runCommand;

std::string tool() {
  return "/usr/bin/python3 " + quote(std::string(PADEPTH_SOURCE_DIR) + "/scripts/model_source_paths.py");
}

TEST(ModelSourcePaths, ShippedModelsAndNewModelsNameNoAbsolutePath) {
  const std::string models = std::string(PADEPTH_SOURCE_DIR) + "/models/";
  std::string files;
  for (const char* m : {"default_cpp_pda", "default_vanilla", "quality_cpp_pda", "pose_regressor"})
    files += " " + quote(models + m + ".pt");
  const eval_test::CommandResult shipped = runCommand(tool() + " --check" + files);
  EXPECT_EQ(shipped.exit_code, 0) << shipped.output;
  EXPECT_NE(shipped.output.find("0 of 4 model(s) carry absolute paths"), std::string::npos) << shipped.output;

  const eval_test::CommandResult fresh = runCommand(tool() + " --check " + quote(eval_test::models().cpp));
  EXPECT_EQ(fresh.exit_code, 0) << fresh.output;
}

TEST(ModelSourcePaths, RewriteKeepsTheModelAndCheckReportsWhatItFinds) {
  const eval_test::CommandResult self = runCommand(tool() + " --selftest");
  EXPECT_EQ(self.exit_code, 0) << self.output;
  EXPECT_NE(self.output.find("model_source_paths selftest: ok"), std::string::npos) << self.output;

  // A model scripted outside make_models.py (the fixture's contract-less one) keeps torch's absolute
  // records: --check must name them and the fix, and fail.
  const eval_test::CommandResult raw = runCommand(tool() + " --check " + quote(eval_test::models().no_contract));
  EXPECT_EQ(raw.exit_code, 1) << raw.output;
  EXPECT_NE(raw.output.find("absolute path(s)"), std::string::npos) << raw.output;
  EXPECT_NE(raw.output.find("rewrite them with scripts/model_source_paths.py"), std::string::npos) << raw.output;

  const eval_test::CommandResult not_a_model =
      runCommand(tool() + " --check " + quote(eval_test::models().not_torchscript));
  EXPECT_NE(not_a_model.exit_code, 0) << not_a_model.output;
  EXPECT_NE(not_a_model.output.find("is it a TorchScript archive?"), std::string::npos) << not_a_model.output;
}

}  // namespace
}  // namespace pose_aware_depth
