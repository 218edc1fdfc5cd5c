#pragma once
// Learning-rate schedules of the trainer (`padepth train --lr-schedule`, `train-pose` as well).
// The learning rate of optimiser step k (0-based, counted over the whole run, resumptions included) is
// lr * factor(k), with
//   warm-up (optional, any kind): factor = (k + 1) / W for k < W (linear from lr / W up to lr);
//   constant: 1 (the default, and the only behaviour before schedules existed: such runs are
//             bit-identical to earlier ones);
//   cosine:   for W <= k < T: m + (1 - m) * (1 + cos(pi * (k - W) / (T - W))) / 2, then m, where T is the
//             horizon (total steps) and m the final factor (min_factor);
//   step:     gamma ^ floor((k - W) / every) for k >= W (decay by gamma every `every` steps).
// A schedule is a pure function of the step, so a resumed run follows it exactly.
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

namespace pose_aware_depth {

enum class LrScheduleKind { kConstant, kCosine, kStep };

/// "constant" | "cosine" | "step".
const char* lrScheduleName(LrScheduleKind kind);
/// Throws InputError listing the valid names for an unknown one.
LrScheduleKind parseLrScheduleKind(const std::string& name);

struct LrSchedule {
  LrScheduleKind kind = LrScheduleKind::kConstant;
  std::int64_t warmup_steps = 0;  ///< W, >= 0
  std::int64_t total_steps = 0;   ///< cosine horizon T (> W); 0: the run's planned steps (see resolve)
  double min_factor = 0.0;        ///< cosine: final factor m in [0, 1]
  std::int64_t step_every = 0;    ///< step: decay period, >= 1
  double gamma = 0.1;             ///< step: decay factor in (0, 1]

  /// Multiplier of the base learning rate at step k (0-based); in (0, 1] (0 only for cosine with m = 0
  /// at and after T).
  double factor(std::int64_t k) const;
  /// True when factor() is 1 for every step (constant, no warm-up): the trainer then never touches the
  /// optimiser's learning rate.
  bool isConstant() const { return kind == LrScheduleKind::kConstant && warmup_steps == 0; }
  /// Throws InputError "learning-rate schedule: ..." for inconsistent fields (after resolve()).
  void check() const;
  /// A copy whose cosine horizon is planned_steps when total_steps is 0.
  LrSchedule resolved(std::int64_t planned_steps) const;
  /// {"kind", "warmup_steps", and per kind "total_steps", "min_factor" / "step_every", "gamma"}.
  nlohmann::json toJson() const;
};

}  // namespace pose_aware_depth
