#include "pose_aware_depth/ros/bag_eval.h"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <unistd.h>

#include <boost/make_shared.hpp>
#include <ros/serialization.h>
#include <rosbag/bag.h>
#include <rosbag/exceptions.h>
#include <rosbag/view.h>
#include <cv_bridge/cv_bridge.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <tf2/buffer_core.h>
#include <tf2_msgs/TFMessage.h>

#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/base/input_limits.h"
#include "pose_aware_depth/core/base/printable.h"
#include "pose_aware_depth/inference/depth_predictor.h"
#include "pose_aware_depth/inference/model_contract.h"
#include "pose_aware_depth/ros/compressed_image.h"
#include "pose_aware_depth/ros/conversions.h"
#include "pose_aware_depth/ros/tf_lookup.h"

namespace pose_aware_depth {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using Clock = std::chrono::steady_clock;

std::string withSlash(const std::string& topic) {
  if (topic.empty() || topic[0] == '/') return topic;
  return "/" + topic;
}

std::string fmtStamp(const ros::Time& t) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.6f", t.toSec());
  return buf;
}

std::string shellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

bool startsWithBagMagic(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  char buf[13] = {0};
  f.read(buf, 13);
  return f.gcount() == 13 && std::memcmp(buf, "#ROSBAG V2.0\n", 13) == 0;
}

/// First-occurrence warnings with counts: the report lists each kind once.
class WarningLog {
 public:
  explicit WarningLog(std::function<void(const std::string&)> sink) : sink_(std::move(sink)) {}
  void add(const std::string& kind, const std::string& text) {
    auto it = entries_.find(kind);
    if (it == entries_.end()) {
      order_.push_back(kind);
      entries_[kind] = {text, 1};
      if (sink_) sink_(text);
    } else {
      ++it->second.count;
    }
  }
  std::vector<std::string> lines() const {
    std::vector<std::string> out;
    for (const std::string& k : order_) {
      const Entry& e = entries_.at(k);
      out.push_back(e.count > 1 ? e.text + " [" + std::to_string(e.count) + " times]" : e.text);
    }
    return out;
  }

 private:
  struct Entry {
    std::string text;
    std::int64_t count = 0;
  };
  std::function<void(const std::string&)> sink_;
  std::map<std::string, Entry> entries_;
  std::vector<std::string> order_;
};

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

/// The alignment a model's scored depth goes through (null: none), for metrics.json and report.md.
json alignmentInfo(FramePipeline& pipe, EvalAlignment oracle) {
  const DepthOutputKind kind = pipe.predictor().contract().output_kind;
  if (oracle != EvalAlignment::kNone) {
    return {{"mode", evalAlignmentName(oracle)},
            {"description", evalAlignmentDescription(oracle, kind)},
            {"oracle", true},
            {"output_kind", depthOutputKindName(kind)}};
  }
  if (!pipe.aligning()) return json();
  return {{"mode", "floor"},
          {"description", evalAlignmentDescription(EvalAlignment::kFloor, kind) +
                              "; as the nodelet aligns: the log-scale filter with time constant align_smoothing_s = " +
                              std::to_string(pipe.config().align_smoothing_s) +
                              " s, and a refused frame borrows the filtered alignment of a recent one"},
          {"oracle", false},
          {"output_kind", depthOutputKindName(kind)},
          {"align_smoothing_s", pipe.config().align_smoothing_s}};
}

json contractInfo(const DepthPredictor& p, const FramePipeline& pipe, EvalAlignment oracle) {
  const ModelContract& c = p.contract();
  return {{"architecture", c.architecture},
          {"pose_encoding", poseEncodingName(c.pose_encoding)},
          {"uses_pose", c.usesPose()},
          {"input", {{"width", c.input_width}, {"height", c.input_height}, {"channels", c.input_channels}}},
          {"ceiling_m", pipe.ceiling()},
          {"ceiling_overridden", pipe.ceilingOverridden()},
          {"output_kind", depthOutputKindName(c.output_kind)},
          {"align", oracle != EvalAlignment::kNone ? evalAlignmentName(oracle) : pipe.aligning() ? "floor" : "none"},
          {"align_smoothing_s", pipe.config().align_smoothing_s},
          {"training", c.document.contains("training") ? c.document["training"] : json()}};
}

struct TopicInfo {
  std::string datatype;
  std::uint32_t messages = 0;
};

/// Largest message read from a bag: a 64 Mpx (input_limits.h) float image is 256 MiB.
constexpr std::uint32_t kMaxMessageBytes = 512u << 20;

/// m.instantiate<M>() with every length in the message checked against its size first
/// (ros_conv::decodeMessage): a corrupt length in a bag costs one message, never gigabytes. Null for
/// another type (as instantiate) or, with *why set, for a message that does not decode.
template <class M>
boost::shared_ptr<const M> decodeInstance(const rosbag::MessageInstance& m, ros_conv::WireType type, std::string* why) {
  why->clear();
  if (!m.isType<M>()) return nullptr;
  const std::uint32_t size = m.size();
  if (size > kMaxMessageBytes) {
    *why = "message of " + std::to_string(size) + " bytes is larger than the " + std::to_string(kMaxMessageBytes) +
           "-byte limit";
    return nullptr;
  }
  std::vector<std::uint8_t> bytes(size);
  ros::serialization::OStream os(bytes.data(), size);
  m.write(os);
  auto msg = boost::make_shared<M>();
  if (!ros_conv::decodeMessage(type, bytes.data(), bytes.size(), msg.get(), why)) return nullptr;
  return msg;
}

// ---- opening the bag ---------------------------------------------------------------------------------

/// A temporary folder removed with everything in it when this goes out of scope: on every exit path
/// of evaluateBag, an exception (a bad topic, a model error) included.
class ScopedFolder {
 public:
  ScopedFolder() = default;
  ScopedFolder(const ScopedFolder&) = delete;
  ScopedFolder& operator=(const ScopedFolder&) = delete;
  ~ScopedFolder() { remove(); }
  void set(const fs::path& p) { path_ = p; }
  void remove() {
    if (path_.empty()) return;
    std::error_code ec;
    fs::remove_all(path_, ec);
    path_.clear();
  }

 private:
  fs::path path_;
};

// The first bytes of a small text file, escaped for a message ("" when unreadable).
std::string fileHead(const fs::path& path, std::size_t max_bytes) {
  std::ifstream f(path, std::ios::binary);
  std::string text(max_bytes + 1, '\0');
  f.read(&text[0], static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(std::max<std::streamsize>(f.gcount(), 0)));
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r' || text.back() == ' ')) text.pop_back();
  return printable(text, max_bytes);
}

// Opens `path`; a bag whose index is missing or unreadable (recording killed, file cut short) is
// reindexed into a copy in a folder under temp_dir with `rosbag reindex` when allowed; *reindex_dir
// owns that folder (removed when the caller is done, whatever happens). *damage says what is wrong
// with the bag ("" for a sound bag). Returns the path read.
std::string openBag(const BagEvalOptions& o, rosbag::Bag* bag, WarningLog* warnings, json* source,
                    ScopedFolder* reindex_dir, std::string* damage) {
  const std::string& path = o.bag_path;
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    throw InputError("bag '" + path + "' does not exist (make one with `padepth synth-bag --out " + path + "`)");
  }
  if (!fs::is_regular_file(path, ec)) throw InputError("bag '" + path + "' is not a file");
  if (!startsWithBagMagic(path)) {
    throw InputError("'" + path + "' is not a ROS bag (no '#ROSBAG V2.0' header): give a bag recorded with "
                     "rosbag record or written by `padepth synth-bag`");
  }
  std::string reason;
  try {
    bag->open(path, rosbag::bagmode::Read);
    return path;
  } catch (const rosbag::BagUnindexedException& e) {
    reason = "it has no index (recording stopped without closing the bag?)";
  } catch (const rosbag::BagException& e) {
    reason = std::string("its index cannot be read (") + printable(e.what(), 200) + "; truncated or corrupt file?)";
  }
  if (!o.reindex_truncated) {
    throw InputError("bag '" + path + "' cannot be opened: " + reason + ". Run `rosbag reindex " + path +
                     "` (or leave out --no-reindex) and try again");
  }
  // The folder name is unique per process and call (a second evaluateBag in the same process, e.g.
  // in a test, must not share or remove the first one's).
  static std::atomic<unsigned> calls{0};
  const fs::path dir = fs::path(o.temp_dir.empty() ? fs::temp_directory_path(ec).string() : o.temp_dir) /
                       ("padepth_reindex_" + std::to_string(::getpid()) + "_" + std::to_string(calls++));
  fs::create_directories(dir, ec);
  reindex_dir->set(dir);
  const std::string cmd = "PATH=/usr/bin:$PATH rosbag reindex --quiet --output-dir=" + shellQuote(dir.string()) + " " +
                          shellQuote(path) + " > " + shellQuote((dir / "reindex.log").string()) + " 2>&1";
  const int rc = std::system(cmd.c_str());
  const std::string copy = (dir / fs::path(path).filename()).string();
  try {
    bag->close();  // a failed open can leave the file open
  } catch (const std::exception&) {
  }
  try {
    if (!fs::exists(copy, ec)) throw rosbag::BagException("rosbag reindex wrote no copy (exit status " + std::to_string(rc) + ")");
    bag->open(copy, rosbag::bagmode::Read);
  } catch (const rosbag::BagException& e) {
    // The folder is removed on the way out, so the log goes into the message.
    const std::string log = fileHead(dir / "reindex.log", 400);
    throw InputError("bag '" + path + "' is damaged and cannot be opened: " + reason +
                     "; reindexing a temporary copy failed too (" + printable(e.what(), 200) +
                     (log.empty() ? std::string() : "; rosbag reindex said: " + log) +
                     "). The file is damaged beyond what rosbag reindex recovers");
  }
  *damage = "the bag is damaged (" + reason + ") and was read from a copy reindexed by `rosbag reindex`";
  warnings->add("reindexed", "bag '" + path + "': " + reason + "; evaluated a copy reindexed by `rosbag reindex`: "
                                 "messages after the damage are lost, results are partial");
  (*source)["reindexed"] = true;
  (*source)["reindexed_copy"] = copy;
  (*source)["damage"] = reason;
  (*source)["reindexed_copy_removed"] = true;  // the temporary copy is removed when the evaluation ends
  return copy;
}

}  // namespace

std::string modelLabel(const std::string& model_path, const std::vector<std::string>& taken) {
  std::string stem = fs::path(model_path).filename().string();
  if (stem.size() > 3 && stem.substr(stem.size() - 3) == ".pt") stem = stem.substr(0, stem.size() - 3);
  std::string label;
  for (char c : stem) label += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  if (label.empty() || !std::isalpha(static_cast<unsigned char>(label[0]))) label = "m_" + label;
  std::string out = label;
  for (int i = 2; std::find(taken.begin(), taken.end(), out) != taken.end(); ++i) out = label + "_" + std::to_string(i);
  return out;
}

BagEvalResult evaluateBag(const BagEvalOptions& o) {
  const auto t_start = Clock::now();
  if (o.model_paths.empty()) throw InputError("bag-eval: no model given (--model MODEL.pt)");
  if (o.model_paths.size() > 8) throw InputError("bag-eval: at most 8 models can be compared side by side");
  if (!(o.stamp_tolerance_s >= 0.0 && std::isfinite(o.stamp_tolerance_s))) {
    throw InputError("bag-eval: the stamp tolerance must be finite and >= 0");
  }
  if (!(o.reorder_window_s >= 0.0 && std::isfinite(o.reorder_window_s))) {
    throw InputError("bag-eval: the reorder window must be finite and >= 0");
  }
  if (o.oracle == EvalAlignment::kFloor) {
    throw InputError("bag-eval: the floor alignment runs in the pipeline (pipeline.align floor), not as an oracle");
  }
  const bool oracle = o.oracle != EvalAlignment::kNone;
  BagEvalResult result;
  WarningLog warnings(o.warn);
  EvalReport& report = result.report;
  report.tool = "padepth bag-eval";
  report.title = "padepth bag-eval: " + fs::path(o.bag_path).filename().string();
  report.pose_source = poseSourceName(o.pipeline.pose.source);
  report.depth_min_m = o.depth_min_m;
  report.depth_max_m = o.depth_max_m;

  // ---- models first: the cheapest mistake to report ----
  std::vector<std::unique_ptr<FramePipeline>> pipes;
  std::vector<std::string> labels;
  for (const std::string& path : o.model_paths) {
    FramePipelineConfig cfg = o.pipeline;
    cfg.model_path = path;
    cfg.output_resolution = OutputResolution::kInput;  // scored at the ground truth's (= image's) resolution
    cfg.pose.imu_wait_s = 0.0;                          // offline: the IMU data is already there
    if (oracle) {
      // The oracle aligns the raw output from the ground truth: the pipeline must not align it first.
      cfg.align = "none";
      cfg.allow_unaligned_relative = true;
    }
    pipes.emplace_back(new FramePipeline(cfg));
    labels.push_back(modelLabel(path, labels));
    result.scores.emplace_back(new ModelScore(labels.back(), path, o.depth_min_m, o.depth_max_m));
    result.scores.back()->info() = contractInfo(pipes.back()->predictor(), *pipes.back(), o.oracle);
    result.scores.back()->alignment() = alignmentInfo(*pipes.back(), o.oracle);
  }
  bool need_imu = false, need_tf_for_pose = false;
  for (const auto& p : pipes) {
    need_imu = need_imu || p->needsImu();
    need_tf_for_pose = need_tf_for_pose || p->needsTf();
  }

  // ---- the bag and its topics ----
  rosbag::Bag bag;
  json& source = report.source;
  source["bag"] = o.bag_path;
  ScopedFolder reindex_dir;  // a reindexed copy of a damaged bag; removed on every way out
  std::string damage;
  const std::string read_path = openBag(o, &bag, &warnings, &source, &reindex_dir, &damage);
  // Errors about the bag's content say first that the bag was damaged: a reindexed copy of a cut
  // bag may hold nothing, and "the bag is empty" alone would hide why.
  const std::string bag_name = "bag '" + o.bag_path + "'" + (damage.empty() ? std::string() : " (" + damage + ")");
  const BagEvalTopics t{withSlash(o.topics.image), withSlash(o.topics.info), withSlash(o.topics.gt),
                        withSlash(o.topics.imu), withSlash(o.topics.tf), withSlash(o.topics.tf_static)};
  std::map<std::string, TopicInfo> topics;
  ros::Time bag_begin, bag_end;
  {
    rosbag::View all(bag);
    for (const rosbag::ConnectionInfo* c : all.getConnections()) topics[withSlash(c->topic)].datatype = c->datatype;
    for (auto& kv : topics) kv.second.messages = rosbag::View(bag, rosbag::TopicQuery(kv.first)).size();
    if (all.size() > 0) {
      bag_begin = all.getBeginTime();
      bag_end = all.getEndTime();
    }
  }
  auto listing = [&] {
    std::string s;
    for (const auto& kv : topics) {
      s += "\n  " + kv.first + " (" + kv.second.datatype + ", " + std::to_string(kv.second.messages) + " messages)";
    }
    if (!s.empty()) return s;
    return damage.empty() ? std::string(" (none: the bag is empty)")
                          : std::string(" (none: the reindexed copy of the damaged bag holds no messages)");
  };
  auto require = [&](const std::string& topic, const std::string& type, const std::string& flag, const std::string& why) {
    const auto it = topics.find(topic);
    if (it == topics.end() || it->second.messages == 0) {
      throw InputError(bag_name + " has no messages on " + topic + " (" + why + "); choose the topic with " +
                       flag + ". Topics in the bag:" + listing());
    }
    if (it->second.datatype != type) {
      throw InputError(bag_name + ": " + topic + " carries " + it->second.datatype + ", expected " + type +
                       " (" + why + "); choose another topic with " + flag);
    }
  };
  // Colour and ground truth may be recorded compressed (image_transport's compressed / compressedDepth).
  auto requireImage = [&](const std::string& topic, const std::string& flag, const std::string& why) {
    const auto it = topics.find(topic);
    const bool compressed = it != topics.end() && it->second.datatype == "sensor_msgs/CompressedImage";
    require(topic, compressed ? "sensor_msgs/CompressedImage" : "sensor_msgs/Image", flag, why);
    return compressed;
  };
  const bool image_compressed = requireImage(t.image, "--image-topic", "the rectified colour images");
  require(t.info, "sensor_msgs/CameraInfo", "--info-topic", "the colour camera's intrinsics");
  const bool gt_compressed = requireImage(t.gt, "--gt-topic", "the ground-truth depth");
  if (need_imu) require(t.imu, "sensor_msgs/Imu", "--imu-topic", "pose source imu");
  const bool have_tf = topics.count(t.tf) && topics[t.tf].messages > 0;
  const bool have_static = topics.count(t.tf_static) && topics[t.tf_static].messages > 0;
  if (!have_tf && !have_static) {
    throw InputError(bag_name + " has no tf (" + t.tf + ", " + t.tf_static +
                     "): the true pose for the breakdowns comes from the tf chain " + o.true_gravity_frame + " -> ... -> "
                     "camera (gravity) and " + o.true_floor_frame + " -> ... -> camera (height)" +
                     (need_tf_for_pose ? std::string(", and the pose source needs it too") : std::string()) +
                     ". Topics in the bag:" + listing());
  }
  source["read_path"] = read_path;
  source["image_topic"] = t.image;
  source["info_topic"] = t.info;
  source["gt_topic"] = t.gt;
  source["imu_topic"] = need_imu ? json(t.imu) : json();
  source["tf_topics"] = {t.tf, t.tf_static};
  source["begin_stamp"] = bag_begin.toSec();
  source["duration_s"] = (bag_end - bag_begin).toSec();
  json topic_json = json::object();
  for (const auto& kv : topics) topic_json[kv.first] = {{"type", kv.second.datatype}, {"messages", kv.second.messages}};
  source["topics"] = topic_json;
  report.true_pose = {{"from", "tf"},
                      {"gravity_frame", o.true_gravity_frame},
                      {"floor_frame", o.true_floor_frame},
                      {"description", "from the bag's tf chain at each ground-truth stamp: gravity = -z of " +
                                          o.true_gravity_frame + ", height = z of the optical origin in " +
                                          o.true_floor_frame}};

  // ---- output bag ----
  std::unique_ptr<rosbag::Bag> out;
  if (!o.write_bag_path.empty()) {
    out.reset(new rosbag::Bag());
    try {
      out->open(o.write_bag_path, rosbag::bagmode::Write);
    } catch (const rosbag::BagException& e) {
      throw InputError("--write-bag '" + o.write_bag_path + "' cannot be written: " + e.what() + " (does the folder exist?)");
    }
    out->setCompression(rosbag::compression::LZ4);
  }

  // ---- tf ----
  tf2::BufferCore buffer(ros::Duration(60.0));
  const BufferCoreLookup lookup(buffer);
  std::int64_t n_tf = 0, n_tf_static = 0, n_tf_rejected = 0;
  auto feedTf = [&](const tf2_msgs::TFMessage& m, bool is_static) {
    for (const geometry_msgs::TransformStamped& tr : m.transforms) {
      geometry_msgs::TransformStamped x = tr;
      x.header.frame_id = ros_conv::tfFrameId(x.header.frame_id);
      x.child_frame_id = ros_conv::tfFrameId(x.child_frame_id);
      // tf2 throws for a stamp near the end of ros::Time's range (its cache pruning overflows, found
      // by fuzz_bag_stream): one bad transform must not stop reading the bag.
      try {
        if (!buffer.setTransform(x, "bag", is_static)) ++n_tf_rejected;
      } catch (const std::exception&) {
        ++n_tf_rejected;
      }
    }
  };
  bool complete = true;
  std::string stop_reason;
  if (have_static) {
    try {
      rosbag::View sv(bag, rosbag::TopicQuery(t.tf_static));
      for (const rosbag::MessageInstance& m : sv) {
        std::string why;
        const tf2_msgs::TFMessage::ConstPtr msg = decodeInstance<tf2_msgs::TFMessage>(m, ros_conv::WireType::kTfMessage, &why);
        if (!msg) {
          warnings.add("undecodable_static", t.tf_static + ": a message is not a readable tf2_msgs/TFMessage (type " +
                                                 m.getDataType() + ", md5 " + m.getMD5Sum() +
                                                 (why.empty() ? std::string() : ", " + why) + "); skipped");
          continue;
        }
        feedTf(*msg, true);
        ++n_tf_static;
      }
    } catch (const std::exception& e) {
      warnings.add("tf_static_read", "reading " + t.tf_static + " failed: " + e.what() + " (static transforms may be missing)");
    }
  }

  // ---- per-frame work ----
  std::map<ros::Time, sensor_msgs::ImageConstPtr> images, gts;
  std::map<ros::Time, sensor_msgs::CameraInfoConstPtr> infos;
  std::int64_t n_images = 0, n_infos = 0, n_gts = 0, n_imu = 0, n_frames_processed = 0, n_scored = 0;
  std::int64_t n_no_info = 0, n_no_gt = 0, n_gt_unmatched = 0, n_bad_image = 0, n_bad_info = 0, n_bad_gt = 0;
  std::int64_t n_no_true_pose = 0, n_without_depth = 0, n_predict_error = 0, n_undecodable = 0;
  std::vector<std::map<std::string, std::int64_t>> outcome(pipes.size());
  std::vector<double> predict_ms(pipes.size(), 0.0);
  std::vector<std::int64_t> predicted(pipes.size(), 0);
  std::vector<std::vector<double>> align_scales(pipes.size());  // per model, of the aligned scored frames
  bool stop = false;

  auto processFrame = [&](const ros::Time& stamp, const sensor_msgs::ImageConstPtr& img) {
    const std::string at = " (image stamp " + fmtStamp(stamp) + ")";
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
        warnings.add("no_true_pose", "no true pose from tf at the ground-truth stamp " + fmtStamp(gt->header.stamp) + ": " +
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
        out->write(ns + "/depth/image", stamp, *ros_conv::depthToMsg(res[i].depth, hd));
        out->write(ns + "/depth/camera_info", stamp, *ros_conv::cameraInfoFor(res[i].intrinsics, hd));
        out->write(ns + "/pose_prior", stamp, ros_conv::posePriorToMsg(res[i].prior, hd));
        if (!res[i].cpp_map.empty()) out->write(ns + "/cpp_map", stamp, *ros_conv::depthToMsg(res[i].cpp_map, hd));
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
        const bool refused = !r.align.fitted && !r.align.held;
        json aj = {{"refused", refused}, {"fitted", r.align.fitted}, {"held", r.align.held},
                   {"support", r.align.support}, {"candidates", r.align.candidates}};
        if (refused) {
          ++outcome[i]["alignment_refused"];
        } else {
          aj["scale"] = r.align.scale;
          aj["shift"] = r.align.shift;
          align_scales[i].push_back(r.align.scale);
        }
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
  };

  auto processReady = [&](const ros::Time& now, bool flush) {
    while (!images.empty() && !stop && (flush || images.begin()->first + ros::Duration(o.reorder_window_s) <= now)) {
      const auto it = images.begin();
      const ros::Time stamp = it->first;
      const sensor_msgs::ImageConstPtr img = it->second;
      images.erase(it);
      processFrame(stamp, img);
      if (o.progress) {
        BagEvalProgress p;
        p.frames_processed = n_frames_processed;
        p.frames_scored = n_scored;
        const double span = (bag_end - bag_begin).toSec();
        p.bag_fraction = span > 0 ? std::min(1.0, std::max(0.0, (now - bag_begin).toSec() / span)) : 1.0;
        if (flush) p.bag_fraction = 1.0;
        o.progress(p);
      }
    }
    // Forget what can no longer be paired: older than every pending image and the window.
    const double keep_s = o.reorder_window_s + o.stamp_tolerance_s + 1.0;
    const ros::Time horizon = now.toSec() > keep_s ? now - ros::Duration(keep_s) : ros::Time(0, 0);
    const ros::Time oldest_pending = images.empty() ? horizon : std::min(horizon, images.begin()->first);
    const ros::Time cut = oldest_pending.toSec() > o.stamp_tolerance_s
                              ? oldest_pending - ros::Duration(o.stamp_tolerance_s)
                              : ros::Time(0, 0);
    while (!gts.empty() && gts.begin()->first < cut) {
      ++n_gt_unmatched;
      gts.erase(gts.begin());
    }
    while (!infos.empty() && infos.begin()->first < cut) infos.erase(infos.begin());
  };

  std::vector<std::string> stream_topics = {t.image, t.info, t.gt};
  if (have_tf) stream_topics.push_back(t.tf);
  if (need_imu || (out && o.write_bag_inputs)) {
    if (topics.count(t.imu)) stream_topics.push_back(t.imu);
  }
  if (out && o.write_bag_inputs && have_static) stream_topics.push_back(t.tf_static);
  ros::Time now = bag_begin;
  try {
    rosbag::View view(bag, rosbag::TopicQuery(stream_topics));
    for (const rosbag::MessageInstance& m : view) {
      if (stop) break;
      const std::string topic = withSlash(m.getTopic());
      now = std::max(now, m.getTime());
      if (out && o.write_bag_inputs) out->write(m.getTopic(), m.getTime(), m, m.getConnectionHeader());
      if (m.getMD5Sum() != "*" && topic != t.tf_static) {
        const bool known = (topic == t.tf && m.isType<tf2_msgs::TFMessage>()) ||
                           (topic == t.imu && m.isType<sensor_msgs::Imu>()) ||
                           (topic == t.image && (image_compressed ? m.isType<sensor_msgs::CompressedImage>()
                                                                  : m.isType<sensor_msgs::Image>())) ||
                           (topic == t.gt && (gt_compressed ? m.isType<sensor_msgs::CompressedImage>()
                                                            : m.isType<sensor_msgs::Image>())) ||
                           (topic == t.info && m.isType<sensor_msgs::CameraInfo>());
        if (!known) {
          ++n_undecodable;
          warnings.add("wrong_type:" + topic, topic + ": a message of type " + m.getDataType() + " (md5 " + m.getMD5Sum() +
                                                  ") cannot be read as the expected type; skipped");
          continue;
        }
      }
      std::string why;  // set by decodeInstance for a message that does not decode
      try {
        if (topic == t.tf) {
          const tf2_msgs::TFMessage::ConstPtr msg = decodeInstance<tf2_msgs::TFMessage>(m, ros_conv::WireType::kTfMessage, &why);
          if (msg) {
            feedTf(*msg, false);
            ++n_tf;
          }
        } else if (topic == t.imu) {
          const sensor_msgs::Imu::ConstPtr msg = decodeInstance<sensor_msgs::Imu>(m, ros_conv::WireType::kImu, &why);
          if (msg) {
            ++n_imu;
            const ImuMeasurement s = ros_conv::imuFromMsg(*msg);
            for (auto& p : pipes) {
              if (p->needsImu()) p->addImu(s, msg->header.frame_id);
            }
          }
        } else if (topic == t.image && image_compressed) {
          // Decoded here into an rgb8 Image, so the frame code below is the same for both.
          const sensor_msgs::CompressedImage::ConstPtr msg = m.instantiate<sensor_msgs::CompressedImage>();
          if (msg) {
            ++n_images;
            cv::Mat rgb;
            const ros_conv::InputProblem ip = ros_conv::rgbFromCompressed(*msg, &rgb);
            if (!ip.ok()) {
              ++n_bad_image;
              warnings.add("bad_image:" + ip.what, t.image + ": " + ip.what + " (image stamp " +
                                                       fmtStamp(msg->header.stamp) + "); frame skipped. Fix: " + ip.fix);
            } else {
              images[msg->header.stamp] = cv_bridge::CvImage(msg->header, "rgb8", rgb).toImageMsg();
            }
          }
        } else if (topic == t.gt && gt_compressed) {
          const sensor_msgs::CompressedImage::ConstPtr msg = m.instantiate<sensor_msgs::CompressedImage>();
          if (msg) {
            ++n_gts;
            cv::Mat depth;
            const ros_conv::InputProblem ip = ros_conv::depthFromCompressed(*msg, &depth);
            if (!ip.ok()) {
              ++n_bad_gt;
              warnings.add("bad_gt:" + ip.what, t.gt + ": " + ip.what + " (stamp " + fmtStamp(msg->header.stamp) +
                                                    "); frame not scored. Fix: " + ip.fix);
            } else {
              gts[msg->header.stamp] = ros_conv::depthToMsg(depth, msg->header);
            }
          }
        } else if (topic == t.image) {
          const sensor_msgs::Image::ConstPtr msg = decodeInstance<sensor_msgs::Image>(m, ros_conv::WireType::kImage, &why);
          if (msg) {
            ++n_images;
            images[msg->header.stamp] = msg;
          }
        } else if (topic == t.info) {
          const sensor_msgs::CameraInfo::ConstPtr msg = decodeInstance<sensor_msgs::CameraInfo>(m, ros_conv::WireType::kCameraInfo, &why);
          if (msg) {
            ++n_infos;
            infos[msg->header.stamp] = msg;
          }
        } else if (topic == t.gt) {
          const sensor_msgs::Image::ConstPtr msg = decodeInstance<sensor_msgs::Image>(m, ros_conv::WireType::kImage, &why);
          if (msg) {
            ++n_gts;
            gts[msg->header.stamp] = msg;
          }
        }
      } catch (const ros::serialization::StreamOverrunException& e) {
        why = e.what();
      }
      if (!why.empty()) {
        ++n_undecodable;
        warnings.add("undecodable", "a message on " + topic + " at bag time " + fmtStamp(m.getTime()) +
                                        " cannot be decoded (" + why + "); skipped");
      }
      processReady(now, false);
    }
  } catch (const std::exception& e) {
    complete = false;
    stop_reason = "reading the bag stopped at bag time " + fmtStamp(now) + " (" +
                  std::to_string((now - bag_begin).toSec()) + " s into it): " + e.what() +
                  "; the results cover the frames before that (corrupt or truncated bag?)";
    warnings.add("read_error", stop_reason);
  }
  processReady(now, true);
  n_gt_unmatched += static_cast<std::int64_t>(gts.size());
  if (stop && o.max_frames > 0) {
    warnings.add("max_frames", "stopped after --max-frames " + std::to_string(o.max_frames) + " scored frames");
  }
  if (out) {
    try {
      out->close();
      result.written_bag = o.write_bag_path;
    } catch (const std::exception& e) {
      warnings.add("write_bag", "--write-bag '" + o.write_bag_path + "': closing failed: " + e.what());
    }
  }
  bag.close();
  reindex_dir.remove();

  if (n_gt_unmatched > 0) {
    warnings.add("gt_unmatched", std::to_string(n_gt_unmatched) + " ground-truth image(s) on " + t.gt +
                                     " had no colour image with the same stamp (within " +
                                     std::to_string(o.stamp_tolerance_s) + " s)");
  }
  if (n_without_depth > 0) {
    warnings.add("without_depth", std::to_string(n_without_depth) + " frame(s) with ground truth were not scored because "
                                      "at least one model produced no depth for them (pose source still waiting for its "
                                      "first pose, or a stale pose with on_stale_pose skip); see each model's counts");
  }
  if (n_tf_rejected > 0) {
    warnings.add("tf_rejected", std::to_string(n_tf_rejected) + " transform(s) were rejected by tf2 (NaN, unnormalised "
                                                                "quaternion or empty frame ids)");
  }

  for (std::size_t i = 0; i < pipes.size(); ++i) {
    ModelScore& s = *result.scores[i];
    for (const auto& kv : outcome[i]) s.counts()[kv.first] = kv.second;
    if (!s.alignment().is_null()) {
      std::vector<double>& sc = align_scales[i];
      json median_scale;
      if (!sc.empty()) {
        std::nth_element(sc.begin(), sc.begin() + sc.size() / 2, sc.end());
        median_scale = sc[sc.size() / 2];
      }
      s.alignment()["median_scale"] = median_scale;
      s.alignment()["frames_refused"] = outcome[i].count("alignment_refused") ? outcome[i]["alignment_refused"] : 0;
    }
    s.counts()["predict_ms_mean"] = predicted[i] > 0 ? json(predict_ms[i] / predicted[i]) : json();
    if (pipes[i]->needsImu()) {
      const ImuGravityStatus st = pipes[i]->imuStatus();
      s.counts()["imu_accepted"] = st.accepted;
      s.counts()["imu_rejected"] = st.rejected_non_finite + st.rejected_implausible + st.rejected_out_of_order;
    }
    report.models.push_back(&s);
  }
  if (!damage.empty()) complete = false;  // what lay after the damage is gone
  report.complete = complete;
  report.counts = {{"images", n_images},
                   {"camera_infos", n_infos},
                   {"ground_truth_images", n_gts},
                   {"imu_messages", n_imu},
                   {"tf_messages", n_tf},
                   {"tf_static_messages", n_tf_static},
                   {"frames_processed", n_frames_processed},
                   {"frames_scored", n_scored},
                   {"frames_without_camera_info", n_no_info},
                   {"frames_without_ground_truth", n_no_gt},
                   {"ground_truth_unmatched", n_gt_unmatched},
                   {"frames_without_true_pose", n_no_true_pose},
                   {"frames_without_depth_from_every_model", n_without_depth},
                   {"bad_images", n_bad_image},
                   {"bad_camera_infos", n_bad_info},
                   {"bad_ground_truth", n_bad_gt},
                   {"undecodable_messages", n_undecodable},
                   {"pipeline_errors", n_predict_error}};
  report.warnings = warnings.lines();
  report.wall_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  source["frames_per_s"] = report.wall_s > 0 ? n_frames_processed / report.wall_s : 0.0;
  if (!stop_reason.empty()) source["stopped"] = stop_reason;
  result.frames_scored = n_scored;
  result.frames_processed = n_frames_processed;
  return result;
}

}  // namespace pose_aware_depth
