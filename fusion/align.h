// align.h - every camera's skeleton at the frameset's instant (issue 17).
//
// Kinect v1s are not synchronised: each samples on its own clock, up to
// half a frame (16.7 ms at 30 fps) from the others, and a limb moving at
// 3 m/s covers 5 cm in that time. sync groups the frames by time stamp, so
// a frameset holds samples of different instants; selection and blending
// then mix them. Before scoring, each camera's joints are moved from the
// camera's own sampling instant (its frame's utime, which the sources have
// already put on the host clock with their clock-offset estimate) to the
// frameset's, along the joint's velocity.
//
// The velocity is the unified skeleton's (the body's joints, world frame):
// an alpha-beta tracker per joint over the skeletons fusion put out,
// before any smoothing, with their own time stamps. One camera's own
// samples would give a velocity carrying that camera's noise twice over
// (two samples' difference), and its tracking failures; the unified
// skeleton is steadier. A camera whose skeleton is mirrored (a back view:
// its left is the body's right) takes the mirrored joint's velocity.
// A camera without a pose yet (self-calibration: there is no unified
// skeleton in its frame to take a velocity from), or a joint the unified
// skeleton lacks, takes the velocity of the camera's own samples instead
// (the same tracker over its raw skeletons, camera frame): the
// correspondences the calibration pairs are then of one instant too (a
// turning actor sampled 9 ms apart put a 4-camera rig 3.7 cm off).
// Bounded: the time by max_s, the shift by max_m (a wrong velocity, a
// joint that just started or stopped); a joint the tracker has not seen
// for a while (kStaleUs), and joints before the first unified skeleton,
// are left where they are.
//
// Nothing here allocates. Internal C++ header.
#ifndef MOCAP_FUSION_ALIGN_H
#define MOCAP_FUSION_ALIGN_H

#include <cstdint>

#include <Eigen/Core>

#include "../model/frame.h"

namespace mocap {

struct AlignParams {
  float max_s = 0.020f;  // longest interval moved over, seconds
  float max_m = 0.06f;   // longest shift of one joint, metres
  float alpha = 0.5f;    // the velocity tracker's gains (per frameset)
  float beta = 0.2f;
  float reset_m = 0.25f; // a jump larger than this restarts a joint
};

class Aligner {
 public:
  static constexpr int64_t kStaleUs = 200000;

  void Reset();
  // The unified skeleton of the frameset at utime (world frame): its
  // TRACKED and INFERRED joints update the velocities.
  void Observe(const AlignParams &p, const unified_skeleton &u, int64_t utime);
  // Move camera skeleton s (camera frame; r_wc is the rotation world from
  // camera) sampled at t_cam to t_fs. mirror: the layout's mirror table
  // when the skeleton's left is the body's right, else nullptr. Returns the
  // interval moved over, µs (t_fs - t_cam, bounded), 0 when nothing moved.
  // r_wc nullptr: the camera has no pose; its own velocities only.
  int Shift(const AlignParams &p, int camera, const Eigen::Matrix3f *r_wc,
            const uint8_t *mirror, int64_t t_cam, int64_t t_fs,
            skeleton *s) const;
  // Camera c's raw skeleton (camera frame) sampled at t_cam: its own
  // velocities. Call after Shift (which reads the velocities so far).
  void ObserveCamera(const AlignParams &p, int camera, const skeleton &s,
                     int64_t t_cam);
  bool have(int j) const { return have_[j] != 0; }
  const Eigen::Vector3f &velocity(int j) const { return vel_[j]; }

 private:
  Eigen::Vector3f pos_[SKELETON_MAX_JOINTS];
  Eigen::Vector3f vel_[SKELETON_MAX_JOINTS];  // m/s, world
  int64_t seen_[SKELETON_MAX_JOINTS];         // utime of the last update
  uint8_t have_[SKELETON_MAX_JOINTS];         // 1 position, 2 velocity
  int64_t last_ = 0;
  struct Own {  // one camera's own tracker, camera frame
    Eigen::Vector3f pos[SKELETON_MAX_JOINTS];
    Eigen::Vector3f vel[SKELETON_MAX_JOINTS];
    int64_t seen[SKELETON_MAX_JOINTS];
    uint8_t have[SKELETON_MAX_JOINTS];
  };
  Own own_[MOCAP_MAX_CAMERAS];
};

}  // namespace mocap

#endif  // MOCAP_FUSION_ALIGN_H
