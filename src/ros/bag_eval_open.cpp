// bag-eval's input and output bags: opening the input (a damaged bag is reindexed into a temporary
// copy with `rosbag reindex`), checking that it holds the topics the run needs, and opening the
// --write-bag output.
#include <atomic>
#include <cstdlib>
#include <cstring>
#include <fstream>

#include <unistd.h>

#include <rosbag/exceptions.h>
#include <rosbag/view.h>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/base/printable.h"

#include "bag_eval_run.h"

namespace pose_aware_depth {
namespace bag_eval_internal {

namespace {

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

// ---- opening the bag ---------------------------------------------------------------------------------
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
std::string openBag(const BagEvalOptions& o, rosbag::Bag* bag, Warnings* warnings, json* source,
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

void BagEvalRun::openInput() {
  // ---- the bag and its topics ----
  source["bag"] = o.bag_path;
  const std::string read_path = openBag(o, &bag, &warnings, &source, &reindex_dir, &damage);
  // Errors about the bag's content say first that the bag was damaged: a reindexed copy of a cut
  // bag may hold nothing, and "the bag is empty" alone would hide why.
  const std::string bag_name = "bag '" + o.bag_path + "'" + (damage.empty() ? std::string() : " (" + damage + ")");
  t = BagEvalTopics{slashed(o.topics.image), slashed(o.topics.info), slashed(o.topics.gt),
                    slashed(o.topics.imu), slashed(o.topics.tf), slashed(o.topics.tf_static)};
  {
    rosbag::View all(bag);
    for (const rosbag::ConnectionInfo* c : all.getConnections()) topics[slashed(c->topic)].datatype = c->datatype;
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
  image_compressed = requireImage(t.image, "--image-topic", "the rectified colour images");
  require(t.info, "sensor_msgs/CameraInfo", "--info-topic", "the colour camera's intrinsics");
  gt_compressed = requireImage(t.gt, "--gt-topic", "the ground-truth depth");
  if (need_imu) require(t.imu, "sensor_msgs/Imu", "--imu-topic", "pose source imu");
  have_tf = topics.count(t.tf) && topics[t.tf].messages > 0;
  have_static = topics.count(t.tf_static) && topics[t.tf_static].messages > 0;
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
}

void BagEvalRun::openOutput() {
  // ---- output bag ----
  if (!o.write_bag_path.empty()) {
    out.reset(new rosbag::Bag());
    try {
      out->open(o.write_bag_path, rosbag::bagmode::Write);
    } catch (const rosbag::BagException& e) {
      throw InputError("--write-bag '" + o.write_bag_path + "' cannot be written: " + e.what() + " (does the folder exist?)");
    }
    out->setCompression(rosbag::compression::LZ4);
  }
}

}  // namespace bag_eval_internal
}  // namespace pose_aware_depth
