// padepth train: trains a depth model (one of the paper's modes) with the C++ trainer (trainer.h).
#include <string>
#include <vector>

#include "cli.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/inference/trainer.h"
#include "train_cli_common.h"

namespace pose_aware_depth {
namespace {

int runTrain(const std::vector<std::string>& args) {
  cli::ArgParser p("train", "Train a depth model: L1 on normalised depth over the model's depth range "
                            "([1, 10] m linear unless --depth-range), Adam, random flip, and the mode's "
                            "augmentation; the best model by validation loss is saved.");
  std::string modes;
  for (const std::string& m : trainModeNames()) modes += (modes.empty() ? "" : "|") + m;
  p.option("mode", modes,
           "vanilla: RGB; rs: vanilla + re-sampling by pitch bin; cda: vanilla + crop aug; pda: vanilla + "
           "PDA; naive: RGB + naive pose channels; cpp: RGB + CPP; clip: RGB + CPP-Clip; both: CPP + PDA; "
           "blind: CPP map alone",
           "", true)
      .option("arch", "unet|unet_lite|compact|unet_gn",
              "make the initial model with scripts/make_models.py (instead of --init); unet_lite: a cheaper "
              "decoder (1x1 reductions before upsampling); unet_gn: GroupNorm")
      .option("poolings", "N", "2x2 poolings of the UNet (with --arch; sides must divide by 2^N)", "3")
      .option("depth-range", "MIN,MAX",
              "depth range of the model in metres, written into its contract (default: the initial model's, "
              "[1, 10] m for --arch; the robot models: 0.25,10 with --depth-normalisation log)")
      .option("depth-normalisation", "linear|log",
              "how depth maps to the output [-1, 1] over the range (with --depth-range): linear "
              "y' = ((y - min) / (max - min) - 0.5) * 2, or log y' = ((ln y - ln min) / (ln max - ln min) "
              "- 0.5) * 2 (relative error, most resolution near the camera)",
              "linear");
  train_cli::addCommonFlags(p);
  p.epilog(
      "PDA (modes pda, both) uses the paper's joint scheme by default: each frame of a batch enters it as\n"
      "the flipped original and as its warped view, so a batch of B frames holds 2B inputs. With\n"
      "--pda-scheme replace each frame enters once (warped with probability --pda-prob): B inputs of B\n"
      "distinct frames per step, as cheap as vanilla (the robot models' scheme, docs/TRAINING.md).\n"
      "Depth outside the model's range cannot be predicted (it is left out of the loss). Models made with\n"
      "--arch train [1, 10] m, linear (the paper's); the robot models (scripts/train_robot_models.sh) train\n"
      "--depth-range 0.25,10 --depth-normalisation log (docs/TRAINING.md).\n"
      "Ctrl-C (or SIGTERM) writes the checkpoint and exits with 130 (143); --resume continues it.\n"
      "Data parallel: --nproc N on one machine, or any launcher that sets RANK, WORLD_SIZE, LOCAL_RANK,\n"
      "MASTER_ADDR, MASTER_PORT (torchrun --no_python --nproc_per_node N padepth train ...; Slurm srun with\n"
      "MASTER_ADDR / MASTER_PORT exported): --batch is per rank, rank 0 writes (docs/DISTRIBUTED.md).\n"
      "On a busy shared CPU, OMP_WAIT_POLICY=PASSIVE in the environment avoids OpenMP spin-wait stalls\n"
      "with --threads 2 (measured 5.7 -> 2.0 s per step at load 7-8 on 2 cores; same weights).\n\n"
      "example:\n"
      "  padepth train --data data/interiornet --train-list splits/train.txt --val-list splits/val.txt \\\n"
      "    --mode both --arch unet --epochs 20 --batch 8 --threads 2 --seed 1 --out models/cpp_pda.pt");
  if (!p.parse(args)) return 0;
  TrainOptions o = train_cli::commonOptions(p);
  o.task = TrainTask::kDepth;
  try {
    o.mode = parseTrainMode(p.str("mode"));
  } catch (const InputError& e) {
    throw cli::UsageError(std::string("--mode: ") + e.what());
  }
  const bool has_init = p.isSet("init"), has_arch = p.isSet("arch");
  if (!o.resume && has_init == has_arch) {
    throw cli::UsageError("give exactly one of --init MODEL.pt or --arch unet|unet_lite|compact|unet_gn");
  }
  if (has_init) {
    // Fine-tuning keeps the parent's contract: input size, pose encoding, ceiling and depth range.
    for (const char* f : {"width", "height", "base", "poolings"}) {
      if (p.isSet(f)) {
        throw cli::UsageError(std::string("--") + f + " is for --arch: with --init the input size and architecture "
                              "come from MODEL.pt's contract (fine-tuning keeps them); leave it out");
      }
    }
  }
  if (has_arch) {
    o.model.arch = p.str("arch");
    if (o.model.arch != "unet" && o.model.arch != "unet_lite" && o.model.arch != "compact" &&
        o.model.arch != "unet_gn") {
      throw cli::UsageError("--arch must be unet, unet_lite, compact or unet_gn (pose regressors: padepth train-pose)");
    }
  }
  o.model.poolings = train_cli::positive(p, "poolings", 1);
  if (p.isSet("depth-range")) {
    DepthNormalisation n;
    try {
      n = parseDepthNormalisation(p.str("depth-normalisation"));
      o.depth_range = parseDepthRangeText(p.str("depth-range"), n, "--depth-range");
    } catch (const InputError& e) {
      throw cli::UsageError(e.what());
    }
  } else if (p.isSet("depth-normalisation")) {
    throw cli::UsageError("--depth-normalisation needs --depth-range MIN,MAX");
  }
  const int div = 1 << o.model.poolings;
  if (has_arch && (o.model.width % div || o.model.height % div)) {
    throw cli::UsageError("--width and --height must divide by 2^poolings = " + std::to_string(div));
  }
  return train_cli::runTraining("train", o, p, args);
}

}  // namespace
PADEPTH_REGISTER_VERB("train", "train a depth model (vanilla, rs, cda, pda, naive, cpp, clip, both, blind)",
                      runTrain);
}  // namespace pose_aware_depth
