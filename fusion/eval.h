// eval.h - the paper's two validations and, with ground truth, three more.
//
//  - Bone-length variation (after Yeung et al. 2013, the paper's Table 1 and
//    Fig. 6): |mean bone length - ideal| per bone for each camera (over the
//    frames it was judged front-facing, as the paper compares "the
//    front-facing cameras at each frame") and for the unified skeleton; the
//    mean absolute deviation beside it.
//  - Bounding-box overlap: a box per bone, sized at the first frame and
//    oriented along the bone; xi_t = unique cloud points inside any box /
//    points of the (actor's) cloud, per frame, for the unified skeleton and
//    each front camera (xi_r is their mean).
//  - With ground truth: MPJPE per joint and overall for each camera and the
//    unified skeleton; frames whose unified left and right are swapped; how
//    often each camera was judged front/back correctly.
//
// Offline code: it allocates freely (std::vector), never in fusion_step.
// Internal C++ header, used by tools/mocap_eval.cpp and tests/fusion.
#ifndef MOCAP_FUSION_EVAL_H
#define MOCAP_FUSION_EVAL_H

#include <cstdio>
#include <string>
#include <vector>

#include "../model/frame.h"
#include "normals.h"

namespace mocap {

struct EvalFrame {
  int64_t frame = 0;
  bool have_truth = false;
  skeleton truth;                      // world frame
  unified_skeleton uni;                // world frame
  int ncams = 0;
  uint8_t present[MOCAP_MAX_CAMERAS] = {};
  skeleton cam[MOCAP_MAX_CAMERAS];     // each camera's skeleton, WORLD frame
  uint8_t judged_front[MOCAP_MAX_CAMERAS] = {};
  float facing_deg[MOCAP_MAX_CAMERAS]; // truth: angle actor-forward to camera
                                       // (0 = faces it), < 0 unknown
  const float *cloud = nullptr;        // world xyz of the actor's region
  int npoints = 0;
};

struct EvalOptions {
  float front_deg = 80.0f;  // facing below this: the camera should be front
  float back_deg = 100.0f;  // facing above this: it should be back
  int cloud_stride = 1;     // use every n-th cloud point for xi
  // Boxes (the paper sizes them by hand at the first frame): from the data
  // of the first size_frames framesets with a cloud, each bone's box
  // half-width is the size_pct percentile of the distances from the bone's
  // axis of the cloud points nearest that bone, clamped to [0.03, 0.20] m.
  // The median is the limb's radius as the depth sees it (the surface of a
  // limb lies at its radius from the axis), the box the paper draws tight
  // round the limb (Fig. 7). Looser boxes saturate the measure: at the 90th
  // percentile even noisy skeletons hold 95-97 % of the cloud and the
  // truth 99 % (docs/fusion.md). The skeleton the boxes are sized on is
  // the ground truth when the recording has it, else the unified one, so
  // that on the simulator the boxes do not depend on the fusion settings.
  // size_frames = 0: fixed adult segment radii by bone name.
  int size_frames = 10;
  float size_pct = 0.50f;
};

class Evaluator {
 public:
  // ideal: bone lengths (layout order); null = the truth's first frame.
  bool Init(int layout, int ncams, const float *ideal, const EvalOptions &o);
  void Add(const EvalFrame &f);

  int nsources() const { return ncams_ + 1; }  // cameras, then unified
  int unified() const { return ncams_; }
  int frames() const { return frames_; }
  const skeleton_layout *layout() const { return lay_; }
  float ideal(int b) const { return ideal_[b]; }
  // |mean - ideal| and mean |len - ideal| of bone b for source s; NaN when
  // the source never had that bone.
  float BoneDev(int s, int b) const;
  float BoneAbsDev(int s, int b) const;
  // Paired: mean |len - ideal| of bone b over the frames where camera c
  // has it (its front-facing frames), for the unified skeleton (*uni) and
  // for the camera (*cam) over those same frames. False when there are
  // none. Unpaired, a camera front only in easy frames (facing it
  // squarely, slow limbs) can beat the unified skeleton's mean over all
  // frames without being better in any frame.
  bool BoneAbsDevPaired(int c, int b, float *uni, float *cam) const;
  int BoneCount(int s, int b) const { return static_cast<int>(bone_[s][b].n); }
  // Mean xi over frames: unified and the mean of front cameras (xi_r).
  double MeanXiUnified() const;
  double MeanXiFront() const;
  // Mean xi of the ground-truth skeleton over the same frames: the ceiling
  // of xi_t for this cloud and these boxes.
  double MeanXiTruth() const;
  // MPJPE in metres, overall (joint < 0) or one joint; front_only restricts
  // a camera to the frames it was judged front-facing.
  double Mpjpe(int s, int joint, bool front_only) const;
  int Swaps() const { return swaps_; }
  // How many framesets the unified skeleton lags the truth (issue 17): the
  // shift k within +-max_lag of the truth series that best matches the
  // unified one (least squared joint error of u(t) against truth(t - k)
  // over consecutive framesets: the peak of their cross-correlation, the
  // energy terms aside), refined to a fraction by a parabola through the
  // minimum and its neighbours. Positive: late. NaN without truth.
  double LagFrames(int max_lag = 5) const;
  // Framesets that had a depth cloud (xi needs one) and ground truth
  // (MPJPE, swaps and the front/back judgement need it).
  int DepthFrames() const { return depth_frames_; }
  int TruthFrames() const { return truth_frames_; }
  int SwapFrames() const { return swap_frames_; }
  // Front/back judgement: counts of frames that should be back (or front)
  // and of those judged so.
  int BackExpected(int c) const { return back_exp_[c]; }
  int BackCorrect(int c) const { return back_ok_[c]; }
  int FrontExpected(int c) const { return front_exp_[c]; }
  int FrontCorrect(int c) const { return front_ok_[c]; }

  void Report(FILE *out) const;
  // bones.csv, xi.csv, mpjpe.csv, front.csv into dir. False on I/O error.
  bool WriteCsv(const std::string &dir, std::string *err) const;
  // A Fig.-6-like plot, one panel per bone, PNG. False on error.
  bool Plot(const std::string &path, std::string *err) const;
  // The per-frame series behind mocap-eval --plot (tools/mocap_plot.py):
  // bone_series.csv (each source's bone lengths, empty where the source
  // had no front-facing bone), mpjpe_series.csv (each source's mean joint
  // error per frame, empty without truth), source_series.csv (the
  // unified joints' source camera, -1 not tracked) and track.csv (the
  // unified and the truth root on the floor). False on I/O error.
  bool WriteSeries(const std::string &dir, std::string *err) const;

 private:
  struct BoneAcc {
    double sum = 0, abs = 0;
    long n = 0;
  };
  struct JointAcc {
    double sum = 0, sum_front = 0;
    long n = 0, n_front = 0;
  };
  double Xi(const skeleton &s, const float *cloud, int n) const;
  void SizeSample(const skeleton &s, const float *cloud, int n);
  void SizeFinish();
  const skeleton_layout *lay_ = nullptr;
  int ncams_ = 0;
  EvalOptions o_;
  bool ideal_given_ = false, ideal_set_ = false;
  float ideal_[SKELETON_MAX_BONES] = {};
  float half_[SKELETON_MAX_BONES] = {};   // box half-widths
  bool sized_ = false;
  int size_seen_ = 0;
  std::vector<float> size_d_[SKELETON_MAX_BONES];  // axis distances
 public:
  float BoxHalf(int b) const { return half_[b]; }
 private:
  int frames_ = 0;
  std::vector<BoneAcc> bone_[MOCAP_MAX_CAMERAS + 1];
  std::vector<JointAcc> joint_[MOCAP_MAX_CAMERAS + 1];
  // Per frame series: bone lengths (NaN = absent) per source, and xi.
  std::vector<float> series_[MOCAP_MAX_CAMERAS + 1];
  std::vector<int64_t> frame_no_;
  std::vector<float> xi_uni_, xi_front_, xi_truth_;
  std::vector<float> mpjpe_frame_[MOCAP_MAX_CAMERAS + 1];
  std::vector<int8_t> source_;  // frames x joints
  std::vector<float> track_;    // frames x (uni x, z, truth x, z)
  std::vector<float> lag_u_, lag_g_;  // frames x joints x 3, NaN absent
  int depth_frames_ = 0, truth_frames_ = 0;
  std::vector<float> xi_cam_[MOCAP_MAX_CAMERAS];
  int swaps_ = 0, swap_frames_ = 0;
  int back_exp_[MOCAP_MAX_CAMERAS] = {}, back_ok_[MOCAP_MAX_CAMERAS] = {};
  int front_exp_[MOCAP_MAX_CAMERAS] = {}, front_ok_[MOCAP_MAX_CAMERAS] = {};
};

// Each frameset's evaluation data, kept until fusion outputs its unified
// skeleton: with look-ahead (face_lookahead + smooth_lookahead framesets)
// that is later, and the depth the cloud is built from is gone by then
// (sources reuse their buffers), so it is copied.
class EvalHold {
 public:
  struct Slot {
    int64_t frame = -1;
    EvalFrame f;                       // all but uni and cloud
    camera_frame cam[MOCAP_MAX_CAMERAS];  // depth pointing into `depth`
    std::vector<uint16_t> depth[MOCAP_MAX_CAMERAS];
    pose world[MOCAP_MAX_CAMERAS];     // the camera's pose in the world
  };
  // lag: framesets from input to output (0: none).
  void Init(int lag) { slot_.assign(static_cast<size_t>(lag) + 1, Slot()); next_ = 0; }
  // Keep frameset `frame`: f (judged_front filled later by Judge), the
  // present cameras' frames (depth copied, colour dropped) and poses.
  Slot &Hold(int64_t frame, const EvalFrame &f, const camera_frame *cams,
             const pose *world);
  // Camera c's front judgement of held frameset `frame` (the one fusion
  // processed last); nothing if it is not held.
  void Judge(int64_t frame, int c, bool front);
  Slot *Find(int64_t frame);
  // The depth views of a held frameset's front-judged cameras (the
  // paper's unified cloud). Returns the count.
  static int FrontViews(const Slot &s, DepthView *views);

 private:
  std::vector<Slot> slot_;
  size_t next_ = 0;
};

// True if the skeleton fits the truth better with left and right swapped
// (sum of lateral joint errors). Joints not tracked are ignored.
bool LeftRightSwapped(const skeleton_layout *lay, const skeleton &s,
                      const skeleton &truth);

}  // namespace mocap

#endif  // MOCAP_FUSION_EVAL_H
