#pragma once
// The one pose binning used everywhere (Uniform subsets, RS weights, metric breakdowns):
// pitch 10 deg, roll 5 deg, height 0.1 m, always applied to the true pose.
#include <string>

namespace pose_aware_depth {

enum class PoseAxis { kPitch, kRoll, kHeight };

constexpr double kPitchBinDeg = 10.0;
constexpr double kRollBinDeg = 5.0;
constexpr double kHeightBinM = 0.1;

/// Bin index of a value (pitch and roll in rad, height in m): floor(value / bin width), so pitch
/// 90 deg falls in bin 9 = [90, 100) deg and roll -0.1 deg in bin -1 = [-5, 0) deg.
int poseBin(PoseAxis axis, double value);
/// Lower edge of a bin in display units (deg for pitch/roll, m for height).
double poseBinLowerEdge(PoseAxis axis, int bin);
/// "[90, 100) deg", "[-5, 0) deg", "[1.4, 1.5) m".
std::string poseBinLabel(PoseAxis axis, int bin);
/// "pitch", "roll", "height"; and the parse of those names (throws InputError otherwise).
const char* poseAxisName(PoseAxis axis);
PoseAxis parsePoseAxis(const std::string& name);

}  // namespace pose_aware_depth
