// select.h - the paper's final score, Equation 2, and the per-joint choice.
//
//   S(j_t^c) = R + O + D + B + (1.0 - N(j_t^c))                  (Eq. 2)
//
// with N the dot product of the joint's normal n(j_t^c) and the view vector
// v(j_t^c) from the joint to camera c. The text says "the maximum value of
// (1.0 - N) is 1 if n is oriented towards C and it decreases as the actor
// rotates away" and that the term "increases the confidence score for the
// joints of the front-facing camera". Read literally, n . v = 1 when n
// points at C, so 1 - n . v would be 0 there and grow to 2 facing away: the
// opposite of what the paper says the term does. We keep the stated
// behaviour, which is the one consistent with the rest of the method: the
// term is 1 when n points at C and decreases as the actor turns away, i.e.
// (1 - N) with N = 1 - n . v the angular deviation, clamped to [0, 1]:
//
//   term = clamp(n . v, 0, 1)
//
// (OrientationTerm below). docs/fusion.md discusses the choice.
//
// Then "we reconstruct the unified skeleton at t by selecting each of the
// 20 joints from the camera c that has the highest confidence score". Beyond
// the paper, optional: hysteresis (keep the previous camera of a joint while
// its score is within a margin of the best, against the flicker the
// Discussion reports), a confidence-weighted blend of the cameras within a
// margin of the best (the Discussion's future work), and a temporal filter.
//
// Nothing here allocates. Internal C++ header.
#ifndef MOCAP_FUSION_SELECT_H
#define MOCAP_FUSION_SELECT_H

#include <Eigen/Core>

#include "../model/frame.h"
#include "score.h"

namespace mocap {

// The orientation term of Eq. 2 (see the header comment for the sign).
float OrientationTerm(const Eigen::Vector3f &n, const Eigen::Vector3f &v);

// Eq. 2 from the Eq. 1 terms and the orientation term.
inline float Eq2(const JointTerms &t, float orient) {
  return t.r + t.o + t.d + t.b + orient;
}

struct SelectParams {
  float hysteresis = 0.0f;  // score margin before a joint changes camera
  int blend = 0;            // 1: weighted blend of cameras near the best
  float blend_margin = 0.5f;
  float smoothing = 0.0f;   // 0 off .. <1: filter strength (see below)
  float reset_m = 0.25f;    // a filtered joint further than this jumps
  // 1: the filter is an alpha-beta (constant velocity) tracker with
  // alpha = 1 - smoothing and beta = alpha^2 / (2 - alpha) (Benedict and
  // Bordner): it averages jitter without the lag of an exponential filter
  // on a moving joint. 0: the exponential filter.
  int predict = 1;
  // Limb coherence: a joint whose parent joint came from camera P this
  // frameset is taken from P too while P's score is within `coherence` of
  // the best. A Kinect fits a limb's joints together; a knee from one
  // camera and an ankle from another carry both cameras' errors into the
  // bone (measured on walk: 3.7 cm mean |len - ideal| for mixed lower legs
  // against 1.9 cm for unmixed ones; docs/fusion.md). 0 = off.
  float coherence = 0.0f;
  // 1: the filter runs on each joint's offset from its parent (the parent's
  // raw sample this frameset), and the joint is put at its filtered parent
  // plus the filtered offset; the root is filtered as it is. Filtering
  // absolute positions lags a fast joint and its parent by different
  // amounts when one of them restarts its filter (coming into view, a
  // reset, a camera change) and stretches the bone between them
  // (measured: a walking foot 2.2 cm mean |len - ideal| filtered, 1.8 cm
  // raw; docs/fusion.md).
  int relative = 0;
  // Side and back views (all_views: views.h): the TRACKED joints of the
  // cameras not judged front. They join the blend at the best camera's
  // weight when within 8 cm of the chosen sample. One is chosen instead of
  // the front cameras' sample when no front camera has the joint, and when
  // the two lie further apart than fail_m and the other view is nearer (by
  // 3 cm) the joint's prediction from the last framesets and keeps the bone
  // to the parent nearer its last length: one of them is a tracking
  // failure (a limb thrown 20-50 cm for a few framesets), and a failure
  // starts with a jump and stretches the bone. fail_m 0: never.
  float fail_m = 0.10f;
};

// One candidate for one joint: a front camera's sample in the world frame.
struct Candidate {
  int camera;
  int state;
  float score;              // Eq. 2
  Eigen::Vector3f pos;      // world
  float noise_w = 1.0f;     // noise_weights: 1 / measured variance
                            // (combine.h); multiplies the blend weight
};

struct SelectState {
  int8_t cam[SKELETON_MAX_JOINTS];
  Eigen::Vector3f pos[SKELETON_MAX_JOINTS];  // filtered, world
  Eigen::Vector3f vel[SKELETON_MAX_JOINTS];  // per frameset (predict = 1)
  Eigen::Vector3f raw[SKELETON_MAX_JOINTS];  // this frameset's sample
  Eigen::Vector3f rel[SKELETON_MAX_JOINTS];  // relative: filtered offset
  Eigen::Vector3f parent_pos[SKELETON_MAX_JOINTS];  // the parent, then
  uint8_t have[SKELETON_MAX_JOINTS];
  uint8_t fresh[SKELETON_MAX_JOINTS];  // selected this frameset
  uint8_t have_rel[SKELETON_MAX_JOINTS];
  void Reset() {
    for (int j = 0; j < SKELETON_MAX_JOINTS; j++) {
      cam[j] = -1;
      have[j] = fresh[j] = have_rel[j] = 0;
      pos[j].setZero();
      vel[j].setZero();
      raw[j].setZero();
      rel[j].setZero();
      parent_pos[j].setZero();
    }
  }
};

// Choose joint j from its front cameras' candidates (cand[0..n)) and its
// side and back views (other[0..nother), see SelectParams). Writes the unified joint
// and updates the state. With no candidate the joint is NOT_TRACKED,
// camera -1, score 0 at its last position.
// parent: the joint's parent joint (-1 for the root), selected earlier in
// the same frameset: its camera this frameset steers limb coherence, its
// raw and filtered positions the relative filter.
void SelectJoint(const SelectParams &p, int j, const Candidate *cand, int n,
                 const Candidate *other, int nother, int parent, SelectState *st,
                 unified_joint *out);

}  // namespace mocap

#endif  // MOCAP_FUSION_SELECT_H
