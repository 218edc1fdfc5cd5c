// padepth pda-poses: what PDA does to a training set's pose distribution. Each row of a pose CSV gets
// --draws rotations drawn as the trainer draws them (samplePdaAngles at --scale) and the pose of each
// rotated view (rotatedPose); prints both distributions and the share of views far from level, so a
// user can see whether an augmentation scale reaches the poses their test set holds.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <random>

#include "cli.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/augment/perspective_augmentation.h"
#include "pose_aware_depth/core/synth/pose_pool_io.h"
#include "pose_report.h"
#include "preset_flags.h"

namespace pose_aware_depth {
namespace {

/// Share of rows whose pitch is more than band_rad from level (pi/2).
double shareFarFromLevel(const std::vector<PoseSample>& rows, double band_rad) {
  if (rows.empty()) return 0.0;
  std::size_t far = 0;
  for (const PoseSample& r : rows) far += std::abs(r.pitch - M_PI / 2.0) > band_rad ? 1 : 0;
  return static_cast<double>(far) / static_cast<double>(rows.size());
}

int runPdaPoses(const std::vector<std::string>& args) {
  cli::ArgParser p("pda-poses", "Show what perspective-aware augmentation (PDA) does to the pose "
                                "distribution of a pose CSV: the poses of the rotated views, drawn as "
                                "`padepth train` draws them. Nothing is rendered.");
  p.option("poses", "FILE", "pose CSV (padepth poses or padepth subset)", "", true);
  p.option("scale", "RAD", "PDA rotation half range s: angles uniform in [-s, s] rad (as train's --pda-scale)",
           "0.1");
  p.option("draws", "N", "rotated views per row", "20");
  p.option("seed", "S", "seed of the draws", "0");
  p.option("far-deg", "DEG", "report the share of views whose pitch is more than DEG from level", "30");
  p.epilog("example (the training poses of the paper reproduction, beside its uniform test):\n"
           "  padepth pda-poses --poses bench/subsets/natural_train.csv --scale 0.1 --draws 20\n"
           "  padepth pda-poses --poses bench/subsets/uniform_test.csv --scale 0");
  if (!p.parse(args)) return 0;
  const double scale = p.num("scale");
  if (!(scale >= 0.0 && scale <= kPdaMaxAngleLimitRad)) {
    throw cli::UsageError("--scale must be in [0, " + std::to_string(kPdaMaxAngleLimitRad) + "] rad");
  }
  const int draws = p.integer("draws");
  if (draws < 1) throw cli::UsageError("--draws must be >= 1");
  const double far_deg = p.num("far-deg");
  if (!(far_deg >= 0.0 && far_deg <= 90.0)) throw cli::UsageError("--far-deg must be in [0, 90]");
  const std::uint64_t seed = cli::unsignedFlag(p, "seed");

  const PosePool pool = readPosePoolCsv(p.str("poses"));
  if (pool.rows.empty()) throw InputError(p.str("poses") + ": the pose CSV has no rows");
  std::mt19937_64 rng(seed);
  std::vector<PoseSample> views;
  views.reserve(pool.rows.size() * static_cast<std::size_t>(draws));
  double max_pitch_change = 0.0;
  for (const PoseSample& row : pool.rows) {
    for (int d = 0; d < draws; ++d) {
      const CameraPose q = rotatedPose(row.prior(), pdaRotation(samplePdaAngles(rng, scale)));
      PoseSample v = row;  // only the prior (pitch, roll, height) is reported; yaw and position stay
      v.pitch = q.pitch;
      v.roll = q.roll;
      max_pitch_change = std::max(max_pitch_change, std::abs(q.pitch - row.pitch));
      views.push_back(v);
    }
  }
  const double band = far_deg * M_PI / 180.0;
  char line[256];
  std::snprintf(line, sizeof(line),
                "pitch more than %g deg from level: %.2f %% of the rows, %.2f %% of the PDA views "
                "(scale %g rad, %d draws per row; largest pitch change %.2f deg)\n",
                far_deg, 100.0 * shareFarFromLevel(pool.rows, band), 100.0 * shareFarFromLevel(views, band),
                scale, draws, max_pitch_change * 180.0 / M_PI);
  std::cout << "input rows (" << p.str("poses") << "):\n"
            << cli::poseReport(pool.rows) << "\nPDA views:\n"
            << cli::poseReport(views) << "\n"
            << line;
  return 0;
}

}  // namespace

PADEPTH_REGISTER_VERB("pda-poses", "show what PDA does to a pose CSV's pose distribution (nothing rendered)",
                      runPdaPoses);

}  // namespace pose_aware_depth
