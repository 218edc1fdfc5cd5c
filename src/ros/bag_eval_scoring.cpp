// bag-eval's frame: pairing a colour image with its camera_info and ground truth, the true pose from
// the bag's tf, every model's pipeline on it (the nodelet's FramePipeline), the --write-bag outputs,
// and scoring it (with the oracle or the pipeline's floor alignment, and an unaligned copy).
#include <cmath>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/inference/model_contract.h"
#include "pose_aware_depth/PosePrior.h"
#include "pose_aware_depth/ros/bag_output.h"
#include "pose_aware_depth/ros/conversions.h"

#include "bag_eval_run.h"

namespace pose_aware_depth {
namespace bag_eval_internal {

namespace {

/// The message with the stamp nearest to `t` within `tol`, or end().
template <class Map>
typename Map::iterator nearest(Map& m, const ros::Time& t, double tol) {
  const ros::Duration d(tol);
  const ros::Time lo = t.toSec() > tol ? t - d : ros::Time(0, 0);
  auto it = m.lower_bound(lo);
  auto best = m.end();
  double best_dt = tol + 1.0;
  for (; it != m.end() && it->first <= t + d; ++it) {
    const double dt = std::abs((it->first - t).toSec());
    if (dt < best_dt) {
      best_dt = dt;
      best = it;
    }
  }
  return best;
}

}  // namespace

void BagEvalRun::processFrame(const ros::Time& stamp, const sensor_msgs::ImageConstPtr& img) {
  const std::string at = " (image stamp " + stampText(stamp) + ")";
  const auto info_it = nearest(infos, stamp, o.stamp_tolerance_s);
  if (info_it == infos.end()) {
    ++n_no_info;
    warnings.add("no_info", t.image + ": no camera_info on " + t.info + " within " + std::to_string(o.stamp_tolerance_s) +
                                " s of the image" + at + "; frame skipped (raise --stamp-tolerance if the driver "
                                "stamps them apart)");
    return;
  }
  const sensor_msgs::CameraInfoConstPtr info = info_it->second;
  const auto gt_it = nearest(gts, stamp, o.stamp_tolerance_s);
  sensor_msgs::ImageConstPtr gt;
  if (gt_it != gts.end()) {
    gt = gt_it->second;
    gts.erase(gt_it);
  }
  if (!gt) {
    ++n_no_gt;
    warnings.add("no_gt", t.image + ": no ground truth on " + t.gt + " within " + std::to_string(o.stamp_tolerance_s) +
                              " s" + at + "; frame not scored (check --gt-topic, or raise --stamp-tolerance)");
    if (!out) return;
  }
  cv::Mat rgb;
  const ros_conv::InputProblem ip = ros_conv::rgbFromImage(img, &rgb);
  if (!ip.ok()) {
    ++n_bad_image;
    warnings.add("bad_image:" + ip.what, t.image + ": " + ip.what + at + "; frame skipped. Fix: " + ip.fix);
    return;
  }
  const ros_conv::CameraInfoResult ci = ros_conv::intrinsicsFromCameraInfo(*info, static_cast<int>(img->width),
                                                                            static_cast<int>(img->height));
  if (!ci.problem.ok()) {
    ++n_bad_info;
    warnings.add("bad_info:" + ci.problem.what,
                 t.info + ": " + ci.problem.what + at + "; frame skipped. Fix: " + ci.problem.fix);
    return;
  }
  if (ci.distortion_nonzero) {
    warnings.add("distortion", t.info + ": non-zero distortion coefficients; the models expect rectified images "
                                        "(image_proc's image_rect_color), depth of unrectified images is wrong");
  }
  cv::Mat gt_m;
  CameraPose truth;
  bool scorable = static_cast<bool>(gt);
  if (gt) {
    std::string why;
    if (!depthGroundTruthFromMsg(*gt, &gt_m, &why)) {
      ++n_bad_gt;
      warnings.add("bad_gt:" + gt->encoding, t.gt + ": " + why + at + "; frame not scored");
      scorable = false;
    } else if (gt_m.cols != static_cast<int>(img->width) || gt_m.rows != static_cast<int>(img->height)) {
      ++n_bad_gt;
      warnings.add("gt_size", t.gt + ": ground truth " + std::to_string(gt_m.cols) + "x" + std::to_string(gt_m.rows) +
                                  " differs from the colour image " + std::to_string(img->width) + "x" +
                                  std::to_string(img->height) + at +
                                  "; it must be registered to the colour camera (depth_image_proc/register); "
                                  "frame not scored");
      scorable = false;
    }
  }
  if (scorable) {
    const std::string cam = ros_conv::tfFrameId(gt->header.frame_id.empty() ? img->header.frame_id : gt->header.frame_id);
    const TfResult g = lookup.lookup(o.true_gravity_frame, cam, gt->header.stamp, 0.0);
    const TfResult h = lookup.lookup(o.true_floor_frame, cam, gt->header.stamp, 0.0);
    if (!g.ok || !h.ok) {
      ++n_no_true_pose;
      warnings.add("no_true_pose", "no true pose from tf at the ground-truth stamp " + stampText(gt->header.stamp) + ": " +
                                       (g.ok ? h.error : g.error) + "; frame not scored (the bag needs " +
                                       o.true_gravity_frame + " -> ... -> " + cam + " and " + o.true_floor_frame +
                                       " -> ... -> " + cam + " in tf; choose the frames with --true-gravity-frame / "
                                       "--true-floor-frame)");
      scorable = false;
    } else {
      truth = poseFromGravityAlignedTransforms(g.transform.rotation(), h.transform);
    }
  }

  FrameInput in;
  in.rgb = rgb;
  in.intrinsics = ci.intrinsics;
  in.stamp = img->header.stamp;
  in.frame_id = ros_conv::tfFrameId(img->header.frame_id);
  std::vector<FrameResult> res(pipes.size());
  bool all_depth = true;
  for (std::size_t i = 0; i < pipes.size(); ++i) {
    try {
      res[i] = pipes[i]->process(in, &lookup, static_cast<bool>(out));
    } catch (const InputError& e) {
      ++n_predict_error;
      warnings.add("predict_error:" + labels[i], labels[i] + ": the pipeline rejected the frame" + at + ": " + e.what());
      res[i].outcome = FrameOutcome::kWaitingForPose;
      res[i].pose_status = e.what();
      ++outcome[i]["error"];
      all_depth = false;
      continue;
    }
    const FrameResult& r = res[i];
    if (!r.issue.empty()) {
      ++outcome[i]["issue:" + r.issue.kind];
      warnings.add("issue:" + labels[i] + ":" + r.issue.kind,
                   labels[i] + ": " + r.issue.what + at + ". Fix: " + r.issue.fix);
    }
    switch (r.outcome) {
      case FrameOutcome::kDepth:
        ++outcome[i]["depth"];
        if (r.prior.stale) ++outcome[i]["depth_with_stale_pose"];
        if (r.prior.outside_room) ++outcome[i]["pose_outside_room"];
        predict_ms[i] += r.predict_ms;
        ++predicted[i];
        break;
      case FrameOutcome::kWaitingForPose:
        ++outcome[i]["waiting_for_pose"];
        all_depth = false;
        break;
      case FrameOutcome::kSkippedStale:
        ++outcome[i]["skipped_stale_pose"];
        all_depth = false;
        break;
    }
  }
  ++n_frames_processed;

  if (out) {
    for (std::size_t i = 0; i < pipes.size(); ++i) {
      if (res[i].outcome != FrameOutcome::kDepth) continue;
      const std::string ns = "/bag_eval/" + labels[i];
      std_msgs::Header hd = img->header;
      // Marked as padepth's (bag_output.h): a later --write-bag may replace this file, never a recording.
      out->write(ns + "/depth/image", stamp, *ros_conv::depthToMsg(res[i].depth, hd),
                 padepthConnectionHeader<sensor_msgs::Image>(ns + "/depth/image"));
      out->write(ns + "/depth/camera_info", stamp, *ros_conv::cameraInfoFor(res[i].intrinsics, hd),
                 padepthConnectionHeader<sensor_msgs::CameraInfo>(ns + "/depth/camera_info"));
      out->write(ns + "/pose_prior", stamp, ros_conv::posePriorToMsg(res[i].prior, hd),
                 padepthConnectionHeader<PosePrior>(ns + "/pose_prior"));
      if (!res[i].cpp_map.empty()) {
        out->write(ns + "/cpp_map", stamp, *ros_conv::depthToMsg(res[i].cpp_map, hd),
                   padepthConnectionHeader<sensor_msgs::Image>(ns + "/cpp_map"));
      }
    }
  }
  if (!scorable) return;
  if (!all_depth) {
    ++n_without_depth;
    return;
  }
  for (std::size_t i = 0; i < pipes.size(); ++i) {
    ModelScore& score = *result.scores[i];
    const PosePriorInfo* prior = pipes[i]->usesPose() ? &res[i].prior : nullptr;
    const ModelContract& contract = pipes[i]->predictor().contract();
    const FrameResult& r = res[i];
    if (oracle) {
      // The pipeline ran without alignment: its depth is the unaligned copy; the oracle aligns the raw
      // output from this frame's ground truth (the same code as `padepth eval --align median|lsq`).
      FrameAlignment fa;
      const cv::Mat aligned = alignedDepth(r.model_raw, r.geometry, contract, o.oracle, gt_m, CameraPose(),
                                           FloorAlignmentOptions(), &fa);
      score.addFrame(gt->header.stamp.toSec(), aligned, gt_m, truth, prior);
      json aj = {{"refused", fa.refused}};
      if (fa.refused) {
        ++outcome[i]["alignment_refused"];
      } else {
        aj["scale"] = fa.alignment.scale;
        aj["shift"] = fa.alignment.shift;
        align_scales[i].push_back(fa.alignment.scale);
      }
      score.addUnalignedFrame(r.depth, gt_m, truth, aj);
    } else if (pipes[i]->aligning()) {
      score.addFrame(gt->header.stamp.toSec(), r.depth, gt_m, truth, prior);
      const cv::Mat plain = alignedDepth(r.model_raw, r.geometry, contract, EvalAlignment::kNone, gt_m,
                                         CameraPose(), FloorAlignmentOptions(), nullptr);
      // floor_scale never uncovers a frame: without a strong fit it keeps the model's own scale.
      const bool kept = !r.align.fitted && !r.align.held && !r.align.floor_scale.empty();
      const bool refused = !r.align.fitted && !r.align.held && !kept;
      json aj = {{"refused", refused}, {"fitted", r.align.fitted}, {"held", r.align.held},
                 {"fit", r.align.fit}, {"support", r.align.support}, {"band_support", r.align.band_support},
                 {"candidates", r.align.candidates}};
      if (!r.align.floor_scale.empty()) aj["floor_scale"] = r.align.floor_scale;
      if (kept) ++outcome[i]["alignment_kept_model_scale"];
      if (!r.align.fit.empty()) ++outcome[i]["alignment_fit_" + r.align.fit];
      if (refused) {
        ++outcome[i]["alignment_refused"];
      } else {
        aj["scale"] = r.align.scale;
        aj["shift"] = r.align.shift;
        align_scales[i].push_back(r.align.scale);
      }
      align_steps[i].push_back(std::isfinite(r.align.scale) ? std::log(r.align.scale) : std::nan(""));
      if (r.align.held) ++outcome[i]["alignment_held"];
      if (std::isfinite(r.align.frame_scale)) aj["frame_scale"] = r.align.frame_scale;
      if (!r.align.reason.empty()) aj["reason"] = r.align.reason;
      score.addUnalignedFrame(plain, gt_m, truth, aj);
    } else {
      score.addFrame(gt->header.stamp.toSec(), r.depth, gt_m, truth, prior);
    }
  }
  ++n_scored;
  if (o.max_frames > 0 && n_scored >= o.max_frames) stop = true;
}

}  // namespace bag_eval_internal
}  // namespace pose_aware_depth
