// views.h - side and back views (all_views; beyond the paper, which throws
// away every camera the actor does not face).
//
// A Kinect tracks a body seen from behind as a frontal one, left and right
// swapped, its joints on the back surface (the trap the face test is for);
// side-on it may or may not have swapped. So a camera not judged front has
// its torso (shoulders, hips) compared with the last unified torso, as it
// came and mirrored: it is a side view, used as it is, when that fits
// (mean distance under 15 cm) 1.5 x better than mirrored; a back view, used
// mirrored back, when the mirrored torso fits 1.5 x better and the last
// root normal puts the camera behind the actor. Anything else, and before
// the first unified skeleton, the camera is left out, as the paper leaves
// it. A back view's joints are moved along the view ray by the learned
// depth of the back surface (against the front cameras' best samples).
//
// Fixed-size state only: nothing here allocates. Internal C++ header.
#ifndef MOCAP_FUSION_VIEWS_H
#define MOCAP_FUSION_VIEWS_H

#include <Eigen/Core>
#include <cstdint>

#include "../model/frame.h"
#include "calib.h"
#include "score.h"
#include "select.h"

namespace mocap {

// What the views see of one frameset; every pointer borrowed for the call.
struct ViewFrame {
  const skeleton_layout *lay;
  const frameset *fs;
  const Calibrator *calib;
  const Eigen::Vector3f *world[MOCAP_MAX_CAMERAS];  // camera c's joints, world
  const JointTerms *terms[MOCAP_MAX_CAMERAS];       // camera c's Eq. 1 terms
};

// The body's facing from the previous frameset (fusion.cpp's root normal).
struct Facing {
  bool ok;
  Eigen::Vector3f pos;  // root joint, world
  Eigen::Vector3f n;    // horizontal unit normal
};

class OtherViews {
 public:
  void Reset();
  // view[c] (enum fusion_view) for the ncameras cameras: FRONT for a front
  // camera with a pose; with all_views, SIDE or BACK as above against the
  // last unified skeleton `sel`.
  void Classify(const ViewFrame &v, int ncameras, bool all_views,
                const uint8_t *front, const uint8_t *posed,
                const SelectState &sel, const Facing &facing,
                uint8_t *view) const;
  // Camera c's sample of joint j as an extra candidate. A side view's as it
  // is; a back view's mirrored back and moved along its view ray by the
  // learned depth of the back surface, which learns from it against `ref`
  // (the best TRACKED front sample) when one is given: false until it has
  // 30 samples. Scored by Eq. 2 without the orientation term (the normal
  // faces the front).
  bool Sample(const ViewFrame &v, int c, int j, int view, const Candidate *ref,
              Candidate *out);

 private:
  // How far behind the joint a back view's sample sits along its view ray
  // (a Kinect fitting a body from behind puts the joints on the back
  // surface), learned against the front cameras' best samples.
  float back_depth_[SKELETON_MAX_JOINTS];
  int back_depth_n_[SKELETON_MAX_JOINTS];
};

}  // namespace mocap

#endif  // MOCAP_FUSION_VIEWS_H
