#include "pose_aware_depth/core/training/learning_rate_schedule.h"

#include <cmath>

#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {

const char* lrScheduleName(LrScheduleKind kind) {
  switch (kind) {
    case LrScheduleKind::kCosine: return "cosine";
    case LrScheduleKind::kStep: return "step";
    case LrScheduleKind::kConstant: break;
  }
  return "constant";
}

LrScheduleKind parseLrScheduleKind(const std::string& name) {
  if (name == "constant") return LrScheduleKind::kConstant;
  if (name == "cosine") return LrScheduleKind::kCosine;
  if (name == "step") return LrScheduleKind::kStep;
  throw InputError("unknown learning-rate schedule '" + name + "' (expected constant, cosine or step)");
}

double LrSchedule::factor(std::int64_t k) const {
  if (k < warmup_steps) return static_cast<double>(k + 1) / static_cast<double>(warmup_steps);
  const std::int64_t after = k - warmup_steps;
  switch (kind) {
    case LrScheduleKind::kCosine: {
      const std::int64_t span = total_steps - warmup_steps;
      if (span <= 0 || after >= span) return min_factor;
      const double t = static_cast<double>(after) / static_cast<double>(span);
      return min_factor + (1.0 - min_factor) * 0.5 * (1.0 + std::cos(3.14159265358979323846 * t));
    }
    case LrScheduleKind::kStep:
      return step_every > 0 ? std::pow(gamma, static_cast<double>(after / step_every)) : 1.0;
    case LrScheduleKind::kConstant: break;
  }
  return 1.0;
}

void LrSchedule::check() const {
  auto bad = [](const std::string& m) { throw InputError("learning-rate schedule: " + m); };
  if (warmup_steps < 0) bad("warm-up steps must be >= 0");
  if (kind == LrScheduleKind::kCosine) {
    if (total_steps <= warmup_steps) {
      bad("the cosine horizon (" + std::to_string(total_steps) + " steps) must exceed the warm-up (" +
          std::to_string(warmup_steps) + " steps); set --lr-steps or --max-steps");
    }
    if (!(min_factor >= 0 && min_factor <= 1)) bad("the final factor must be in [0, 1]");
  }
  if (kind == LrScheduleKind::kStep) {
    if (step_every < 1) bad("step decay needs a period >= 1 step (--lr-step-every)");
    if (!(gamma > 0 && gamma <= 1)) bad("the decay factor gamma must be in (0, 1]");
  }
}

LrSchedule LrSchedule::resolved(std::int64_t planned_steps) const {
  LrSchedule s = *this;
  if (s.kind == LrScheduleKind::kCosine && s.total_steps == 0) s.total_steps = planned_steps;
  return s;
}

nlohmann::json LrSchedule::toJson() const {
  nlohmann::json j = {{"kind", lrScheduleName(kind)}, {"warmup_steps", warmup_steps}};
  if (kind == LrScheduleKind::kCosine) {
    j["total_steps"] = total_steps;
    j["min_factor"] = min_factor;
  } else if (kind == LrScheduleKind::kStep) {
    j["step_every"] = step_every;
    j["gamma"] = gamma;
  }
  return j;
}

}  // namespace pose_aware_depth
