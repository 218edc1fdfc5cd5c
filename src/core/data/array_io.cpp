#include "pose_aware_depth/core/data/array_io.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/base/input_limits.h"
#include "pose_aware_depth/core/base/printable.h"
#include "pose_aware_depth/core/base/staged_file.h"

namespace pose_aware_depth {

namespace {

std::string lowerExtension(const std::string& path) {
  const std::size_t slash = path.find_last_of("/\\");
  const std::size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string e = path.substr(dot);
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e;
}

bool littleEndianHost() {
  const std::uint16_t one = 1;
  unsigned char b;
  std::memcpy(&b, &one, 1);
  return b == 1;
}

// OpenCV chooses its decoder by a file's first bytes, not by its name: without this check a ".tif"
// holding a PFM float map would be accepted as depth, and any other format's decoder (JPEG 2000,
// PNG, ...) would parse bytes that this reader was only ever meant to hand to libtiff.
bool hasTiffSignature(std::istream& in) {
  unsigned char b[4];
  if (!in.read(reinterpret_cast<char*>(b), 4)) return false;
  const bool little = b[0] == 'I' && b[1] == 'I' && b[3] == 0 && (b[2] == 42 || b[2] == 43);
  const bool big = b[0] == 'M' && b[1] == 'M' && b[2] == 0 && (b[3] == 42 || b[3] == 43);
  return little || big;  // 42: classic TIFF, 43: BigTIFF
}

void checkPlanes(const std::string& path, const std::vector<cv::Mat>& planes) {
  if (planes.empty()) throw InputError("cannot write '" + path + "': no planes given");
  for (std::size_t i = 0; i < planes.size(); ++i) {
    const cv::Mat& p = planes[i];
    if (p.empty() || p.type() != CV_32FC1 || p.dims != 2) {
      std::ostringstream s;
      s << "cannot write '" << path << "': plane " << i << " must be a non-empty 2-D CV_32FC1 image";
      throw InputError(s.str());
    }
    if (p.size() != planes[0].size()) {
      std::ostringstream s;
      s << "cannot write '" << path << "': plane " << i << " is " << p.cols << "x" << p.rows
        << " but plane 0 is " << planes[0].cols << "x" << planes[0].rows << " (all planes need one size)";
      throw InputError(s.str());
    }
  }
}

void writeFloatsLittleEndian(std::ostream& out, const float* data, std::size_t n) {
  if (littleEndianHost()) {
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(n * sizeof(float)));
    return;
  }
  for (std::size_t i = 0; i < n; ++i) {
    unsigned char b[4];
    std::memcpy(b, data + i, 4);
    std::swap(b[0], b[3]);
    std::swap(b[1], b[2]);
    out.write(reinterpret_cast<const char*>(b), 4);
  }
}

// The value of `key` in a NPY header dict, e.g. "'<f4'", "False", "(240, 320)". Empty if absent.
std::string npyField(const std::string& header, const std::string& key) {
  const std::string quoted = "'" + key + "'";
  std::size_t k = header.find(quoted);
  if (k == std::string::npos) return "";
  k = header.find(':', k + quoted.size());
  if (k == std::string::npos) return "";
  ++k;
  while (k < header.size() && header[k] == ' ') ++k;
  if (k >= header.size()) return "";
  std::size_t end;
  if (header[k] == '(') {
    end = header.find(')', k);
    if (end == std::string::npos) return "";
    ++end;
  } else {
    end = header.find_first_of(",}", k);
    if (end == std::string::npos) return "";
  }
  std::string v = header.substr(k, end - k);
  while (!v.empty() && v.back() == ' ') v.pop_back();
  return v;
}

std::vector<long long> parseShape(const std::string& tuple) {
  std::vector<long long> dims;
  std::string inner = tuple.substr(1, tuple.size() - 2);
  std::stringstream ss(inner);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const std::size_t b = item.find_first_not_of(' ');
    if (b == std::string::npos) continue;  // trailing comma of a 1-tuple
    const std::string t = item.substr(b, item.find_last_not_of(' ') - b + 1);
    char* end = nullptr;
    const long long d = std::strtoll(t.c_str(), &end, 10);
    if (t.empty() || *end != '\0' || d < 0) return {};
    dims.push_back(d);
  }
  return dims;
}

}  // namespace

ArrayFileFormat arrayFileFormat(const std::string& path) {
  const std::string e = lowerExtension(path);
  if (e == ".npy") return ArrayFileFormat::kNpy;
  if (e == ".tif" || e == ".tiff") return ArrayFileFormat::kTiff;
  throw InputError("'" + path + "': unknown array file extension '" + e +
                   "' (use .npy for NumPy or .tif / .tiff for 32-bit float TIFF)");
}

OutputRequest arrayFileOutput(const std::string& flag, const std::string& path) {
  OutputRequest r;
  r.flag = flag;
  r.path = path;
  const std::string e = lowerExtension(withoutTrailingSlash(path));
  if (e == ".npy") {
    r.kind = "a NumPy .npy file";
    r.ours = fileWithSignature("\x93NUMPY", r.kind);
  } else if (e == ".tif" || e == ".tiff") {
    r.kind = "a TIFF file";
    const OutputRecogniser little = fileWithSignature(std::string("II*\0", 4), r.kind);
    const OutputRecogniser big = fileWithSignature(std::string("MM\0*", 4), r.kind);
    r.ours = [little, big](const std::string& p) { return big(p).empty() ? std::string() : little(p); };
  } else {
    r.kind = "a PNG image";
    r.ours = fileWithSignature("\x89PNG\r\n\x1a\n", r.kind);
  }
  return r;
}

void writeFloatPlanes(const std::string& path, const std::vector<cv::Mat>& planes) {
  if (arrayFileFormat(path) == ArrayFileFormat::kNpy) {
    writeNpy(path, planes);
  } else {
    writeFloatTiff(path, planes);
  }
}

std::vector<cv::Mat> readFloatPlanes(const std::string& path) {
  return arrayFileFormat(path) == ArrayFileFormat::kNpy ? readNpy(path) : readFloatTiff(path);
}

void writeNpy(const std::string& path, const std::vector<cv::Mat>& planes) {
  checkPlanes(path, planes);
  const int rows = planes[0].rows, cols = planes[0].cols;
  std::ostringstream dict;
  dict << "{'descr': '<f4', 'fortran_order': False, 'shape': (";
  if (planes.size() > 1) dict << planes.size() << ", ";
  dict << rows << ", " << cols << "), }";
  std::string header = dict.str();
  // Magic (6) + version (2) + length (2) + header, padded with spaces and ended by '\n' so that the data
  // starts on a 64-byte boundary (the NPY format's recommendation).
  const std::size_t unpadded = 10 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header.push_back('\n');
  if (header.size() > 65535) throw InputError("cannot write '" + path + "': NPY header too long");

  StagedFile staged(path);  // complete or absent: written under a temporary name, then renamed
  std::ofstream out(staged.path(), std::ios::binary | std::ios::trunc);
  if (!out) {
    throw InputError("cannot write '" + path + "': cannot create the file (does the folder exist, is it writable?)");
  }
  const unsigned char preamble[10] = {0x93, 'N', 'U', 'M', 'P', 'Y', 1, 0,
                                      static_cast<unsigned char>(header.size() & 0xff),
                                      static_cast<unsigned char>(header.size() >> 8)};
  out.write(reinterpret_cast<const char*>(preamble), sizeof preamble);
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  for (const cv::Mat& p : planes) {
    for (int r = 0; r < rows; ++r) writeFloatsLittleEndian(out, p.ptr<float>(r), static_cast<std::size_t>(cols));
  }
  out.close();
  if (!out) throw InputError("cannot write '" + path + "': writing failed (disk full?)");
  staged.commit();
}

std::vector<cv::Mat> readNpy(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read '" + path + "': no such file or not readable");
  unsigned char pre[8];
  if (!in.read(reinterpret_cast<char*>(pre), 8) || std::memcmp(pre, "\x93NUMPY", 6) != 0) {
    throw InputError("cannot read '" + path + "': not a NumPy .npy file (bad magic)");
  }
  std::size_t header_len = 0;
  if (pre[6] == 1) {
    unsigned char l[2];
    if (!in.read(reinterpret_cast<char*>(l), 2)) throw InputError("cannot read '" + path + "': truncated header");
    header_len = l[0] | (static_cast<std::size_t>(l[1]) << 8);
  } else if (pre[6] == 2 || pre[6] == 3) {
    unsigned char l[4];
    if (!in.read(reinterpret_cast<char*>(l), 4)) throw InputError("cannot read '" + path + "': truncated header");
    header_len = l[0] | (static_cast<std::size_t>(l[1]) << 8) | (static_cast<std::size_t>(l[2]) << 16) |
                 (static_cast<std::size_t>(l[3]) << 24);
  } else {
    throw InputError("cannot read '" + path + "': unsupported NPY format version " + std::to_string(pre[6]));
  }
  if (header_len > (1u << 20)) throw InputError("cannot read '" + path + "': implausible NPY header length");
  std::string header(header_len, '\0');
  if (!in.read(&header[0], static_cast<std::streamsize>(header_len))) {
    throw InputError("cannot read '" + path + "': truncated header");
  }
  const std::string descr = npyField(header, "descr");
  if (descr != "'<f4'") {
    throw InputError("cannot read '" + path + "': dtype " + (descr.empty() ? "?" : printable(descr)) +
                     " is not supported (only little-endian float32, '<f4')");
  }
  if (npyField(header, "fortran_order") != "False") {
    throw InputError("cannot read '" + path + "': only C-order arrays are supported (fortran_order False)");
  }
  const std::string shape_text = npyField(header, "shape");
  const std::vector<long long> shape = shape_text.empty() ? std::vector<long long>() : parseShape(shape_text);
  if (shape.size() != 2 && shape.size() != 3) {
    throw InputError("cannot read '" + path + "': shape " + (shape_text.empty() ? "?" : printable(shape_text)) +
                     " is not (H, W) or (C, H, W)");
  }
  const long long c = shape.size() == 3 ? shape[0] : 1;
  const long long h = shape[shape.size() - 2], w = shape[shape.size() - 1];
  // Bounded before any product is formed (no overflow) and before anything is allocated: each plane
  // within the image limits (input_limits.h), at most kMaxNpyPlanes planes, at most 2^28 floats.
  constexpr long long kMaxNpyPlanes = 1024;
  const std::string plane_problem = imageSizeProblem(w, h);
  if (c <= 0 || c > kMaxNpyPlanes || !plane_problem.empty() || c * h * w > (1LL << 28)) {
    throw InputError("cannot read '" + path + "': unsupported shape " + printable(shape_text) +
                     (plane_problem.empty() ? std::string(" (at most ") + std::to_string(kMaxNpyPlanes) +
                                                  " planes and 268435456 values)"
                                            : " (each plane: " + plane_problem + ")"));
  }
  const std::streamsize bytes = static_cast<std::streamsize>(c * h * w * 4);
  // The file must hold the data before a buffer of its declared size is made: a 100-byte file must
  // not allocate a gigabyte.
  const std::streampos data_start = in.tellg();
  in.seekg(0, std::ios::end);
  const std::streamoff available = in.tellg() - data_start;
  in.seekg(data_start);
  if (data_start < 0 || available < bytes) {
    throw InputError("cannot read '" + path + "': file is shorter than its shape " + printable(shape_text) + " needs (" +
                     std::to_string(bytes) + " bytes of data, " + std::to_string(std::max<std::streamoff>(available, 0)) +
                     " present)");
  }
  cv::Mat block(static_cast<int>(c * h), static_cast<int>(w), CV_32FC1);
  if (!in.read(reinterpret_cast<char*>(block.data), bytes)) {
    throw InputError("cannot read '" + path + "': file is shorter than its shape " + shape_text + " needs");
  }
  if (!littleEndianHost()) {
    unsigned char* b = block.data;
    for (std::streamsize i = 0; i < bytes; i += 4) {
      std::swap(b[i], b[i + 3]);
      std::swap(b[i + 1], b[i + 2]);
    }
  }
  std::vector<cv::Mat> planes;
  for (long long i = 0; i < c; ++i) planes.push_back(block.rowRange(static_cast<int>(i * h), static_cast<int>((i + 1) * h)));
  return planes;
}

void writeFloatTiff(const std::string& path, const std::vector<cv::Mat>& planes) {
  checkPlanes(path, planes);
  bool ok = false;
  std::string why;
  StagedFile staged(path);  // complete or absent (a multi-page TIFF is written page by page)
  try {
    ok = planes.size() == 1 ? cv::imwrite(staged.path(), planes[0]) : cv::imwritemulti(staged.path(), planes);
  } catch (const cv::Exception& e) {
    why = std::string(": ") + e.what();
  }
  if (!ok) {
    throw InputError("cannot write '" + path + "' as TIFF (does the folder exist, is it writable?)" + why);
  }
  staged.commit();
}

std::vector<cv::Mat> readFloatTiff(const std::string& path) {
  std::vector<cv::Mat> pages;
  bool ok = false;
  std::ifstream probe(path, std::ios::binary);
  if (probe && !hasTiffSignature(probe)) {  // a missing or unreadable file is reported below
    throw InputError("cannot read '" + path + "': not a TIFF file (it does not start with a TIFF signature, "
                     "II*. or MM.*); depth and pose maps are read from 32-bit float TIFF or NPY files");
  }
  try {
    ok = cv::imreadmulti(path, pages, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok || pages.empty()) throw InputError("cannot read '" + path + "': missing or not a readable TIFF");
  for (std::size_t i = 0; i < pages.size(); ++i) {
    if (pages[i].type() != CV_32FC1 || pages[i].size() != pages[0].size()) {
      std::ostringstream s;
      s << "cannot read '" << path << "': page " << i << " is not a one-channel 32-bit float image of the "
        << "first page's size (type " << pages[i].type() << ")";
      throw InputError(s.str());
    }
  }
  return pages;
}

void writeColourPng(const std::string& path, const std::vector<cv::Mat>& planes, double lo, double hi) {
  if (lowerExtension(path) != ".png") {
    throw InputError("'" + path + "': a colour visualisation is written as PNG: the path must end in .png");
  }
  checkPlanes(path, planes);
  if (!(std::isfinite(lo) && std::isfinite(hi) && lo < hi)) {
    std::ostringstream s;
    s << "cannot write '" << path << "': colour range [" << lo << ", " << hi << "] must be finite with lo < hi";
    throw InputError(s.str());
  }
  const int rows = planes[0].rows, cols = planes[0].cols;
  cv::Mat index(rows, cols * static_cast<int>(planes.size()), CV_8UC1);
  cv::Mat invalid(index.size(), CV_8UC1, cv::Scalar(0));
  const double scale = 255.0 / (hi - lo);
  for (std::size_t p = 0; p < planes.size(); ++p) {
    for (int r = 0; r < rows; ++r) {
      const float* src = planes[p].ptr<float>(r);
      unsigned char* dst = index.ptr<unsigned char>(r) + p * cols;
      unsigned char* bad = invalid.ptr<unsigned char>(r) + p * cols;
      for (int c = 0; c < cols; ++c) {
        const double v = src[c];
        if (!std::isfinite(v)) {
          dst[c] = 0;
          bad[c] = 255;
          continue;
        }
        const double t = std::min(255.0, std::max(0.0, (v - lo) * scale));
        dst[c] = static_cast<unsigned char>(std::lround(t));
      }
    }
  }
  cv::Mat colour;
  cv::applyColorMap(index, colour, cv::COLORMAP_VIRIDIS);
  colour.setTo(cv::Scalar(0, 0, 0), invalid);
  bool ok = false;
  std::string why;
  StagedFile staged(path);  // complete or absent
  try {
    ok = cv::imwrite(staged.path(), colour);
  } catch (const cv::Exception& e) {
    why = std::string(": ") + e.what();
  }
  if (!ok) throw InputError("cannot write '" + path + "' (does the folder exist, is it writable?)" + why);
  staged.commit();
}

}  // namespace pose_aware_depth
