// The wheeled-robot trajectory (preset "robot", WheeledBaseParams): the rigid mount holds its height
// and pitch within the floor's tilt and vibration, the base drives straight, turns on the spot and
// stops, and the camera and the column under it keep clear of obstacles.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/synth/scene.h"
#include "pose_aware_depth/core/synth/trajectory.h"

namespace pad = pose_aware_depth;

namespace {

constexpr double kDeg = M_PI / 180.0;

struct Mount {
  double height_m, pitch_deg, roll_deg;
};
// A small ground robot, a mast looking down, a low camera tilted up and rolled.
const Mount kMounts[] = {{0.45, 90.0, 0.0}, {1.2, 65.0, 0.0}, {0.2, 110.0, 8.0}};

pad::TrajectoryParams robotParams(const Mount& m, double seconds) {
  pad::TrajectoryParams p = pad::trajectoryParamsForPreset("robot");
  p.duration_s = seconds;
  p.wheeled_base.height_m = m.height_m;
  p.wheeled_base.pitch_rad = m.pitch_deg * kDeg;
  p.wheeled_base.roll_rad = m.roll_deg * kDeg;
  return p;
}

Eigen::Vector3d worldAngularVelocity(const pad::TrajectoryState& s) { return s.R_world_cam * s.angular_velocity_cam; }

}  // namespace

TEST(WheeledBase, PresetDefaultsAreASmallRobotWithALevelCamera) {
  const pad::TrajectoryParams p = pad::trajectoryParamsForPreset("robot");
  EXPECT_TRUE(p.wheeled_base.enabled);
  EXPECT_DOUBLE_EQ(p.wheeled_base.height_m, 0.45);
  EXPECT_DOUBLE_EQ(p.wheeled_base.pitch_rad, M_PI / 2);
  EXPECT_DOUBLE_EQ(p.wheeled_base.roll_rad, 0.0);
  EXPECT_FALSE(pad::trajectoryParamsForPreset("interiornet").wheeled_base.enabled);
}

TEST(WheeledBase, MountHeldWithinTheFloorsTiltAndVibration) {
  // Bounds from WheeledBaseParams: the base tilts by up to tilt + vibration per axis (sqrt(2) of it
  // in both at once), so the camera's gravity direction stays within that angle of the mount's and its
  // height within height (1 - cos) + forward sin + vibration_m. The floor must really be uneven (a
  // degree or two): the largest deviation measured 1.77 to 2.0 deg over these runs (height 3.1 to
  // 3.9 mm), asserted > 1 deg.
  for (const Mount& m : kMounts) {
    for (int scene_id = 0; scene_id < 3; ++scene_id) {
      const pad::TrajectoryParams p = robotParams(m, 60.0);
      const pad::WheeledBaseParams& w = p.wheeled_base;
      const pad::Trajectory traj(pad::makeScene(5, scene_id), p, 30 + scene_id);
      ASSERT_TRUE(traj.wheeledBase());
      const double tilt = std::sqrt(2.0) * (w.tilt_amplitude_rad + w.vibration_rad);
      const double dh_max = w.height_m * (1 - std::cos(tilt)) + w.forward_m * std::sin(tilt) + w.vibration_m;
      const Eigen::Vector3d g_mount = pad::gravityFromPitchRoll(w.pitch_rad, w.roll_rad);
      double worst_angle = 0.0, worst_dh = 0.0;
      for (double t = 0.0; t <= traj.duration(); t += 0.01) {
        const pad::TrajectoryState s = traj.at(t);
        const Eigen::Vector3d g = pad::gravityFromPitchRoll(s.pitch, s.roll);
        worst_angle = std::max(worst_angle, std::acos(std::min(1.0, g.dot(g_mount))));
        worst_dh = std::max(worst_dh, std::fabs(s.position.z() - w.height_m));
        ASSERT_LE(std::fabs(s.pitch - w.pitch_rad), tilt + 1e-9) << t;
      }
      RecordProperty("worst_deg_" + std::to_string(m.height_m) + "_" + std::to_string(scene_id),
                     std::to_string(worst_angle / kDeg));
      RecordProperty("worst_dh_" + std::to_string(m.height_m) + "_" + std::to_string(scene_id), std::to_string(worst_dh));
      EXPECT_LE(worst_angle, tilt + 1e-9) << m.height_m << " " << scene_id;
      EXPECT_GT(worst_angle, 1.0 * kDeg) << m.height_m << " " << scene_id;
      EXPECT_LE(worst_dh, dh_max + 1e-9) << m.height_m << " " << scene_id;
    }
  }
}

TEST(WheeledBase, DrivesStraightTurnsOnTheSpotAndStops) {
  // Per 10 ms sample: while the base turns (world yaw rate > 0.05 rad/s) the camera only swings round
  // at forward_m, and while it drives (faster than a turn can swing the camera) it does not turn (measured |yaw rate| <= 0.004
  // rad/s, from the tilt; bound 0.02) and moves along its heading; stops are exact standstills (zero
  // velocity and angular velocity). On top of that the mast sways with the floor: the tilt rate is at
  // most speed x sum(amplitude x wavenumber) (WheeledBaseParams: shares 0.6 / 0.4, second wavelengths
  // 0.37 and 0.63 of the first) per axis, sqrt(2) of it in both, times the mast's lever |m|.
  for (const Mount& m : kMounts) {
    for (int scene_id = 0; scene_id < 3; ++scene_id) {
      const pad::TrajectoryParams p = robotParams(m, 60.0);
      const pad::WheeledBaseParams& w = p.wheeled_base;
      const pad::Trajectory traj(pad::makeScene(5, scene_id), p, 50 + scene_id);
      const double k = 2 * M_PI;
      const double per_metre = w.tilt_amplitude_rad * (0.6 * k / w.tilt_wavelength_m + 0.4 * k / (0.37 * w.tilt_wavelength_m)) +
                               w.vibration_rad * (0.6 * k / w.vibration_wavelength_m + 0.4 * k / (0.63 * w.vibration_wavelength_m));
      const double sway = std::sqrt(2.0) * w.speed_mps * per_metre * std::hypot(w.height_m, w.forward_m);
      // Faster than a turn on the spot can swing the camera (its wheels roll track / 2 x turn rate): driving.
      const double drive_speed =
          w.forward_m * w.turn_rate_rps + sway * 0.5 * w.track_m * w.turn_rate_rps / w.speed_mps + 0.02;
      const double dt = 0.01;
      double turned = 0.0, driven = 0.0, stand = 0.0, longest_stand = 0.0, vmax = 0.0, wmax = 0.0, lateral = 0.0;
      int turning = 0, driving = 0;
      for (double t = 0.0; t <= traj.duration(); t += dt) {
        const pad::TrajectoryState s = traj.at(t);
        const double wz = worldAngularVelocity(s).z();
        const double vh = s.velocity.head<2>().norm();
        vmax = std::max(vmax, vh);
        wmax = std::max(wmax, std::fabs(wz));
        if (std::fabs(wz) > 0.05) {
          ++turning;
          EXPECT_LE(vh, w.forward_m * std::fabs(wz) + sway) << t;
        }
        if (vh > drive_speed) {
          ++driving;
          EXPECT_LT(std::fabs(wz), 0.02) << t;
          const Eigen::Vector2d heading(std::cos(s.yaw), std::sin(s.yaw));
          const double side = std::fabs(heading.x() * s.velocity.y() - heading.y() * s.velocity.x());
          lateral = std::max(lateral, side);
          EXPECT_LE(side, sway) << t;
        }
        turned += std::fabs(wz) * dt;
        driven += vh * dt;
        if (s.velocity.norm() == 0.0 && s.angular_velocity_cam.norm() == 0.0) {
          stand += dt;
          longest_stand = std::max(longest_stand, stand);
        } else {
          stand = 0.0;
        }
      }
      // Measured over these 9 runs: 7.9 to 13 rad turned, 5.8 to 10 m driven, longest stop 1.0 to 2.8 s,
      // peak lateral speed 55 to 66 % of the sway bound, peak yaw rate 0.801 rad/s.
      RecordProperty("lateral_" + std::to_string(m.height_m) + "_" + std::to_string(scene_id), std::to_string(lateral));
      EXPECT_GT(turning, 100) << m.height_m << " " << scene_id;
      EXPECT_GT(driving, 1000) << m.height_m << " " << scene_id;
      EXPECT_GT(turned, 2 * M_PI) << m.height_m << " " << scene_id;
      EXPECT_GT(driven, 5.0) << m.height_m << " " << scene_id;
      EXPECT_GE(longest_stand, w.stop_min_s - 2 * dt) << m.height_m << " " << scene_id;
      EXPECT_LE(vmax, w.speed_mps + sway) << m.height_m << " " << scene_id;
      EXPECT_LE(wmax, w.turn_rate_rps + 0.05) << m.height_m << " " << scene_id;
    }
  }
}

TEST(WheeledBase, CameraAndColumnKeepClearOfObstacles) {
  // The camera keeps clearance_m from everything but the floor (as the walking trajectories keep it
  // from everything), and so does the column from 0.05 m up to the camera under it (the base and
  // mast): the plan keeps clearance + forward + height * sin(tilt) + margin around the base.
  for (const Mount& m : kMounts) {
    for (int scene_id = 0; scene_id < 6; ++scene_id) {
      const pad::Scene scene = pad::makeScene(3, scene_id);
      const pad::TrajectoryParams p = robotParams(m, 60.0);
      const pad::Trajectory traj(scene, p, 70 + scene_id);
      EXPECT_GE(traj.minimumClearance(scene, 0.005), p.clearance_m) << m.height_m << " scene " << scene_id;
      double column = 1e9;
      for (double t = 0.0; t <= traj.duration(); t += 0.05) {
        const Eigen::Vector3d c = traj.at(t).position;
        for (double z = 0.05; z < c.z(); z += 0.05) {
          column = std::min(column, pad::distanceToNearestObstacle(scene, Eigen::Vector3d(c.x(), c.y(), z)));
        }
      }
      EXPECT_GE(column, p.clearance_m) << m.height_m << " scene " << scene_id;
    }
  }
}

TEST(WheeledBase, DeterministicPerSeed) {
  const pad::Scene scene = pad::makeScene(3, 2);
  const pad::TrajectoryParams p = robotParams(kMounts[1], 20.0);
  const pad::Trajectory a(scene, p, 7), b(scene, p, 7), c(scene, p, 8);
  bool differs = false;
  for (double t = 0.0; t <= 20.0; t += 0.37) {
    EXPECT_EQ(a.at(t).position, b.at(t).position);
    EXPECT_EQ(a.at(t).R_world_cam, b.at(t).R_world_cam);
    differs = differs || a.at(t).position != c.at(t).position;
  }
  EXPECT_TRUE(differs);
}

TEST(WheeledBase, BadMountsNameTheirBounds) {
  const pad::Scene scene = pad::makeScene(3, 0);
  auto message = [&](double h, double pitch_deg) {
    pad::TrajectoryParams p = robotParams({h, pitch_deg, 0.0}, 5.0);
    try {
      pad::Trajectory t(scene, p, 1);
    } catch (const pad::InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  for (double h : {0.05, 0.0, 3.0, 4.0, static_cast<double>(NAN)}) EXPECT_NE(message(h, 90.0).find("(0.05, 3) m"), std::string::npos) << h;
  for (double pitch : {0.0, 180.0, -5.0, 200.0}) {
    EXPECT_NE(message(0.45, pitch).find("(0, 180) deg"), std::string::npos) << pitch;
  }
  // A legal mount that does not fit under this room's ceiling says so.
  const double ceiling = pad::sceneCeilingHeight(scene);
  ASSERT_LT(ceiling, 2.9);
  EXPECT_NE(message(2.9, 90.0).find("ceiling"), std::string::npos);
  EXPECT_EQ(message(0.06, 1.0), "");  // just inside both bounds
  EXPECT_EQ(message(0.45, 179.0), "");
}
