// world.h - the world frame of a self-calibrated rig (issue 12; beyond the
// paper, which leaves the rig in the reference camera's frame).
//
// docs/lcm.md promises a floor-centred, y-up world: origin on the floor
// under the capture centre, +y up, +z horizontal toward the reference
// camera. Self-calibration gives every camera's pose relative to the
// reference; this places that rig in such a world:
//  - up and the floor: from depth where there is depth (a plane fitted to
//    the reference camera's floor, and the other cameras' once they are
//    posed), otherwise from the feet over time (the lowest foot of each
//    frameset lies on the floor: a plane through them once the person has
//    walked about);
//  - the capture centre: the point nearest every camera's optical axis (the
//    cameras look at it), else the mean of the actor's track.
// The simulator's world is built the same way, so a self-calibrated stream
// is directly comparable with its truth.
//
// Fixed-size state only: nothing here allocates. Internal C++ header.
#ifndef MOCAP_FUSION_WORLD_H
#define MOCAP_FUSION_WORLD_H

#include <Eigen/Core>
#include <cstdint>

#include "../model/frame.h"

namespace mocap {

class WorldFrame {
 public:
  void Reset();
  // A floor plane seen in camera c's depth (camera frame), fitted away from
  // the person (joints of c's skeleton): call now and then. rig_r/rig_t:
  // camera c's pose in the rig (reference camera) frame.
  void AddDepth(const camera_frame &f, const Eigen::Matrix3d &rig_r,
                const Eigen::Vector3d &rig_t);
  // The lowest foot of a fused skeleton and its root, rig frame.
  void AddBody(const Eigen::Vector3d &foot, const Eigen::Vector3d &root);
  // The pose (rig -> world, i.e. the reference camera's world pose) from
  // what was seen, given the cameras' rig poses (for the capture centre).
  // False while nothing fixes up and the floor. *how says what did.
  bool Estimate(const Eigen::Matrix3d *rig_r, const Eigen::Vector3d *rig_t,
                const uint8_t *known, int ncameras, Eigen::Matrix3d *r,
                Eigen::Vector3d *t, int *how) const;
  enum { kFromDepth = 1, kFromFeet = 2, kCentreAxes = 4, kCentreTrack = 8 };

 private:
  static constexpr int kFeet = 256;
  // floor from depth: the best plane so far (rig frame), and its support
  bool depth_ok_ = false;
  Eigen::Vector3d depth_n_;
  double depth_d_ = 0;
  int depth_support_ = 0;
  // feet and the track
  Eigen::Vector3d feet_[kFeet];
  int nfeet_ = 0, feet_head_ = 0;
  Eigen::Vector3d root_sum_;
  int nroot_ = 0;
  uint32_t rng_ = 7;
};

}  // namespace mocap

#endif  // MOCAP_FUSION_WORLD_H
