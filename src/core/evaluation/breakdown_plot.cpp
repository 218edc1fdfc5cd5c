#include "pose_aware_depth/core/evaluation/breakdown_plot.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <set>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {
namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
const cv::Scalar kWhite(255, 255, 255);
const cv::Scalar kBlack(0, 0, 0);
const cv::Scalar kAxisGrey(90, 90, 90);
const cv::Scalar kGridGrey(225, 225, 225);
const cv::Scalar kBarFill(205, 205, 205);
const cv::Scalar kBarEdge(150, 150, 150);

// BGR; a colour-blind-friendly set (Okabe & Ito) with enough contrast on white.
const cv::Scalar kSeriesColours[kMaxBreakdownSeries] = {
    {178, 114, 0},   // blue
    {0, 94, 213},    // vermillion
    {115, 158, 0},   // bluish green
    {167, 121, 204}, // reddish purple
    {0, 159, 230},   // orange
    {233, 180, 86},  // sky blue
    {40, 40, 40},    // near black
    {66, 228, 240},  // yellow (last: weakest on white)
};

struct Fonts {
  double title, label, tick;
  int thickness;
  double s;  // overall scale (image height / 600)
};

int textWidth(const std::string& text, double scale, int thickness) {
  int base = 0;
  return cv::getTextSize(text, kFont, scale, thickness, &base).width;
}
int textHeight(double scale, int thickness) {
  int base = 0;
  // Cap height plus descender, so rows of text never touch.
  const cv::Size sz = cv::getTextSize("Hg", kFont, scale, thickness, &base);
  return sz.height + base;
}

// Draws text with its left end of the baseline at `org`, clipped to the image by OpenCV itself.
void putText(cv::Mat& img, const std::string& text, cv::Point org, double scale, int thickness,
             const cv::Scalar& colour = kBlack) {
  cv::putText(img, text, org, kFont, scale, colour, thickness, cv::LINE_AA);
}

// Text turned 90 degrees counter-clockwise (reads bottom to top), centred on `centre`. Rendered dark
// on white into its own image, rotated, and combined with min() so it also works over grid lines.
void putTextVertical(cv::Mat& img, const std::string& text, cv::Point centre, double scale, int thickness) {
  int base = 0;
  const cv::Size sz = cv::getTextSize(text, kFont, scale, thickness, &base);
  cv::Mat patch(sz.height + base + 2, sz.width + 2, CV_8UC3, kWhite);
  cv::putText(patch, text, cv::Point(1, sz.height + 1), kFont, scale, kBlack, thickness, cv::LINE_AA);
  cv::Mat turned;
  cv::rotate(patch, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
  cv::Rect dst(centre.x - turned.cols / 2, centre.y - turned.rows / 2, turned.cols, turned.rows);
  const cv::Rect clipped = dst & cv::Rect(0, 0, img.cols, img.rows);
  if (clipped.empty()) return;
  const cv::Rect src(clipped.x - dst.x, clipped.y - dst.y, clipped.width, clipped.height);
  cv::Mat roi = img(clipped);
  cv::min(roi, turned(src), roi);
}

// Same, with the END of the text (its right side before turning) at the top, at `top_centre`: used
// for bin labels hanging under the x axis.
void putTextVerticalHanging(cv::Mat& img, const std::string& text, cv::Point top_centre, double scale,
                            int thickness) {
  const int w = textWidth(text, scale, thickness) + 2;
  putTextVertical(img, text, cv::Point(top_centre.x, top_centre.y + w / 2), scale, thickness);
}

// 1, 2 or 5 times a power of ten, the smallest not below raw.
double niceStep(double raw) {
  if (!(raw > 0)) return 1.0;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / p;
  const double nice = f <= 1.0 ? 1.0 : f <= 2.0 ? 2.0 : f <= 5.0 ? 5.0 : 10.0;
  return nice * p;
}

struct Axis {
  double lo = 0, hi = 1, step = 0.2;
  int decimals = 1;
};

// An axis over [lo, hi] on nice round values: among the 1-2-5 steps giving 3 to 8 intervals, the one
// whose range wastes least space (ties: the coarser step).
Axis niceAxis(double lo, double hi, bool integers) {
  if (!(hi > lo)) hi = lo + (lo == 0.0 ? 1.0 : std::abs(lo) * 0.5);
  Axis best;
  bool found = false;
  // Walk up the 1-2-5 sequence from the finest step that can give 8 intervals.
  double next = niceStep((hi - lo) / 8.0);
  for (int k = 0; k < 6; ++k, next = niceStep(next * 1.5)) {
    double step = next;
    if (integers) step = std::max(1.0, std::round(step));
    Axis a;
    a.step = step;
    a.lo = std::floor(lo / step + 1e-9) * step;
    a.hi = std::ceil(hi / step - 1e-9) * step;
    if (a.hi <= a.lo) a.hi = a.lo + step;
    const double intervals = (a.hi - a.lo) / step;
    if (intervals < 3 - 1e-9 || intervals > 8 + 1e-9) continue;
    if (!found || a.hi - a.lo < best.hi - best.lo - 1e-12 * step ||
        (std::abs((a.hi - a.lo) - (best.hi - best.lo)) <= 1e-12 * step && step > best.step)) {
      best = a;
      found = true;
    }
  }
  if (!found) {  // tiny integer ranges: one unit per tick
    best.step = integers ? 1.0 : niceStep((hi - lo) / 5.0);
    best.lo = std::floor(lo / best.step + 1e-9) * best.step;
    best.hi = std::max(best.lo + best.step, std::ceil(hi / best.step - 1e-9) * best.step);
  }
  best.decimals = std::max(0, static_cast<int>(-std::floor(std::log10(best.step) + 1e-9)));
  return best;
}

std::string formatTick(double v, int decimals) {
  if (std::abs(v) < 1e-12) v = 0.0;  // no "-0.00"
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

void drawMarker(cv::Mat& img, cv::Point c, int r, int shape, const cv::Scalar& colour) {
  switch (shape % 4) {
    case 0:
      cv::circle(img, c, r, colour, cv::FILLED, cv::LINE_AA);
      break;
    case 1:
      cv::rectangle(img, cv::Point(c.x - r, c.y - r), cv::Point(c.x + r, c.y + r), colour, cv::FILLED);
      break;
    case 2: {
      const std::vector<cv::Point> tri = {{c.x, c.y - r - 1}, {c.x - r - 1, c.y + r}, {c.x + r + 1, c.y + r}};
      cv::fillConvexPoly(img, tri, colour, cv::LINE_AA);
      break;
    }
    default: {
      const std::vector<cv::Point> dia = {{c.x, c.y - r - 1}, {c.x + r + 1, c.y}, {c.x, c.y + r + 1}, {c.x - r - 1, c.y}};
      cv::fillConvexPoly(img, dia, colour, cv::LINE_AA);
      break;
    }
  }
}

struct LegendEntry {
  std::string name;
  bool bar = false;
  int series = 0;
};

std::string stripUnit(const std::string& label) {
  const std::size_t close = label.find(')');
  return close == std::string::npos ? label : label.substr(0, close + 1);
}

}  // namespace

void validateBreakdownPlotData(const BreakdownPlotData& data, const BreakdownPlotOptions& options) {
  const std::string what = "breakdown plot";
  if (options.width < 400 || options.height < 300) {
    throw InputError(what + ": size " + std::to_string(options.width) + "x" + std::to_string(options.height) +
                     " is too small; use at least 400x300 (1000x600 is the default)");
  }
  if (options.width > 20000 || options.height > 20000) {
    throw InputError(what + ": size " + std::to_string(options.width) + "x" + std::to_string(options.height) +
                     " is too large; use at most 20000 pixels per side");
  }
  const std::size_t n = data.bin_labels.size();
  if (n == 0) throw InputError(what + ": no bins (bin_labels is empty); nothing was evaluated to plot");
  if (data.counts.size() != n) {
    throw InputError(what + ": " + std::to_string(data.counts.size()) + " counts for " + std::to_string(n) +
                     " bins; give one count per bin label");
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(data.counts[i]) || data.counts[i] < 0) {
      throw InputError(what + ": count of bin '" + data.bin_labels[i] + "' is " +
                       std::to_string(data.counts[i]) + "; counts must be finite and >= 0");
    }
  }
  if (data.series.size() > static_cast<std::size_t>(kMaxBreakdownSeries)) {
    throw InputError(what + ": " + std::to_string(data.series.size()) + " series; at most " +
                     std::to_string(kMaxBreakdownSeries) + " fit in one readable figure, split them");
  }
  for (const BreakdownSeries& s : data.series) {
    if (s.values.size() != n) {
      throw InputError(what + ": series '" + s.name + "' has " + std::to_string(s.values.size()) +
                       " values for " + std::to_string(n) + " bins; give one value (or NaN) per bin");
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (std::isinf(s.values[i])) {
        throw InputError(what + ": series '" + s.name + "' is infinite in bin '" + data.bin_labels[i] +
                         "'; use NaN for a bin without a value");
      }
    }
  }
}

cv::Mat renderBreakdownPlot(const BreakdownPlotData& data, const BreakdownPlotOptions& options) {
  validateBreakdownPlotData(data, options);
  const int W = options.width, H = options.height;
  Fonts f;
  f.s = std::min(H / 600.0, W / 1000.0 * 1.2);
  f.title = 0.75 * f.s;
  f.label = 0.55 * f.s;
  f.tick = 0.45 * f.s;
  f.thickness = std::max(1, static_cast<int>(std::lround(f.s)));
  const int pad = static_cast<int>(std::lround(10 * f.s));
  cv::Mat img(H, W, CV_8UC3, kWhite);
  const int n = static_cast<int>(data.bin_labels.size());

  // ---- value ranges ----
  double vmin = 0.0, vmax = -INFINITY;
  bool any_value = false;
  for (const BreakdownSeries& s : data.series) {
    for (double v : s.values) {
      if (std::isnan(v)) continue;
      any_value = true;
      vmin = std::min(vmin, v);
      vmax = std::max(vmax, v);
    }
  }
  if (!any_value) vmax = 1.0;
  // 5 % headroom so the highest marker and bar do not sit on the frame.
  const Axis left_axis = niceAxis(vmin, vmax + 0.05 * (vmax - vmin), false);
  double cmax = 0.0;
  for (double c : data.counts) cmax = std::max(cmax, c);
  const Axis right_axis = niceAxis(0.0, std::max(cmax * 1.05, 1.0), true);

  // ---- margins ----
  const int tick_h = textHeight(f.tick, f.thickness);
  const int label_h = textHeight(f.label, f.thickness);
  const int title_h = textHeight(f.title, f.thickness);
  int left_ticks_w = 0, right_ticks_w = 0;
  for (double v = left_axis.lo; v <= left_axis.hi + left_axis.step * 0.5; v += left_axis.step) {
    left_ticks_w = std::max(left_ticks_w, textWidth(formatTick(v, left_axis.decimals), f.tick, f.thickness));
  }
  for (double v = right_axis.lo; v <= right_axis.hi + right_axis.step * 0.5; v += right_axis.step) {
    right_ticks_w = std::max(right_ticks_w, textWidth(formatTick(v, 0), f.tick, f.thickness));
  }
  const int tick_len = static_cast<int>(std::lround(5 * f.s));
  const int plot_left = pad + label_h + pad + left_ticks_w + tick_len + pad / 2;
  const int plot_right = W - (pad + label_h + pad + right_ticks_w + tick_len + pad / 2);
  const int plot_w = plot_right - plot_left;
  const double bw = static_cast<double>(plot_w) / n;

  // Legend entries laid out in rows under the title.
  std::vector<LegendEntry> entries;
  for (int i = 0; i < static_cast<int>(data.series.size()); ++i) {
    entries.push_back({data.series[i].name.empty() ? "series " + std::to_string(i + 1) : data.series[i].name,
                       false, i});
  }
  entries.push_back({data.count_label + " (bars, right axis)", true, 0});
  const int swatch_w = static_cast<int>(std::lround(28 * f.s));
  std::vector<std::vector<std::pair<int, int>>> legend_rows(1);  // (entry, width)
  int row_w = 0;
  for (int i = 0; i < static_cast<int>(entries.size()); ++i) {
    const int w = swatch_w + pad / 2 + textWidth(entries[i].name, f.tick, f.thickness) + 2 * pad;
    if (row_w > 0 && row_w + w > plot_w) {
      legend_rows.emplace_back();
      row_w = 0;
    }
    legend_rows.back().push_back({i, w});
    row_w += w;
  }
  const int legend_row_h = tick_h + pad / 2;
  const int title_bottom = pad + title_h;
  const int legend_top = title_bottom + pad;
  const int plot_top = legend_top + static_cast<int>(legend_rows.size()) * legend_row_h + pad;

  // Bin labels: side by side when they fit, else vertical, thinned to every k-th when still too dense.
  int max_label_w = 0;
  for (const std::string& l : data.bin_labels) max_label_w = std::max(max_label_w, textWidth(l, f.tick, f.thickness));
  const bool vertical = max_label_w + pad / 2 > bw;
  int label_step = 1;
  if (vertical) label_step = std::max(1, static_cast<int>(std::ceil((tick_h + 2) / bw)));
  const int max_label_area = H / 4;
  const int label_area = vertical ? std::min(max_label_w + 4, max_label_area) : tick_h;
  const int plot_bottom = H - (pad + label_h + pad + label_area + tick_len + pad / 2);
  const int plot_h = plot_bottom - plot_top;
  if (plot_h < 40 || plot_w < 40) {
    throw InputError("breakdown plot: " + std::to_string(W) + "x" + std::to_string(H) +
                     " leaves no room for the plot with these labels; make the figure larger or the labels shorter");
  }

  auto yLeft = [&](double v) {
    return plot_bottom - static_cast<int>(std::lround((v - left_axis.lo) / (left_axis.hi - left_axis.lo) * plot_h));
  };
  auto yRight = [&](double c) {
    return plot_bottom - static_cast<int>(std::lround((c - right_axis.lo) / (right_axis.hi - right_axis.lo) * plot_h));
  };
  auto xCentre = [&](int i) { return plot_left + static_cast<int>(std::lround((i + 0.5) * bw)); };

  // ---- grid, bars ----
  for (double v = left_axis.lo; v <= left_axis.hi + left_axis.step * 0.5; v += left_axis.step) {
    const int y = yLeft(v);
    cv::line(img, cv::Point(plot_left, y), cv::Point(plot_right, y), kGridGrey, 1);
  }
  for (int i = 0; i < n; ++i) {
    if (data.counts[i] <= 0) continue;
    const int x0 = plot_left + static_cast<int>(std::lround((i + 0.12) * bw));
    const int x1 = std::max(x0 + 1, plot_left + static_cast<int>(std::lround((i + 0.88) * bw)));
    const int y = std::min(yRight(data.counts[i]), plot_bottom - 1);
    cv::rectangle(img, cv::Point(x0, y), cv::Point(x1, plot_bottom), kBarFill, cv::FILLED);
    cv::rectangle(img, cv::Point(x0, y), cv::Point(x1, plot_bottom), kBarEdge, 1);
  }
  // Zero line when the left axis goes negative.
  if (left_axis.lo < 0) cv::line(img, cv::Point(plot_left, yLeft(0)), cv::Point(plot_right, yLeft(0)), kAxisGrey, 1);

  // ---- series ----
  const int line_t = std::max(2, static_cast<int>(std::lround(2 * f.s)));
  const int marker_r = std::max(3, static_cast<int>(std::lround(4 * f.s)));
  for (int k = 0; k < static_cast<int>(data.series.size()); ++k) {
    const cv::Scalar& colour = kSeriesColours[k];
    const std::vector<double>& v = data.series[k].values;
    for (int i = 0; i + 1 < n; ++i) {
      if (std::isnan(v[i]) || std::isnan(v[i + 1])) continue;
      cv::line(img, cv::Point(xCentre(i), yLeft(v[i])), cv::Point(xCentre(i + 1), yLeft(v[i + 1])), colour,
               line_t, cv::LINE_AA);
    }
    for (int i = 0; i < n; ++i) {
      if (!std::isnan(v[i])) drawMarker(img, cv::Point(xCentre(i), yLeft(v[i])), marker_r, k, colour);
    }
  }

  // ---- axes, ticks, labels ----
  cv::rectangle(img, cv::Point(plot_left, plot_top), cv::Point(plot_right, plot_bottom), kAxisGrey, 1);
  for (double v = left_axis.lo; v <= left_axis.hi + left_axis.step * 0.5; v += left_axis.step) {
    const int y = yLeft(v);
    cv::line(img, cv::Point(plot_left - tick_len, y), cv::Point(plot_left, y), kAxisGrey, 1);
    const std::string t = formatTick(v, left_axis.decimals);
    putText(img, t, cv::Point(plot_left - tick_len - pad / 2 - textWidth(t, f.tick, f.thickness), y + tick_h / 3),
            f.tick, f.thickness);
  }
  for (double c = right_axis.lo; c <= right_axis.hi + right_axis.step * 0.5; c += right_axis.step) {
    const int y = yRight(c);
    cv::line(img, cv::Point(plot_right, y), cv::Point(plot_right + tick_len, y), kAxisGrey, 1);
    putText(img, formatTick(c, 0), cv::Point(plot_right + tick_len + pad / 2, y + tick_h / 3), f.tick, f.thickness);
  }
  for (int i = 0; i < n; ++i) {
    const int x = xCentre(i);
    cv::line(img, cv::Point(x, plot_bottom), cv::Point(x, plot_bottom + tick_len), kAxisGrey, 1);
    if (i % label_step != 0) continue;
    const std::string& l = data.bin_labels[i];
    if (vertical) {
      putTextVerticalHanging(img, l, cv::Point(x, plot_bottom + tick_len + pad / 2), f.tick, f.thickness);
    } else {
      putText(img, l, cv::Point(x - textWidth(l, f.tick, f.thickness) / 2, plot_bottom + tick_len + pad / 2 + tick_h * 3 / 4),
              f.tick, f.thickness);
    }
  }
  // Axis titles.
  {
    const int xw = textWidth(data.x_label, f.label, f.thickness);
    putText(img, data.x_label, cv::Point((plot_left + plot_right - xw) / 2, H - pad - label_h / 4), f.label, f.thickness);
    putTextVertical(img, data.y_label, cv::Point(pad + label_h / 2, (plot_top + plot_bottom) / 2), f.label, f.thickness);
    putTextVertical(img, data.count_label, cv::Point(W - pad - label_h / 2, (plot_top + plot_bottom) / 2), f.label,
                    f.thickness);
    const int tw = textWidth(data.title, f.title, f.thickness);
    putText(img, data.title, cv::Point(std::max(pad, (W - tw) / 2), title_bottom - title_h / 4), f.title,
            f.thickness + (f.s >= 0.75 ? 1 : 0));
  }
  // Legend.
  for (std::size_t r = 0; r < legend_rows.size(); ++r) {
    int total = 0;
    for (const auto& e : legend_rows[r]) total += e.second;
    int x = plot_left + std::max(0, (plot_w - total) / 2);
    const int yc = legend_top + static_cast<int>(r) * legend_row_h + legend_row_h / 2;
    for (const auto& e : legend_rows[r]) {
      const LegendEntry& entry = entries[e.first];
      if (entry.bar) {
        cv::rectangle(img, cv::Point(x + swatch_w / 4, yc - tick_h / 2), cv::Point(x + swatch_w * 3 / 4, yc + tick_h / 2),
                      kBarFill, cv::FILLED);
        cv::rectangle(img, cv::Point(x + swatch_w / 4, yc - tick_h / 2), cv::Point(x + swatch_w * 3 / 4, yc + tick_h / 2),
                      kBarEdge, 1);
      } else {
        const cv::Scalar& colour = kSeriesColours[entry.series];
        cv::line(img, cv::Point(x, yc), cv::Point(x + swatch_w, yc), colour, line_t, cv::LINE_AA);
        drawMarker(img, cv::Point(x + swatch_w / 2, yc), marker_r, entry.series, colour);
      }
      putText(img, entry.name, cv::Point(x + swatch_w + pad / 2, yc + tick_h / 3), f.tick, f.thickness);
      x += e.second;
    }
  }
  return img;
}

void writeBreakdownPlot(const std::string& path, const BreakdownPlotData& data, const BreakdownPlotOptions& options) {
  auto endsWith = [](const std::string& s, const std::string& suffix) {
    if (s.size() < suffix.size()) return false;
    return std::equal(suffix.rbegin(), suffix.rend(), s.rbegin(),
                      [](char a, char b) { return std::tolower(static_cast<unsigned char>(a)) == b; });
  };
  if (!endsWith(path, ".png")) {
    throw InputError("breakdown plot '" + path + "': the file name must end in .png (the figure is a PNG)");
  }
  const cv::Mat img = renderBreakdownPlot(data, options);
  bool ok = false;
  try {
    ok = cv::imwrite(path, img);
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok) {
    throw InputError("breakdown plot '" + path + "' cannot be written (does its folder exist, is it writable?)");
  }
}

const char* breakdownMetricName(BreakdownMetric metric) {
  switch (metric) {
    case BreakdownMetric::kAbsRel: return "abs_rel";
    case BreakdownMetric::kSqRel: return "sq_rel";
    case BreakdownMetric::kRmse: return "rmse";
    case BreakdownMetric::kRmsLog: return "rms_log";
    case BreakdownMetric::kDelta1: return "delta1";
    case BreakdownMetric::kDelta2: return "delta2";
    case BreakdownMetric::kDelta3: return "delta3";
  }
  return "?";
}

BreakdownMetric parseBreakdownMetric(const std::string& name) {
  for (BreakdownMetric m : {BreakdownMetric::kAbsRel, BreakdownMetric::kSqRel, BreakdownMetric::kRmse,
                            BreakdownMetric::kRmsLog, BreakdownMetric::kDelta1, BreakdownMetric::kDelta2,
                            BreakdownMetric::kDelta3}) {
    if (name == breakdownMetricName(m)) return m;
  }
  throw InputError("metric '" + name + "' is not one of abs_rel, sq_rel, rmse, rms_log, delta1, delta2, delta3");
}

std::string breakdownMetricAxisLabel(BreakdownMetric metric) {
  switch (metric) {
    case BreakdownMetric::kAbsRel: return "AbsRel";
    case BreakdownMetric::kSqRel: return "SqRel (m)";
    case BreakdownMetric::kRmse: return "RMSE (m)";
    case BreakdownMetric::kRmsLog: return "RMSlog";
    case BreakdownMetric::kDelta1: return "delta < 1.25";
    case BreakdownMetric::kDelta2: return "delta < 1.25^2";
    case BreakdownMetric::kDelta3: return "delta < 1.25^3";
  }
  return "?";
}

double breakdownMetricValue(const DepthErrorMetrics& m, BreakdownMetric metric) {
  switch (metric) {
    case BreakdownMetric::kAbsRel: return m.abs_rel;
    case BreakdownMetric::kSqRel: return m.sq_rel;
    case BreakdownMetric::kRmse: return m.rmse;
    case BreakdownMetric::kRmsLog: return m.rms_log;
    case BreakdownMetric::kDelta1: return m.delta1;
    case BreakdownMetric::kDelta2: return m.delta2;
    case BreakdownMetric::kDelta3: return m.delta3;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

BreakdownPlotData breakdownPlotData(PoseAxis axis, BreakdownMetric metric, const std::vector<std::string>& names,
                                    const std::vector<const DepthMetricsResult*>& results) {
  if (results.empty()) throw InputError("breakdown plot: no evaluation result given");
  if (names.size() != results.size()) {
    throw InputError("breakdown plot: " + std::to_string(names.size()) + " names for " +
                     std::to_string(results.size()) + " results; give one name per result");
  }
  std::set<int> bins;
  for (const DepthMetricsResult* r : results) {
    if (r == nullptr) throw InputError("breakdown plot: a result is null");
    for (const DepthMetricsBin& b : r->bins(axis)) bins.insert(b.bin);
  }
  BreakdownPlotData d;
  const std::string unit = axis == PoseAxis::kHeight ? "m" : "deg";
  d.x_label = std::string("camera ") + poseAxisName(axis) + " (" + unit + "), binned by the true pose";
  d.y_label = breakdownMetricAxisLabel(metric);
  d.title = breakdownMetricAxisLabel(metric) + " per " + poseAxisName(axis) + " bin over the test set's " +
            poseAxisName(axis) + " histogram";
  // Every bin from the lowest to the highest filled one, so the x axis is a true histogram axis
  // (empty bins show as gaps, not as neighbours).
  std::map<int, std::size_t> index;
  if (!bins.empty()) {
    for (int b = *bins.begin(); b <= *bins.rbegin(); ++b) {
      index[b] = d.bin_labels.size();
      d.bin_labels.push_back(stripUnit(poseBinLabel(axis, b)));
    }
  }
  const std::size_t n = d.bin_labels.size();
  d.counts.assign(n, 0.0);
  for (const DepthMetricsBin& b : results[0]->bins(axis)) {
    d.counts[index[b.bin]] = static_cast<double>(b.stats.frames_used + b.stats.frames_skipped);
  }
  for (std::size_t k = 0; k < results.size(); ++k) {
    BreakdownSeries s;
    s.name = names[k];
    s.values.assign(n, std::numeric_limits<double>::quiet_NaN());
    for (const DepthMetricsBin& b : results[k]->bins(axis)) {
      s.values[index[b.bin]] = breakdownMetricValue(b.stats.pooled, metric);
    }
    d.series.push_back(std::move(s));
  }
  return d;
}

}  // namespace pose_aware_depth
