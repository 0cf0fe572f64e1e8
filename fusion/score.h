// score.h - the primary joint confidence of the paper, Equation 1:
//
//   S(j_t^c) = R(j_t^c) + O(j_t^c) + D(j_t^c) + B(j_t^c)          (Eq. 1)
//
// R: tracking state 0 / 0.5 / 1; O: 0 if the depth image shows something in
// front of the joint, else 1; D: the sigma/rho displacement rule with a "not
// moving" threshold; B: the joint's bone-length sum against the ideal sum.
// Every term is computed in the camera's own frame, so Eq. 1 does not need
// extrinsics (which is why the paper can calibrate from it, see calib.h).
//
// Internal C++ header of fusion/. Nothing here allocates or throws.
#ifndef MOCAP_FUSION_SCORE_H
#define MOCAP_FUSION_SCORE_H

#include <cstdint>

#include "../model/frame.h"

namespace mocap {

struct ScoreParams {
  float sigma = 1.2f;         // D = 1 up to sigma * d_{t-1}
  float rho = 2.0f;           // D = 0.5 up to rho * d_{t-1}, else 0
  float still_m = 0.005f;     // per-frame displacement below which D = 1
  float occlusion_m = 0.10f;  // depth this much in front of the joint = occluded
};

// The four terms of Eq. 1 for one joint of one camera, and their sum.
struct JointTerms {
  float r, o, d, b;
  float s1;
};

// Per camera memory of the D term: last position and displacement per joint.
struct ScoreHistory {
  float pos[SKELETON_MAX_JOINTS][3];
  float disp[SKELETON_MAX_JOINTS];
  int64_t frame[SKELETON_MAX_JOINTS];  // frameset of pos, -1 = none
  int64_t disp_frame[SKELETON_MAX_JOINTS];
  void Reset();
};

// R: the paper's weights for NOT_TRACKED / INFERRED / TRACKED.
float ScoreR(int state);

// O: 1 if the joint is visible, 0 if the depth image at its projection
// (3x3 majority) lies more than tol metres in front of the joint's z. With
// no depth image, or no valid depth there, the term cannot tell: 1.
float ScoreO(const camera_frame &f, const float p[3], float tol);

// D from the displacement now (dt) and at the previous frame (dprev), both
// metres per frame; dprev < 0 means unknown (first frame): 1.
float ScoreD(float dt, float dprev, const ScoreParams &p);

// B: min(L / L_ideal, L_ideal / L); 0 when either is 0.
float ScoreB(float len, float ideal);

// Sum of the lengths of the bones at each joint, over the bones whose both
// ends are tracked or inferred; ideal_sum gets the same subset's ideal sum
// (ideal may be null: ideal_sum untouched). Never fails.
void JointBoneSums(const skeleton_layout *lay, const skeleton &s,
                   const float *ideal, float len_sum[SKELETON_MAX_JOINTS],
                   float ideal_sum[SKELETON_MAX_JOINTS]);

// Eq. 1 for every joint of one camera frame, updating the D history.
// ideal: bone lengths in layout order, or null while not yet known (B = 1).
void ScoreFrame(const ScoreParams &p, const skeleton_layout *lay,
                const camera_frame &f, int64_t frame, const float *ideal,
                ScoreHistory *h, JointTerms out[SKELETON_MAX_JOINTS]);

}  // namespace mocap

#endif  // MOCAP_FUSION_SCORE_H
