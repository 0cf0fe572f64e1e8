// calib.h - the paper's dynamic extrinsic calibration from skeletons.
//
// "For all the cameras oriented towards the face of the actor, we use the
// 3-space mapping of the joints with the confidence score greater than 2 and
// find the least squares solution to determine the transformation that maps
// one camera to the other ... if more than two cameras are used, they are
// mapped to one reference camera."
//
// The least-squares rigid transform is Kabsch/Umeyama without scale, solved
// from sufficient statistics (weights, centroids, 3x3 cross-covariance) so
// that a static rig can accumulate every frame's correspondences in fixed
// memory and refine its calibration over the whole take; a moving rig
// solves each frameset on its own. Poses of cameras that never share a
// frameset with the reference are chained through the strongest pairs.
//
// Eigen fixed-size types only: nothing here allocates. Internal C++ header.
#ifndef MOCAP_FUSION_CALIB_H
#define MOCAP_FUSION_CALIB_H

#include <Eigen/Core>

#include "../model/frame.h"
#include "score.h"

namespace mocap {

// Sufficient statistics of weighted correspondences p (camera a) -> q
// (camera b), enough to solve and to evaluate any rigid q = R p + t.
struct PairAccum {
  double w;
  Eigen::Vector3d sp, sq;   // weighted sums
  Eigen::Matrix3d spq;      // sum of w p q^T
  double spp, sqq;          // sums of w |p|^2, w |q|^2
  int frames;               // framesets that contributed
  void Reset();
  void Add(const Eigen::Vector3d &p, const Eigen::Vector3d &q, double w);
  void Merge(const PairAccum &o);
};

// Least-squares rigid transform q = R p + t from the statistics (Kabsch:
// SVD of the centred cross-covariance, with the reflection fix). Returns
// false when fewer than 3 points' worth of weight or a degenerate set.
bool SolveRigid(const PairAccum &a, Eigen::Matrix3d *r, Eigen::Vector3d *t);

// RMS of |q - (R p + t)| over the accumulated correspondences, metres.
double RigidRms(const PairAccum &a, const Eigen::Matrix3d &r,
                const Eigen::Vector3d &t);

// The values of enum fusion_calibration (fusion.h).
constexpr int kCalibFixed = 0, kCalibStatic = 1, kCalibMoving = 2;

struct CalibParams {
  int mode = kCalibStatic;
  int reference = 0;
  float min_score = 2.0f;   // "joints with the confidence score greater than 2"
  int min_joints = 6;       // per frameset and pair
  float frame_gate_m = 0.06f;  // a pair's frameset RMS above this is rejected
  int min_frames = 15;      // accumulated framesets before a pair is trusted
  // Static: once a pair is trusted, a joint further than prior_gate x the
  // pair's RMS residual (at least 5 cm) from its solution is not used. 0 =
  // off. Measured on walk over 10 seeds (docs/fusion.md): the worst camera
  // 2.7 cm from the truth with it, 3.7 cm without.
  float prior_gate = 2.0f;
  // Beyond the paper (issue 12): any pair of cameras that both track the
  // person is calibrated, faces or not; a frameset where one of a pair's
  // skeletons fits the other better with left and right exchanged (a Kinect
  // seeing the back) is left out; a consensus over the recent framesets
  // (RANSAC) keeps tracking failures out and notices a camera that moved.
  bool any_pair = true;
  float consensus_gate_m = 0.03f;  // a frameset agrees: its RMS under the
                                   // consensus at most this above its own
  int calibrated_frames = 15;      // agreeing framesets on a camera's link
  float stable_m = 0.02f;          // the pose moved less over kStableSpan
  float stable_deg = 1.0f;
};

// How far a camera's calibration has come (issue 12; in MOCAP_CALIBRATION
// and status).
enum CalibState {
  kCalUncalibrated = 0,  // no link to the reference: its joints are unused
  kCalConverging = 1,    // linked, but not yet on enough agreeing framesets
  kCalCalibrated = 2,
  kCalDrifted = 3,       // was calibrated; its framesets now disagree (the
                         // camera was moved): being solved again
};

// The calibration of the rig: world-from-camera poses and how they came.
class Calibrator {
 public:
  void Init(const CalibParams &p, int ncameras);
  void SetGiven(int cam, const Eigen::Matrix3d &r, const Eigen::Vector3d &t);
  // One frameset: cam_ok[c] = present and usable (front-facing, or with
  // any_pair any camera whose skeleton tracks the body); skel[c] in camera
  // c's frame; s1[c] the Eq. 1 terms. Updates the poses by the mode's rule.
  // anchor[c] (null: every camera): known to see the actor's front; a pair
  // is solved only when one of its cameras is.
  void Update(const uint8_t *cam_ok, const skeleton *const *skel,
              const JointTerms (*s1)[SKELETON_MAX_JOINTS], int njoints,
              const uint8_t *anchor = nullptr);
  // Where the rig's solved poses sit in the world: the reference camera's
  // pose (world from camera). Without given poses the reference camera's
  // own frame is the rig's; fusion.cpp estimates the world frame (floor,
  // capture centre) and places the rig with this. No effect on given poses.
  void SetReferencePose(const Eigen::Matrix3d &r, const Eigen::Vector3d &t);
  bool HasGiven() const;
  bool Known(int c) const { return known_[c]; }
  const Eigen::Matrix3d &R(int c) const { return r_[c]; }
  const Eigen::Vector3d &T(int c) const { return t_[c]; }
  float Residual(int c) const { return residual_[c]; }
  int JointsUsed(int c) const { return used_[c]; }
  bool Given(int c) const { return given_[c]; }
  int State(int c) const { return state_[c]; }
  // Framesets agreeing on camera c's weakest link to the reference.
  int Frames(int c) const { return frames_[c]; }
  // Pair statistics of cameras a < b (for tests and reports).
  const PairAccum &Pair(int a, int b) const { return acc_[a][b]; }
  int Solves() const { return solves_; }
  // Framesets left out because one skeleton was mirrored, over all pairs.
  long Mirrored() const { return mirrored_; }

 private:
  static constexpr int kRing = 48;        // recent framesets per pair
  static constexpr int kStableSpan = 30;  // framesets of pose history
  struct Ring {
    PairAccum fs[kRing];
    float rms[kRing];      // each frameset's own fit
    int n, head, since;
    bool has;              // a consensus
    Eigen::Matrix3d r;     // ... q_b = r p_a + t
    Eigen::Vector3d t;
    int drift_votes;
    int64_t drift_seen;  // the last update it disagreed on, 20 in a row
  };
  void Chain(const PairAccum (*acc)[MOCAP_MAX_CAMERAS], int min_frames,
             bool keep_given);
  void Consensus(int a, int b);
  void MarkDrifted(int a, int b);
  void UpdateStates();
  CalibParams p_;
  int n_ = 0;
  int solves_ = 0;
  long mirrored_ = 0;
  int64_t updates_ = 0;
  bool known_[MOCAP_MAX_CAMERAS];
  bool given_[MOCAP_MAX_CAMERAS];
  int state_[MOCAP_MAX_CAMERAS];
  int frames_[MOCAP_MAX_CAMERAS];
  int drifted_until_[MOCAP_MAX_CAMERAS];
  int parent_[MOCAP_MAX_CAMERAS];  // spanning tree: the camera linked to
  Eigen::Matrix3d r_[MOCAP_MAX_CAMERAS];
  Eigen::Vector3d t_[MOCAP_MAX_CAMERAS];
  Eigen::Matrix3d ref_r_;          // the reference's pose without a given one
  Eigen::Vector3d ref_t_;
  Eigen::Matrix3d given_r_[MOCAP_MAX_CAMERAS];
  Eigen::Vector3d given_t_[MOCAP_MAX_CAMERAS];
  float residual_[MOCAP_MAX_CAMERAS];
  int used_[MOCAP_MAX_CAMERAS];
  // pose history (relative to the reference) for the stability check
  Eigen::Vector3d hist_t_[MOCAP_MAX_CAMERAS][kStableSpan];
  Eigen::Matrix3d hist_r_[MOCAP_MAX_CAMERAS][kStableSpan];
  int hist_n_ = 0;
  PairAccum acc_[MOCAP_MAX_CAMERAS][MOCAP_MAX_CAMERAS];    // static: all frames
  PairAccum frame_[MOCAP_MAX_CAMERAS][MOCAP_MAX_CAMERAS];  // this frameset
  Ring ring_[MOCAP_MAX_CAMERAS][MOCAP_MAX_CAMERAS];
};

}  // namespace mocap

#endif  // MOCAP_FUSION_CALIB_H
