// padepth train-pose: trains the pose regressor (RGB -> pitch, roll, height) for cameras without an IMU.
#include <string>
#include <vector>

#include "cli.h"
#include "pose_aware_depth/inference/trainer.h"
#include "train_cli_common.h"

namespace pose_aware_depth {
namespace {

int runTrainPose(const std::vector<std::string>& args) {
  cli::ArgParser p("train-pose", "Train the pose regressor (ResNet18-style posenet): L1 on (pitch rad, roll rad, "
                                 "height m), Adam, random flip (negates the roll); the best model by validation "
                                 "loss is saved.");
  train_cli::addCommonFlags(p);
  p.flag("pda", "add PDA (joint: original + warped view; the target is the warped pose)");
  p.epilog(
      "Without --init a fresh posenet is made with scripts/make_models.py (--base, --width, --height).\n"
      "Validation errors are reported per output in degrees and metres and stored in the model contract.\n"
      "Ctrl-C (or SIGTERM) writes the checkpoint and exits with 130 (143); --resume continues it.\n"
      "Data parallel: --nproc N on one machine, or any launcher that sets RANK, WORLD_SIZE, LOCAL_RANK,\n"
      "MASTER_ADDR, MASTER_PORT (torchrun --no_python --nproc_per_node N padepth train-pose ...; Slurm srun with\n"
      "MASTER_ADDR / MASTER_PORT exported): --batch is per rank, rank 0 writes (docs/DISTRIBUTED.md).\n"
      "On a busy shared CPU, OMP_WAIT_POLICY=PASSIVE in the environment avoids OpenMP spin-wait stalls\n"
      "with --threads 2 (measured 5.7 -> 2.0 s per step at load 7-8 on 2 cores; same weights).\n\n"
      "example:\n"
      "  padepth train-pose --data data/interiornet --train-list splits/train.txt --val-list splits/val.txt \\\n"
      "    --epochs 20 --batch 16 --threads 2 --out models/pose_regressor.pt");
  if (!p.parse(args)) return 0;
  TrainOptions o = train_cli::commonOptions(p);
  o.task = TrainTask::kPose;
  o.model.arch = "posenet";
  o.pose_pda = p.on("pda");
  return train_cli::runTraining("train-pose", o, p, args);
}

}  // namespace
PADEPTH_REGISTER_VERB("train-pose", "train the pose regressor (RGB -> pitch, roll, height)", runTrainPose);
}  // namespace pose_aware_depth
