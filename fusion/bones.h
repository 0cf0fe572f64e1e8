// bones.h - the ideal bone lengths: the B term of Eq. 1 ("the ideal bone
// length"), given in the configuration or learned, and the INFERRED joints
// of the unified skeleton put at them (beyond the paper).
//
// Learning: the first estimate, after learn_frames framesets with a front
// camera, is the per-bone median of the front cameras' TRACKED bones, a
// left or right bone pooled with its mirror (the body is symmetric: one
// ideal length per pair, which also doubles the samples of the side the
// front cameras see worse). A bone's samples then keep coming in until
// learn_cap of them, and its median is recomputed: one pair per frameset,
// round robin, and at every frameset a pair whose estimate rests on fewer
// than learn_frames samples. Why: the first estimate of a bone that the
// front cameras rarely see TRACKED rests on a handful of samples. Measured
// on box (3 cameras): the right upper leg's first estimate came out 1.74 cm
// long (the only front camera saw the right hip INFERRED most of the time),
// and the inferred-joint step then put every inferred right hip at that
// wrong length for the rest of the take (docs/fusion.md).
//
// Memory: Init() allocates the sample store, learn_cap = max(learn_frames x
// ncameras, kLearnRefine) floats per bone, freed by the destructor; Learn()
// allocates nothing. Internal C++ header.
#ifndef MOCAP_FUSION_BONES_H
#define MOCAP_FUSION_BONES_H

#include <cstdint>

#include "../model/frame.h"
#include "fusion.h"

namespace mocap {

class BoneLearner {
 public:
  // Samples per bone the learned ideal lengths are refined with: about
  // 17-35 s of one or two front cameras; 19 bones x 4 kB, at Init.
  static constexpr int kLearnRefine = 1024;

  BoneLearner() = default;
  BoneLearner(const BoneLearner &) = delete;
  BoneLearner &operator=(const BoneLearner &) = delete;
  ~BoneLearner();

  // Given lengths (have_ideal_bones) are known at once. false when out of
  // memory (nothing allocated is kept).
  bool Init(const skeleton_layout *lay, const fusion_config &c);
  // One frameset: front[c] = camera c judged front-facing.
  void Learn(const frameset *fs, const uint8_t *front);
  bool Known() const { return known_; }
  const float *Ideal() const { return ideal_; }  // nbones, layout order

 private:
  void Median(int b, float fallback);

  const skeleton_layout *lay_ = nullptr;
  int ncameras_ = 0;
  int learn_frames_ = 0;
  bool given_ = false;
  float ideal_[SKELETON_MAX_BONES] = {};
  bool known_ = false;
  float *learn_ = nullptr;  // [nbones][cap_], then 2 * cap_ scratch
  int cap_ = 0;
  int mirror_[SKELETON_MAX_BONES] = {};  // the other side's bone, or itself
  int n_[SKELETON_MAX_BONES] = {};
  int used_[SKELETON_MAX_BONES] = {};    // samples behind ideal_[b]
  int seen_ = 0;
  int next_ = 0;                         // next bone to refine
};

// Beyond the paper: a joint the Kinect only INFERRED ("calculated from
// other joints", R = 0.5) is an estimate that drifts; where its parent is
// TRACKED (or an INFERRED joint so placed) it is moved along the bone to
// the ideal length, keeping the direction the camera reported, and with a
// TRACKED child also at the ideal length from that child. Bones in the
// layout's table run from the root outward, so a parent is final before
// its children. MPJPE (ground truth) is the independent check of this
// step; docs/fusion.md has the figures with and without it.
void PlaceInferred(const skeleton_layout *lay, const float *ideal,
                   unified_skeleton *out);

}  // namespace mocap

#endif  // MOCAP_FUSION_BONES_H
