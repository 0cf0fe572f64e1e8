// fit.h - the tracker's per-frame fit: the body model's pose (and, while it
// is being learned, its shape) that best explains one camera's depth.
//
// The energy, minimised by Gauss-Newton with damping (an articulated ICP):
//   data        each depth point of the person against its nearest body
//               capsule: (distance to the axis - radius), robust (Cauchy),
//               the gate and scale shrinking over the iterations;
//   silhouette  points along every capsule's axis that project outside the
//               person where the camera sees past them (free space): their
//               distance to the silhouette (the distance transform), so a
//               limb cannot hang in empty air; nothing where the camera's
//               view is blocked by something nearer (occlusion);
//   prior       the motion prediction (weak), and rest angles for the
//               small joints (wrists, shoulder girdle, ankles);
//   limits      every angle is clamped into its range after each step.
//
// Internal to tracker/. A Fitter holds its scratch space; Fit() allocates
// nothing.
#ifndef MOCAP_TRACKER_FIT_H
#define MOCAP_TRACKER_FIT_H

#include "body.h"
#include "scene.h"

namespace mocap {
namespace track {

// A body end (head, hand, foot) matched to a geodesic end of the depth:
// the model point should come within r of the target.
struct TipTarget {
  int point;      // model point
  Vec3 target;    // camera frame
  float r;        // how near is near enough, m
};
constexpr int kMaxTips = 5;

struct FitParams {
  int iterations = 8;
  float gate0 = 0.30f, gate1 = 0.10f;     // data gate, first/last iteration
  float scale0 = 0.06f, scale1 = 0.02f;   // Cauchy scale, first/last
  float w_sil = 0.3f;                     // silhouette weight per sample
  float w_depth = 0.3f;                   // seen-past-the-surface weight
  float w_tip = 20.0f;                    // a body end toward its depth end
  float w_far = 0.3f;                     // unexplained points draw limbs
  float far_gate = 0.40f, far_scale = 0.15f;
  float w_cue = 1e-3f;                    // colour front/back cue (tracker)
  const TipTarget *tips = nullptr;        // (borrowed for the call)
  int ntips = 0;
  float w_temporal = 0.02f;               // motion prior per dof
  float w_rest = 0.5f;                    // rest prior on small joints
  float damping = 1e-3f;
  bool learn_lengths = false;             // bone lengths join the fit
  float w_length = 2000.0f;               // their prior toward the estimate
};

struct FitStats {
  float energy = 0;        // normalised energy (data + silhouette + rest)
  float residual_m = 0;    // robust mean |distance| of inlier points
  int inliers = 0;
  int sil_violations = 0;  // axis samples in free space
  int prim_points[kMaxPrims] = {};  // points near each capsule's surface,
  float prim_dist[kMaxPrims] = {};  // their mean distance to its axis
};

class Fitter {
 public:
  void Init(const Body *body) { body_ = body; }
  // Refine *pose from its current value against the scene's actor points
  // `pts` (camera frame). `pred` is the motion prediction. With
  // p.learn_lengths, *shape's bone lengths are refined too.
  void Fit(const Scene &scene, const Vec3 *pts, int npts, const Pose &pred,
           const FitParams &p, Pose *pose, Shape *shape, FitStats *st);
  // The energy of a pose without changing it (hypothesis comparison).
  float Energy(const Scene &scene, const Vec3 *pts, int npts,
               const Pose &pose, const Shape &shape, const FitParams &p,
               FitStats *st);

 private:
  float Pass(const Scene &scene, const Vec3 *pts, int npts, const Pose &pred,
             const FitParams &p, const Pose &pose, const Shape &shape,
             float gate, float scale, bool build, FitStats *st);

  template <int M>
  bool Solve(float damping, float *dx);

  const Body *body_ = nullptr;
  Kinematics kin_;
  Prim prims_[kMaxPrims];
  int nprims_ = 0;
  // normal equations: pose dofs, then (while learning) bone-length groups
  double H_[kNumParams][kNumParams];
  double g_[kNumParams];
  float len_start_[SKELETON_MAX_BONES] = {};  // lengths when Fit() began
};

}  // namespace track
}  // namespace mocap

#endif  // MOCAP_TRACKER_FIT_H
