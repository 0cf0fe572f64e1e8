// front.h - which cameras does the actor face? (the paper's step 5)
//
// "we use one of the standard face detection methods (Viola and Jones,
// 2001) over the RGB data to determine the front-facing actors. We use two
// profiles, one for the frontal face and one for the profile face." Here:
// the frontal cascade, then the profile cascade on the image and on its
// mirror (the profile model knows one direction only), searched in a region
// around the head joint projected into the colour image and sized from the
// head's depth, resampled to a fixed size so every call costs about the
// same (full frames cost 200 ms, docs/facts.md). The profile cascades run only
// when the frontal one finds nothing.
//
// The Discussion's sanity checks live in FrontTrack:
//  - a face whose size is implausible for the head's depth is discarded;
//  - a short gap in detection is bridged from the frames before it (live:
//    look-back only; fusion.cpp keeps an optional small look-ahead);
//  - the root joint's normal of the previous frame keeps a camera that was
//    faced from flipping to back-facing in one frame ("it is unlikely that
//    the actor was rotated by 90 degrees in a single frame"), and likewise
//    rejects a "face" in a camera the actor's body turns away from.
// Beyond the paper, CrossViewFront judges cameras without colour from the
// left/right consistency of their skeletons in the world.
//
// FaceDetector::Load allocates (OpenCV models, fixed-size image buffers) and
// turns OpenCV's own thread pool off (cv::setNumThreads(0)): on 2 shared
// cores its workers cost 3x the wall time of the work for regions this
// small. Detect* call OpenCV's detectMultiScale, which allocates on every
// call (through operator new); DetectRoi runs inside an ArenaScope, so
// those allocations come from a bounded arena allocated at Load, never
// from the heap (arena.h; tests/fusion/test_noalloc.cpp counts both).
// DetectFull (the benchmark's baseline) allocates on the heap. Internal
// C++ header.
#ifndef MOCAP_FUSION_FRONT_H
#define MOCAP_FUSION_FRONT_H

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "../model/frame.h"

namespace mocap {

struct FaceHit {
  int kind;          // enum face_hint: FACE_NONE / FRONTAL / PROFILE
  float x, y, w, h;  // box in the colour image, pixels (kind != NONE)
  int rejected;      // boxes discarded by the size check
  int cascades;      // cascade runs spent
};

// Sizes measured on the simulator's face (docs/fusion.md, "Face test"): the
// cascades' boxes are 0.75-0.9 x 16 cm, i.e. about 13 cm for a face of an
// adult; the search region is a bit wider than a head, and is resampled so
// that an expected face is face_px wide, well above the cascades' 20-24 px
// windows (smaller faces are missed) but small enough that one cascade run
// costs about 1 ms (the cost grows with the square of the region's side).
struct FaceParams {
  float face_m = 0.13f;    // width of a face box the size check expects
  float size_lo = 0.70f;   // accepted width: [lo, hi] x the expected width
  float size_hi = 1.50f;   // (also the cascades' min/max search size)
  float roi_m = 0.22f;     // side of the search region around the head
  int face_px = 40;        // an expected face becomes face_px wide
  int min_neighbors = 3;
  size_t arena_bytes = 512 << 10;  // 0: OpenCV allocates on the heap
  // The frontal model: haarcascade_frontalface_alt2 finds the simulator's
  // (and messi5's) face at 40 px in 98 % of frontal views where
  // haarcascade_frontalface_default finds 2 % (measured, docs/fusion.md).
  const char *frontal_file = "haarcascade_frontalface_alt2.xml";
  const char *profile_file = "haarcascade_profileface.xml";
  int roi_px() const {
    return static_cast<int>(roi_m / face_m * static_cast<float>(face_px) + 0.5f);
  }
};

class FaceDetector {
 public:
  FaceDetector();
  ~FaceDetector();
  FaceDetector(const FaceDetector &) = delete;
  FaceDetector &operator=(const FaceDetector &) = delete;
  // Load the frontal and profile Haar cascades from dir. False with err.
  bool Load(const char *dir, const FaceParams &p, char *err, size_t errlen);
  // Search around the head joint (camera frame, metres) of f's skeleton.
  // f must carry colour. Returns the hit kind.
  int DetectRoi(const camera_frame &f, const float head[3], FaceHit *hit);
  // The paper's way: the whole colour image (the benchmark's baselines).
  // With head (not null) the cascades search only faces of the size the
  // head's depth implies (the size check's bounds); every_cascade runs the
  // frontal and both profile searches every time, else the profiles only
  // when the frontal one finds nothing.
  int DetectFull(const camera_frame &f, const float *head, FaceHit *hit,
                 bool every_cascade = true);
  // What DetectRoi's arena (arena.h) served: bytes, high-water, blocks,
  // requests that went to the heap, blocks in use now.
  struct ArenaStatsOut {
    size_t bytes, high;
    long allocs, overflows, live;
  };
  bool GetArenaStats(ArenaStatsOut *out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct FrontParams {
  int gap_max = 8;          // frames of missing face bridged
  float keep_cos = 0.34f;   // bridge only while n_root . v > this (70 deg)
  float away_cos = -0.17f;  // n_root . v below this (100 deg): not front
  float enter_cos = 0.707f; // no new evidence: front if n_root . v > this
};

// Per camera memory of the front decision.
struct FrontTrack {
  int front;      // last decision
  int gap;        // frames since the last face (or positive evidence)
  int64_t last_face_frame;
  void Reset() {
    front = 0;
    gap = 1 << 20;
    last_face_frame = -1;
  }
};

// One frame's decision for one camera. evidence: 1 face found, 0 searched
// and none found, -2 not searched this frame (the detector's budget went to
// other cameras), -1 no evidence at all (no colour, no hint). root_ok: root_dot is n_root(t-1) . v_c (unit view
// vector from the root joint to camera c). ahead: -1 live (look-back only),
// else 1 if a face is found within the look-ahead frames, 0 if not: a gap is
// then bridged only when the face comes back ("we look at the frames before
// and after the missing frames").
int FrontDecide(FrontTrack *t, int evidence, bool root_ok, float root_dot,
                int ahead, int64_t frame, const FrontParams &p);

// Beyond the paper: the actor's forward direction claimed by a skeleton
// (left-minus-right across shoulders and hips, crossed with world up), in
// the world frame. False when the joints are missing.
bool SkeletonForward(const skeleton_layout *lay, const Eigen::Vector3f *world,
                     const skeleton &s, Eigen::Vector3f *fwd);

// Beyond the paper: which way the feet point, seen by one camera, as the
// cosine between the feet's direction (ankle to foot, across the body's up
// axis) and the direction from the body to the camera, in the camera's
// frame. Feet point forward whatever labels a tracker gives them, so a
// sensor skeleton fitted to the actor's back (mirrored, claiming to face
// the camera like every Kinect skeleton) shows its feet pointing away:
// > 0 faced, < 0 from behind, near 0 in profile. feet[side] = {ankle,
// foot}. False without a tracked ankle-foot pair of plausible length.
bool FeetFacingCos(const skeleton_layout *lay, const int (*feet)[2],
                   const skeleton &s, float *cosv);

// Beyond the paper: cross-view left/right consistency. A Kinect always
// claims the actor faces it; the cameras actually faced agree on one forward
// direction, the mirrored ones each claim a different reflection of it. The
// largest group of agreeing cameras (ties: nearest the previous forward)
// is front -- unless the feet say otherwise: the cameras behind the actor
// agree with each other as well as those in front, and a group of them can
// be the larger one. feet (may be null): the feet's forward in the world,
// from every posed camera (labels do not change where the feet point), a
// unit vector; the group it agrees with is front. fwd[c]/has[c]: each
// camera's claimed forward; prev may be null. Writes front[c] for cameras
// with has[c], and the agreed forward.
void CrossViewFront(const Eigen::Vector3f *fwd, const uint8_t *has, int n,
                    const Eigen::Vector3f *prev, const Eigen::Vector3f *feet,
                    uint8_t *front, Eigen::Vector3f *agreed);

}  // namespace mocap

#endif  // MOCAP_FUSION_FRONT_H
