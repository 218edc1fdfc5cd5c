// padepth subset: draw a Natural, Uniform or Restricted subset from a pose pool.
#include <iostream>

#include "cli.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/synth/pose_pool_io.h"
#include "pose_aware_depth/core/training/subset_sampler.h"
#include "pose_report.h"
#include "preset_flags.h"

namespace pose_aware_depth {
namespace {

int runSubset(const std::vector<std::string>& args) {
  cli::ArgParser p("subset", "Draw a pose-distribution subset from a pose pool (CONVENTIONS.md): "
                             "natural, uniform or restricted. Prints the subset's histograms.");
  p.option("pool", "FILE", "pose pool CSV (padepth poses)", "", true);
  p.option("kind", "KIND", "natural (keeps the pool's bias), uniform (equal per pitch, then roll, "
                           "then height bin) or restricted (pitch 85-95 deg, |roll| <= 5 deg, "
                           "height 1.45-1.55 m)", "", true);
  p.option("count", "N", "rows in the subset", "", true);
  p.option("seed", "S", "seed of the draw", "0");
  p.option("split", "PART", "draw only from these scenes of the scene-wise split: all, train, "
                            "validation or test (85/15 train/test, validation = 10 % of train)", "all");
  p.option("split-seed", "S", "seed of the scene-wise split (use the same one for every part)", "0");
  p.option("out", "FILE", "subset CSV to write (same format, the pool's metadata kept)", "", true);
  p.epilog("example:\n"
           "  padepth subset --pool pool.csv --kind uniform --count 2000 --seed 3 --split train "
           "--out train.csv");
  if (!p.parse(args)) return 0;
  OutputRequest out_request = posePoolCsvOutput("--out", p.str("out"));
  out_request.inputs = {{"--pool", p.str("pool")}};
  const std::string out = checkOutputPath(out_request);
  SubsetKind kind;
  try {
    kind = parseSubsetKind(p.str("kind"));
  } catch (const InputError& e) {
    throw cli::UsageError(e.what());
  }
  const std::string split = p.str("split");
  if (split != "all" && split != "train" && split != "validation" && split != "test") {
    throw cli::UsageError("--split must be all, train, validation or test, got '" + split + "'");
  }
  const int count = p.integer("count");
  if (count < 1) throw cli::UsageError("--count must be >= 1");
  const std::uint64_t seed = cli::unsignedFlag(p, "seed");
  const std::uint64_t split_seed = cli::unsignedFlag(p, "split-seed");

  PosePool pool = readPosePoolCsv(p.str("pool"));
  if (pool.rows.empty()) throw InputError(p.str("pool") + ": the pose pool has no rows");
  std::vector<PoseSample> source = pool.rows;
  if (split != "all") {
    const SceneSplit s = splitScenes(sceneIdsOf(pool.rows), split_seed);
    const std::vector<int>& scenes = split == "train" ? s.train : split == "validation" ? s.validation : s.test;
    source = rowsInScenes(pool.rows, scenes);
    if (source.empty()) {
      throw InputError(p.str("pool") + ": the " + split + " split has no scenes (the pool has " +
                       std::to_string(sceneIdsOf(pool.rows).size()) + "); generate more scenes");
    }
  }
  const std::vector<PoseSample> subset = sampleSubset(source, kind, count, seed);
  PosePoolMeta meta = pool.meta;
  meta.set("subset.kind", subsetKindName(kind));
  meta.set("subset.count", std::to_string(count));
  meta.set("subset.seed", std::to_string(seed));
  meta.set("subset.split", split);
  meta.set("subset.split_seed", std::to_string(split_seed));
  writePosePoolCsv(out, subset, meta);
  std::cout << subsetKindName(kind) << " subset of " << p.str("pool") << " (" << source.size()
            << " candidate rows, split " << split << "), seed " << seed << "\n\n"
            << cli::poseReport(subset) << "\nwrote " << out << "\n";
  return 0;
}

}  // namespace

PADEPTH_REGISTER_VERB("subset", "draw a natural, uniform or restricted subset from a pose pool",
                      runSubset);

}  // namespace pose_aware_depth
