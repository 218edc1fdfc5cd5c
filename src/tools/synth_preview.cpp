#include "synth_preview.h"

#include <cmath>
#include <cstdio>

#include <opencv2/imgproc.hpp>

#include "pose_aware_depth/core/geometry/cpp_encoder.h"

namespace pose_aware_depth {
namespace cli {

namespace {

/// Colourises a float image over [lo, hi] with the turbo map; NaN -> black.
cv::Mat colourise(const cv::Mat& f, double lo, double hi) {
  cv::Mat u8(f.size(), CV_8UC1);
  cv::Mat invalid(f.size(), CV_8UC1, cv::Scalar(0));
  for (int r = 0; r < f.rows; ++r) {
    for (int c = 0; c < f.cols; ++c) {
      const float v = f.at<float>(r, c);
      if (!std::isfinite(v)) {
        invalid.at<std::uint8_t>(r, c) = 255;
        u8.at<std::uint8_t>(r, c) = 0;
        continue;
      }
      const double t = std::min(1.0, std::max(0.0, (v - lo) / (hi - lo)));
      u8.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(std::lround(255.0 * t));
    }
  }
  cv::Mat out;
  cv::applyColorMap(u8, out, cv::COLORMAP_TURBO);
  out.setTo(cv::Scalar(0, 0, 0), invalid);
  return out;
}

void label(cv::Mat& img, const std::string& text) {
  const double scale = std::max(0.35, img.cols / 640.0);
  const cv::Point at(4, 6 + static_cast<int>(24 * scale));
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
}

}  // namespace

cv::Mat makeContactSheet(const std::vector<DatasetFrame>& frames, double ceiling_m) {
  std::vector<cv::Mat> rows;
  for (const DatasetFrame& f : frames) {
    cv::Mat bgr;
    cv::cvtColor(f.rgb, bgr, cv::COLOR_RGB2BGR);
    cv::Mat depth = colourise(f.depth, 0.0, 10.0);
    CppEncoderOptions opt;
    opt.ceiling_m = ceiling_m;
    const CppEncoder encoder(f.record.intrinsics, opt);
    cv::Mat cpp = colourise(encoder.encode(f.record.pose).planes[0], 0.0, M_PI / 2);
    char buf[160];
    std::snprintf(buf, sizeof(buf), "id %lld scene %d", static_cast<long long>(f.record.id), f.record.scene_id);
    label(bgr, buf);
    label(depth, "depth 0-10 m");
    std::snprintf(buf, sizeof(buf), "CPP p%.0f r%.0f h%.2f", f.record.pose.pitch * 180.0 / M_PI,
                  f.record.pose.roll * 180.0 / M_PI, f.record.pose.height);
    label(cpp, buf);
    cv::Mat row;
    cv::hconcat(std::vector<cv::Mat>{bgr, depth, cpp}, row);
    if (!rows.empty() && row.cols != rows.front().cols) cv::resize(row, row, cv::Size(rows.front().cols, row.rows * rows.front().cols / row.cols));
    rows.push_back(row);
  }
  cv::Mat sheet;
  if (!rows.empty()) cv::vconcat(rows, sheet);
  return sheet;
}

}  // namespace cli
}  // namespace pose_aware_depth
