// combine.h - noise-aware combination of the cameras (issue 17).
//
// The paper takes each joint from the one camera with the best Eq. 2
// score; the blend (select.h) averages the cameras within a score margin of
// it. Where several cameras see a joint well, their errors are largely
// independent, and the best estimate weighs each by the inverse of its
// noise. The noise is measured online, per camera and per joint: each
// TRACKED sample's squared distance from the mean of the other cameras'
// samples of that joint in the same frameset (leave-one-out, so that a
// camera's weight does not feed its own estimate), a running mean over
// about `window` framesets. That distance's expectation is the camera's
// variance plus the others' mean's, the same for every camera of the
// joint, so the order of the weights is right and their spread is
// somewhat narrower than the truth's. Samples further than gate_m from
// the others' mean (a failure, a swap, a mirror) are not counted: the
// selection's own tests deal with those. The weights multiply the blend's
// (select.cpp), so the paper's selection stays the rule wherever one
// camera is clearly better (outside the blend margin: occlusion, a back
// view, failed tracking).
//
// Nothing here allocates. Internal C++ header.
#ifndef MOCAP_FUSION_COMBINE_H
#define MOCAP_FUSION_COMBINE_H

#include "../model/frame.h"
#include "select.h"

namespace mocap {

struct NoiseParams {
  float window = 100.0f;     // framesets of the running mean
  float prior_m = 0.01f;     // noise before anything is measured, m
  float floor_m = 0.004f;    // no camera is trusted beyond this
  float gate_m = 0.10f;      // a sample this far from the others: not noise
};

class NoiseModel {
 public:
  void Reset(const NoiseParams &p);
  // Joint j's candidates this frameset (front cand[0..n), other views
  // other[0..no)): update their cameras' noise of j from the TRACKED ones,
  // then set every candidate's noise_w to 1 / its camera's variance.
  void Weigh(const NoiseParams &p, int j, Candidate *cand, int n,
             Candidate *other, int no);
  // Camera c's measured noise of joint j, metres (RMS per sample).
  float NoiseM(int c, int j) const;

 private:
  float var_[MOCAP_MAX_CAMERAS][SKELETON_MAX_JOINTS];
};

}  // namespace mocap

#endif  // MOCAP_FUSION_COMBINE_H
