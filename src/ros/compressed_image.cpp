#include "pose_aware_depth/ros/compressed_image.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <sstream>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {
namespace ros_conv {

namespace {

/// The compressedDepth plugin's ConfigHeader: int32 format (0 = inverse depth), two floats.
constexpr std::size_t kDepthHeaderBytes = 12;

bool contains(const std::string& s, const char* part) { return s.find(part) != std::string::npos; }

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

/// The part of a "<enc>; <codec> compressed <enc>" format before the ';' (empty when there is none).
std::string declaredEncoding(const std::string& format) {
  const std::size_t semi = format.find(';');
  if (semi == std::string::npos) return "";
  std::string e = format.substr(0, semi);
  while (!e.empty() && e.back() == ' ') e.pop_back();
  while (!e.empty() && e.front() == ' ') e.erase(e.begin());
  return e;
}

const char* const kColourFix =
    "record the colour camera's image_transport 'compressed' topic (format jpeg or png), or the raw "
    "sensor_msgs/Image topic";
const char* const kDepthFix =
    "record the depth camera's 'compressedDepth' topic with format png (the default), or the raw "
    "16UC1 / 32FC1 sensor_msgs/Image topic";

}  // namespace

bool isCompressedDepthFormat(const std::string& format) { return contains(lower(format), "compresseddepth"); }

InputProblem rgbFromCompressed(const sensor_msgs::CompressedImage& msg, cv::Mat* rgb) {
  InputProblem p;
  const std::string f = lower(msg.format);
  if (isCompressedDepthFormat(f)) {
    p.what = "format '" + msg.format + "' is compressed depth, not colour";
    p.fix = "point the colour topic at the colour camera (e.g. .../image_raw/compressed) and the depth topic "
            "at the compressedDepth one";
    return p;
  }
  if (!contains(f, "jpeg") && !contains(f, "jpg") && !contains(f, "png")) {
    p.what = "unsupported compressed format '" + msg.format + "' (supported: jpeg, png)";
    p.fix = kColourFix;
    return p;
  }
  if (msg.data.empty()) {
    p.what = "compressed image with no data (format '" + msg.format + "')";
    p.fix = "check the camera driver";
    return p;
  }
  cv::Mat decoded;
  try {
    decoded = cv::imdecode(cv::Mat(1, static_cast<int>(msg.data.size()), CV_8UC1,
                                   const_cast<std::uint8_t*>(msg.data.data())),
                           cv::IMREAD_COLOR);
  } catch (const cv::Exception&) {
    decoded.release();
  }
  if (decoded.empty()) {
    p.what = "compressed image (format '" + msg.format + "', " + std::to_string(msg.data.size()) +
             " bytes) cannot be decoded";
    p.fix = "the data is not a complete JPEG / PNG: " + std::string(kColourFix);
    return p;
  }
  // image_transport's plugin compresses colour as BGR (OpenCV's order), and IMREAD_COLOR returns BGR.
  cv::cvtColor(decoded, *rgb, cv::COLOR_BGR2RGB);
  return p;
}

InputProblem depthFromCompressed(const sensor_msgs::CompressedImage& msg, cv::Mat* depth_m) {
  InputProblem p;
  const std::string f = lower(msg.format);
  const bool cdepth = isCompressedDepthFormat(f);
  const std::string enc = declaredEncoding(msg.format);
  if (cdepth && contains(f, "rvl")) {
    p.what = "compressedDepth format '" + msg.format + "' uses the RVL codec, which is not supported";
    p.fix = "set the publisher's compressedDepth format to png (rosrun dynamic_reconfigure dynparam set "
            "<camera>/depth/image_raw/compressedDepth format png) and record again";
    return p;
  }
  if (!cdepth && !contains(f, "png")) {
    p.what = "format '" + msg.format + "' is not depth (expected '16UC1; compressedDepth png', "
             "'32FC1; compressedDepth png' or a 16-bit png)";
    p.fix = kDepthFix;
    return p;
  }
  const bool inverse = cdepth && (enc == "32FC1" || enc == "32fc1");
  if (cdepth && !inverse && enc != "16UC1" && enc != "16uc1" && enc != "mono16") {
    p.what = "compressedDepth format '" + msg.format + "' declares encoding '" + enc +
             "' (supported: 16UC1 millimetres, 32FC1 metres)";
    p.fix = kDepthFix;
    return p;
  }
  const std::size_t skip = cdepth ? kDepthHeaderBytes : 0;
  if (msg.data.size() <= skip) {
    std::ostringstream s;
    s << "compressed depth (format '" << msg.format << "') has " << msg.data.size() << " bytes, "
      << (cdepth ? "no more than its 12-byte header" : "no data");
    p.what = s.str();
    p.fix = "check the depth driver (the message is truncated)";
    return p;
  }
  std::int32_t header_format = 0;
  float quant_a = 0.0f, quant_b = 0.0f;
  if (cdepth) {
    std::memcpy(&header_format, msg.data.data(), 4);
    std::memcpy(&quant_a, msg.data.data() + 4, 4);
    std::memcpy(&quant_b, msg.data.data() + 8, 4);
  }
  if (inverse && (!std::isfinite(quant_a) || !std::isfinite(quant_b) || quant_a == 0.0f)) {
    std::ostringstream s;
    s << "compressedDepth 32FC1 header has unusable quantisation (depthQuantA " << quant_a << ", depthQuantB "
      << quant_b << ")";
    p.what = s.str();
    p.fix = "check the publisher's depth_quantization and depth_max parameters (both must be > 0)";
    return p;
  }
  cv::Mat png;
  try {
    png = cv::imdecode(cv::Mat(1, static_cast<int>(msg.data.size() - skip), CV_8UC1,
                               const_cast<std::uint8_t*>(msg.data.data() + skip)),
                       cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    png.release();
  }
  if (png.empty()) {
    p.what = "compressed depth (format '" + msg.format + "', " + std::to_string(msg.data.size()) +
             " bytes) cannot be decoded as PNG";
    p.fix = kDepthFix;
    return p;
  }
  if (png.type() != CV_16UC1) {
    p.what = "compressed depth (format '" + msg.format + "') decodes to a " + std::to_string(png.channels()) +
             "-channel " + (png.depth() == CV_8U ? "8" : "16") + "-bit image, expected 16-bit one-channel";
    p.fix = kDepthFix;
    return p;
  }
  if (!inverse) {
    *depth_m = depthFromMillimetres(png);
    return p;
  }
  depth_m->create(png.rows, png.cols, CV_32FC1);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < png.rows; ++v) {
    const std::uint16_t* in = png.ptr<std::uint16_t>(v);
    float* out = depth_m->ptr<float>(v);
    for (int u = 0; u < png.cols; ++u) {
      const float d = in[u] == 0 ? nan : quant_a / (static_cast<float>(in[u]) - quant_b);
      out[u] = std::isfinite(d) && d > 0.0f ? d : nan;
    }
  }
  return p;
}

sensor_msgs::CompressedImagePtr compressRgb(const cv::Mat& rgb, const std_msgs::Header& header, ColourCodec codec,
                                            int jpeg_quality) {
  if (rgb.empty() || rgb.depth() != CV_8U || (rgb.channels() != 3 && rgb.channels() != 1)) {
    throw InputError("compressRgb: expected a non-empty CV_8UC3 (R, G, B) or CV_8UC1 image");
  }
  if (jpeg_quality < 1 || jpeg_quality > 100) throw InputError("compressRgb: jpeg quality must be 1..100");
  const bool mono = rgb.channels() == 1;
  cv::Mat bgr;
  if (mono) {
    bgr = rgb;
  } else {
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  }
  sensor_msgs::CompressedImagePtr m(new sensor_msgs::CompressedImage());
  m->header = header;
  const bool jpeg = codec == ColourCodec::kJpeg;
  std::vector<int> params;
  if (jpeg) params = {cv::IMWRITE_JPEG_QUALITY, jpeg_quality};
  if (!cv::imencode(jpeg ? ".jpg" : ".png", bgr, m->data, params)) {
    throw InputError("compressRgb: OpenCV could not encode the image");
  }
  const std::string e = mono ? "mono8" : "rgb8";
  m->format = e + "; " + (jpeg ? "jpeg" : "png") + " compressed " + (mono ? "mono8" : "bgr8");
  return m;
}

sensor_msgs::CompressedImagePtr compressDepth(const cv::Mat& depth_m, const std_msgs::Header& header,
                                              CompressedDepthEncoding encoding, double depth_max_m,
                                              double quantization) {
  if (depth_m.empty() || depth_m.type() != CV_32FC1) {
    throw InputError("compressDepth: expected a non-empty CV_32FC1 depth image in metres");
  }
  if (!(depth_max_m > 0.0) || !(quantization > 0.0) || !std::isfinite(depth_max_m) || !std::isfinite(quantization)) {
    throw InputError("compressDepth: depth_max and quantization must be finite and > 0");
  }
  const bool inverse = encoding == CompressedDepthEncoding::k32FC1;
  std::int32_t header_format = 0;  // the plugin's INV_DEPTH
  float quant_a = 0.0f, quant_b = 0.0f;
  cv::Mat levels;
  if (!inverse) {
    levels = depthToMillimetres(depth_m);
  } else {
    quant_a = static_cast<float>(quantization * (quantization + 1.0));
    quant_b = static_cast<float>(1.0 - quant_a / depth_max_m);
    levels.create(depth_m.rows, depth_m.cols, CV_16UC1);
    for (int v = 0; v < depth_m.rows; ++v) {
      const float* in = depth_m.ptr<float>(v);
      std::uint16_t* out = levels.ptr<std::uint16_t>(v);
      for (int u = 0; u < depth_m.cols; ++u) {
        const float d = in[u];
        if (!(d > 0.0f) || !(d < depth_max_m)) {  // NaN, <= 0 and beyond depth_max: invalid
          out[u] = 0;
          continue;
        }
        const double level = std::round(quant_a / d + quant_b);
        out[u] = static_cast<std::uint16_t>(std::min(65535.0, std::max(1.0, level)));
      }
    }
  }
  std::vector<std::uint8_t> png;
  if (!cv::imencode(".png", levels, png)) throw InputError("compressDepth: OpenCV could not encode the PNG");
  sensor_msgs::CompressedImagePtr m(new sensor_msgs::CompressedImage());
  m->header = header;
  m->format = inverse ? "32FC1; compressedDepth png" : "16UC1; compressedDepth png";
  m->data.resize(kDepthHeaderBytes + png.size());
  std::memcpy(m->data.data(), &header_format, 4);
  std::memcpy(m->data.data() + 4, &quant_a, 4);
  std::memcpy(m->data.data() + 8, &quant_b, 4);
  std::memcpy(m->data.data() + kDepthHeaderBytes, png.data(), png.size());
  return m;
}

void throwIfProblem(const InputProblem& p, const std::string& topic) {
  if (p.ok()) return;
  throw InputError(topic + ": " + p.what + ". Fix: " + p.fix);
}

}  // namespace ros_conv
}  // namespace pose_aware_depth
