// smooth.h - the fixed-lag smoother (beyond the paper: its Discussion
// names the unified skeleton's flicker and the missing smoothing).
//
// A causal filter can only average the past, so on a moving joint it must
// choose between jitter and lag. Given L framesets of look-ahead, each
// joint of the frameset L back is instead the value at its centre of a
// least-squares quadratic through its positions over the 2L + 1 framesets
// around it (a Savitzky-Golay filter): a walking limb's curve is followed,
// the jitter of the 2L + 1 samples averaged. Samples the joint did not have
// (camera -1) and samples further than reset_m from the window's median
// (the other side of a jump, or a wild sample, the centre's own included)
// are left out, and while the worst sample lies further than outlier_m from
// the curve it is left out and the curve fitted again (a tracking failure
// of a few framesets that got through); with fewer than 4 samples left the
// centre is kept as it is. The state, camera and score stay the centre frameset's.
//
// The output is L framesets late (L / fps seconds: 133 ms at L = 4 and 30
// fps), which is why live use keeps L = 0 and recordings can afford more.
// Storage is fixed at Init (2L + 1 skeletons, L <= kMaxLag); Push never
// allocates. Internal C++ header.
#ifndef MOCAP_FUSION_SMOOTH_H
#define MOCAP_FUSION_SMOOTH_H

#include "../model/frame.h"

namespace mocap {

class FixedLagSmoother {
 public:
  static constexpr int kMaxLag = 8;
  // lag 0..kMaxLag (0: Push passes each skeleton straight through).
  // -EINVAL outside. outlier_m: samples further than this from the first
  // fit are left out of the second (0: one fit).
  int Init(int lag, int njoints, float reset_m = 0.25f, float outlier_m = 0.08f);
  int lag() const { return lag_; }
  // Take the newest skeleton. Returns 1 with *out the smoothed skeleton of
  // the one lag() framesets back, or 0 while fewer than lag() + 1 have
  // arrived (nothing written).
  int Push(const unified_skeleton &in, unified_skeleton *out);
  // At the end of the input: the next skeleton still held, smoothed over
  // the window that remains (the future clipped at the newest). Returns 1
  // with *out, or 0 when every one has come out.
  int Flush(unified_skeleton *out);
  void Reset() { n_ = next_ = 0; }

 private:
  // The smoothed skeleton at index centre, its window clipped at newest.
  int Emit(long centre, long newest, unified_skeleton *out);
  int lag_ = 0, njoints_ = 0;
  float reset_m_ = 0.25f;
  float outlier_m_ = 0.08f;
  long n_ = 0;  // skeletons pushed
  long next_ = 0;  // index of the next to come out
  unified_skeleton ring_[2 * kMaxLag + 1];
};

}  // namespace mocap

#endif  // MOCAP_FUSION_SMOOTH_H
