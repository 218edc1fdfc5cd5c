#pragma once
// sensor_msgs/CompressedImage <-> OpenCV, for colour (image_transport's "compressed": JPEG or PNG) and
// depth (image_transport's "compressedDepth": a 12-byte header followed by a PNG). Debian ships
// neither image_transport plugin, so the nodelet and the offline tools decode with OpenCV here.
//
// Supported format strings (the `format` field, as the plugins write it and older drivers do):
//   colour: "jpeg", "png", "<enc>; jpeg compressed <enc>", "<enc>; png compressed <enc>"
//           (e.g. "rgb8; jpeg compressed bgr8"). The plugins encode colour as BGR; mono images
//           decode to three equal channels. 16-bit colour PNGs are reduced to 8 bits.
//   depth:  "16UC1; compressedDepth png" or "16UC1; compressedDepth" (millimetres, 0 invalid),
//           "32FC1; compressedDepth png" or "32FC1; compressedDepth" (quantised inverse depth, below),
//           and a plain 16-bit PNG ("16UC1; png compressed ...", or "png" holding 16 bits: millimetres).
//   Not supported (a clear problem is returned): the RVL codec ("compressedDepth rvl"), JPEG depth.
//
// compressedDepth payload: ConfigHeader {int32 format; float depthQuantA; float depthQuantB} (12 bytes,
// the sender's byte order: little-endian on every platform ROS runs on), then a 16-bit one-channel PNG.
//   16UC1: the PNG holds depth in millimetres, 0 = invalid (REP 118); the header's floats are unused.
//   32FC1: the PNG holds v = depthQuantA / depth_m + depthQuantB (the plugin truncates, we round);
//          v = 0 = invalid. Decoding: depth_m = depthQuantA / (v - depthQuantB). The plugin derives
//          depthQuantA = z0 (z0 + 1) and depthQuantB = 1 - depthQuantA / depth_max from its parameters
//          depth_quantization z0 (default 100) and depth_max (default 10 m; depth at or beyond it is
//          sent as invalid). The step between levels is depth^2 / depthQuantA (0.1 mm at 1 m, 2.5 mm at
//          5 m with the defaults); depth below depthQuantA / (65535 - depthQuantB) (0.15 m) saturates.
//
// Decoders return an InputProblem (conversions.h) instead of throwing, so a bad message costs one
// frame in the nodelet; offline tools turn it into an InputError naming the topic (throwIfProblem).
#include <string>

#include <opencv2/core.hpp>
#include <sensor_msgs/CompressedImage.h>
#include <std_msgs/Header.h>

#include "pose_aware_depth/ros/conversions.h"

namespace pose_aware_depth {
namespace ros_conv {

/// True if the format string names compressedDepth (a depth topic, not colour).
bool isCompressedDepthFormat(const std::string& format);

/// Colour CompressedImage -> CV_8UC3 in R, G, B order (a new buffer). Problems: a compressedDepth or
/// unknown format, empty data, data OpenCV cannot decode.
InputProblem rgbFromCompressed(const sensor_msgs::CompressedImage& msg, cv::Mat* rgb);

/// Depth CompressedImage (compressedDepth 16UC1 / 32FC1, or a plain 16-bit PNG in millimetres) ->
/// CV_32FC1 metres, NaN invalid (a new buffer). Problems: a colour or unsupported format (RVL, JPEG),
/// a payload shorter than the header, a PNG that is not 16-bit one-channel, a 32FC1 header with
/// non-finite or zero depthQuantA.
InputProblem depthFromCompressed(const sensor_msgs::CompressedImage& msg, cv::Mat* depth_m);

enum class ColourCodec { kJpeg, kPng };

/// CV_8UC3 R, G, B (or CV_8UC1 mono) -> CompressedImage as image_transport's compressed plugin writes
/// it: format "rgb8; jpeg compressed bgr8" (or png; "mono8; jpeg compressed mono8" for mono).
/// jpeg_quality 1..100 (the plugin's default is 80). Throws InputError for another Mat type.
sensor_msgs::CompressedImagePtr compressRgb(const cv::Mat& rgb, const std_msgs::Header& header,
                                            ColourCodec codec = ColourCodec::kJpeg, int jpeg_quality = 95);

enum class CompressedDepthEncoding { k16UC1, k32FC1 };

/// CV_32FC1 metres (NaN / <= 0 invalid) -> compressedDepth as the plugin writes it.
///   k16UC1: millimetres rounded to the nearest, invalid and depth >= 65.535 m -> 0;
///           format "16UC1; compressedDepth png".
///   k32FC1: quantised inverse depth with depthQuantA = q (q + 1), depthQuantB = 1 - depthQuantA /
///           depth_max_m (q = quantization, the plugin's depth_quantization); depth >= depth_max_m ->
///           invalid; levels above 65535 saturate; format "32FC1; compressedDepth png".
/// Throws InputError for another Mat type or non-positive quantization / depth_max_m.
sensor_msgs::CompressedImagePtr compressDepth(const cv::Mat& depth_m, const std_msgs::Header& header,
                                              CompressedDepthEncoding encoding = CompressedDepthEncoding::k16UC1,
                                              double depth_max_m = 10.0, double quantization = 100.0);

/// Throws InputError("<topic>: <what>. Fix: <fix>") when `p` is not ok (offline tools).
void throwIfProblem(const InputProblem& p, const std::string& topic);

}  // namespace ros_conv
}  // namespace pose_aware_depth
