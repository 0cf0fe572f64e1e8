// front.cpp - front-facing cameras: ROI face detection and the Discussion's
// sanity checks (see front.h).
#include "front.h"

#include "arena.h"

#include <cmath>
#include <cstdio>
#include <Eigen/Geometry>
// OpenCV's headers do not build under our warning flags.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wcast-qual"
#pragma GCC diagnostic ignored "-Wshadow"
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>
#pragma GCC diagnostic pop
#include <vector>

namespace mocap {

struct FaceDetector::Impl {
  // First, so destroyed last: the cascades may hold blocks of it.
  Arena arena;      // what detectMultiScale & co. allocate (arena.h)
  cv::CascadeClassifier frontal, profile;
  FaceParams p;
  int side = 0;     // canvas side, pixels (FaceParams::roi_px)
  cv::Mat canvas;   // side x side grey, the resampled search region
  cv::Mat grey;     // the region in the colour image, grey
  cv::Mat mirror;
  std::vector<cv::Rect> boxes;
  cv::Mat full_grey, full_mirror;  // full-frame baseline only
};

FaceDetector::FaceDetector() : impl_(new Impl) {}
FaceDetector::~FaceDetector() = default;

bool FaceDetector::Load(const char *dir, const FaceParams &p, char *err,
                        size_t errlen) {
  char path[512];
  impl_->p = p;
  std::snprintf(path, sizeof(path), "%s/%s", dir, p.frontal_file);
  if (!impl_->frontal.load(path)) {
    std::snprintf(err, errlen, "%s: cannot load the frontal face cascade "
                  "(expected opencv-data's haarcascades)", path);
    return false;
  }
  std::snprintf(path, sizeof(path), "%s/%s", dir, p.profile_file);
  if (!impl_->profile.load(path)) {
    std::snprintf(err, errlen, "%s: cannot load the profile face cascade "
                  "(expected opencv-data's haarcascades)", path);
    return false;
  }
  // OpenCV's thread pool on regions this small costs more than the work
  // (measured: 160 ms wall for 55 ms CPU per frameset with it on).
  cv::setNumThreads(0);
  impl_->side = p.roi_px();
  impl_->canvas.create(impl_->side, impl_->side, CV_8UC1);
  impl_->mirror.create(impl_->side, impl_->side, CV_8UC1);
  // The region is square and clipped to the image: at most H x H.
  impl_->grey.create(MOCAP_MAX_HEIGHT, MOCAP_MAX_HEIGHT, CV_8UC1);
  impl_->boxes.reserve(64);
  if (p.arena_bytes && !impl_->arena.Init(p.arena_bytes)) {
    std::snprintf(err, errlen, "face test: cannot allocate its %zu-byte "
                  "arena", p.arena_bytes);
    return false;
  }
  // Warm-up, on the heap: the first run of a cascade allocates what
  // OpenCV then keeps (the classifier's scale buffers, per-thread data);
  // on the fixed-size canvas and its widest range of sizes, so that the
  // runs of DetectRoi only allocate what they give back (arena.h).
  impl_->canvas.setTo(cv::Scalar(128));
  std::vector<cv::Rect> none;
  for (cv::CascadeClassifier *c : {&impl_->frontal, &impl_->profile})
    c->detectMultiScale(impl_->canvas, none, 1.1, p.min_neighbors, 0,
                        cv::Size(20, 20), cv::Size(impl_->side, impl_->side));
  return true;
}

bool FaceDetector::GetArenaStats(ArenaStatsOut *out) const {
  const Arena::Stats s = impl_->arena.GetStats();
  *out = ArenaStatsOut{s.bytes, s.high, s.allocs, s.overflows, s.live};
  return true;
}

// Run one cascade over faces lo..hi px wide; keep the best box whose width
// is within [lo, hi] (the size sanity check).
static bool RunCascade(cv::CascadeClassifier &c, const cv::Mat &img,
                       std::vector<cv::Rect> &boxes, const FaceParams &p,
                       float lo, float hi, cv::Rect *best, int *rejected) {
  int minw = static_cast<int>(lo);
  if (minw < 20) minw = 20;
  int maxw = static_cast<int>(hi + 1.0f);
  if (maxw <= minw) maxw = minw + 1;
  boxes.clear();
  c.detectMultiScale(img, boxes, 1.1, p.min_neighbors, 0,
                     cv::Size(minw, minw), cv::Size(maxw, maxw));
  bool found = false;
  for (const cv::Rect &r : boxes) {
    if (r.width < lo || r.width > hi) {
      (*rejected)++;
      continue;
    }
    if (!found || r.area() > best->area()) *best = r;
    found = true;
  }
  return found;
}

int FaceDetector::DetectRoi(const camera_frame &f, const float head[3],
                            FaceHit *hit) {
  Impl &m = *impl_;
  const FaceParams &p = m.p;
  // OpenCV's allocations below come from the arena, not the heap; the
  // boxes too (OpenCV replaces a vector's buffer).
  ArenaScope scope(&m.arena);
  std::vector<cv::Rect> boxes;
  *hit = FaceHit{FACE_NONE, 0, 0, 0, 0, 0, 0};
  float u, v;
  if (!f.colour || camera_project(&f.k, head, &u, &v) < 0) return FACE_NONE;
  const float z = head[2];
  if (!(z > 0.3f)) return FACE_NONE;
  // Region around the head, sized from its depth: roi_m metres across,
  // resampled to m.side pixels so that a face of face_m metres at the
  // head's depth is face_px wide, whatever the distance or resolution.
  const float side = f.k.fx * p.roi_m / z;  // image pixels
  if (side < 8.0f) return FACE_NONE;
  const float scale = static_cast<float>(m.side) / side;  // canvas / image
  const float x0 = u - side * 0.5f, y0 = v - side * 0.5f;
  cv::Rect want(static_cast<int>(std::floor(x0)),
                static_cast<int>(std::floor(y0)),
                static_cast<int>(side + 0.5f), static_cast<int>(side + 0.5f));
  cv::Rect have = want & cv::Rect(0, 0, f.k.width, f.k.height);
  if (have.width < 4 || have.height < 4) return FACE_NONE;
  cv::Rect dst(static_cast<int>((have.x - want.x) * scale),
               static_cast<int>((have.y - want.y) * scale),
               static_cast<int>(have.width * scale + 0.5f),
               static_cast<int>(have.height * scale + 0.5f));
  dst &= cv::Rect(0, 0, m.side, m.side);
  if (dst.width < 4 || dst.height < 4) return FACE_NONE;
  cv::Mat colour(f.k.height, f.k.width, CV_8UC3,
                 const_cast<uint8_t *>(f.colour));
  // Grey first, at the image's own size, into a buffer sized at Load.
  if (have.width > m.grey.cols || have.height > m.grey.rows) return FACE_NONE;
  cv::Mat g = m.grey(cv::Rect(0, 0, have.width, have.height));
  cv::cvtColor(colour(have), g, cv::COLOR_RGB2GRAY);
  m.canvas.setTo(cv::Scalar(128));
  cv::Mat sub = m.canvas(dst);
  cv::resize(g, sub, sub.size(), 0, 0, cv::INTER_LINEAR);
  cv::equalizeHist(m.canvas, m.canvas);
  // Sanity check: a face of face_m metres at the head's depth; boxes much
  // smaller or larger are not this head's face.
  const float expect = p.face_m * f.k.fx / z * scale;
  const float lo = p.size_lo * expect, hi = p.size_hi * expect;
  cv::Rect best;
  int kind = FACE_NONE;
  bool mirrored = false;
  hit->cascades = 1;
  if (RunCascade(m.frontal, m.canvas, boxes, p, lo, hi, &best,
                 &hit->rejected)) {
    kind = FACE_FRONTAL;
  } else {
    // Frontal first; the profile model only when it fails.
    hit->cascades++;
    if (RunCascade(m.profile, m.canvas, boxes, p, lo, hi, &best,
                   &hit->rejected)) {
      kind = FACE_PROFILE;
    } else {
      // The profile model looks one way: mirror for the other direction.
      hit->cascades++;
      cv::flip(m.canvas, m.mirror, 1);
      if (RunCascade(m.profile, m.mirror, boxes, p, lo, hi, &best,
                     &hit->rejected)) {
        kind = FACE_PROFILE;
        mirrored = true;
      }
    }
  }
  if (kind == FACE_NONE) return FACE_NONE;
  float bx = mirrored ? m.side - best.x - best.width : best.x;
  hit->kind = kind;
  hit->x = want.x + bx / scale;
  hit->y = want.y + best.y / scale;
  hit->w = best.width / scale;
  hit->h = best.height / scale;
  return kind;
}

int FaceDetector::DetectFull(const camera_frame &f, const float *head,
                             FaceHit *hit, bool every_cascade) {
  Impl &m = *impl_;
  const FaceParams &p = m.p;
  *hit = FaceHit{FACE_NONE, 0, 0, 0, 0, 0, 0};
  if (!f.colour) return FACE_NONE;
  cv::Mat colour(f.k.height, f.k.width, CV_8UC3,
                 const_cast<uint8_t *>(f.colour));
  cv::cvtColor(colour, m.full_grey, cv::COLOR_RGB2GRAY);
  cv::equalizeHist(m.full_grey, m.full_grey);
  float lo = 20.0f, hi = static_cast<float>(f.k.height);
  if (head && head[2] > 0.3f) {
    float e = p.face_m * f.k.fx / head[2];
    lo = p.size_lo * e;
    hi = p.size_hi * e;
  }
  cv::Rect best;
  int kind = FACE_NONE;
  cv::Mat &mirror = m.full_mirror;
  hit->cascades = 1;
  bool fr = RunCascade(m.frontal, m.full_grey, m.boxes, p, lo, hi, &best,
                       &hit->rejected);
  cv::Rect pb, mb;
  bool pr = false, mr = false;
  if (every_cascade || !fr) {
    hit->cascades++;
    pr = RunCascade(m.profile, m.full_grey, m.boxes, p, lo, hi, &pb,
                    &hit->rejected);
  }
  if (every_cascade || (!fr && !pr)) {
    hit->cascades++;
    cv::flip(m.full_grey, mirror, 1);
    mr = RunCascade(m.profile, mirror, m.boxes, p, lo, hi, &mb,
                    &hit->rejected);
  }
  if (fr) {
    kind = FACE_FRONTAL;
  } else if (pr) {
    kind = FACE_PROFILE;
    best = pb;
  } else if (mr) {
    kind = FACE_PROFILE;
    best = mb;
    best.x = f.k.width - mb.x - mb.width;
  }
  if (kind == FACE_NONE) return FACE_NONE;
  hit->kind = kind;
  hit->x = static_cast<float>(best.x);
  hit->y = static_cast<float>(best.y);
  hit->w = static_cast<float>(best.width);
  hit->h = static_cast<float>(best.height);
  return kind;
}

int FrontDecide(FrontTrack *t, int evidence, bool root_ok, float root_dot,
                int ahead, int64_t frame, const FrontParams &p) {
  int front;
  if (evidence == 1) {
    // A face where the body turned away from the camera a frame ago is a
    // false positive (a face-like patch on the back of the head or behind).
    front = !(root_ok && root_dot < p.away_cos && !t->front);
  } else if (evidence == 0) {
    // Gap bridging, look-back: keep a faced camera for up to gap_max frames
    // unless the root normal says the body has turned (n . v below 70 deg),
    // "it is unlikely that the actor was rotated by 90 degrees in a single
    // frame".
    front = t->front && t->gap < p.gap_max && ahead != 0 &&
            (!root_ok || root_dot > p.keep_cos);
  } else if (evidence == -2) {
    // Not searched this frame (the detector's budget went elsewhere):
    // nothing new from the face test, and not a miss either (the gap counts
    // searches that found nothing). Keep the decision while the root normal
    // agrees, and take a camera the body squarely faces (within 45 deg)
    // until the detector's next look at it says otherwise.
    if (root_ok)
      front = (t->front && root_dot > p.keep_cos) || root_dot > p.enter_cos;
    else
      front = t->front;
    t->front = front;
    return front;
  } else {
    // No evidence (no colour, no hint): the root normal alone.
    front = root_ok ? root_dot > p.keep_cos : t->front;
  }
  if (evidence == 1 && front) {
    t->gap = 0;
    t->last_face_frame = frame;
  } else {
    t->gap++;
  }
  t->front = front;
  return front;
}

bool SkeletonForward(const skeleton_layout *lay, const Eigen::Vector3f *world,
                     const skeleton &s, Eigen::Vector3f *fwd) {
  Eigen::Vector3f lr = Eigen::Vector3f::Zero();
  int pairs = 0;
  const int l[2] = {lay->shoulder_left, lay->hip_left};
  const int r[2] = {lay->shoulder_right, lay->hip_right};
  for (int i = 0; i < 2; i++) {
    if (s.joint[l[i]].state == JOINT_NOT_TRACKED ||
        s.joint[r[i]].state == JOINT_NOT_TRACKED)
      continue;
    lr += world[l[i]] - world[r[i]];
    pairs++;
  }
  if (!pairs) return false;
  // Forward = (left - right) x up, in the horizontal plane (y up).
  Eigen::Vector3f f = lr.cross(Eigen::Vector3f::UnitY());
  f.y() = 0.0f;
  float n = f.norm();
  if (!(n > 1e-4f)) return false;
  *fwd = f / n;
  return true;
}

bool FeetFacingCos(const skeleton_layout *lay, const int (*feet)[2],
                   const skeleton &s, float *cosv) {
  auto p = [&](int j) {
    return Eigen::Vector3f(s.joint[j].pos[0], s.joint[j].pos[1],
                           s.joint[j].pos[2]);
  };
  auto tracked = [&](int j) {
    return j >= 0 && s.joint[j].state == JOINT_TRACKED;
  };
  const int top = tracked(lay->neck) ? lay->neck : lay->spine;
  if (!tracked(lay->root) || !tracked(top)) return false;
  Eigen::Vector3f up = p(top) - p(lay->root);
  if (!(up.norm() > 0.05f)) return false;
  up.normalize();
  Eigen::Vector3f dir = Eigen::Vector3f::Zero();
  int sides = 0;
  for (int sd = 0; sd < 2; sd++) {
    if (!tracked(feet[sd][0]) || !tracked(feet[sd][1])) continue;
    Eigen::Vector3f d = p(feet[sd][1]) - p(feet[sd][0]);
    d -= d.dot(up) * up;
    // an ankle-foot bone is 5-25 cm; a tracking failure's jump is not
    const float len = d.norm();
    if (len < 0.03f || len > 0.35f) continue;
    dir += d / len;
    sides++;
  }
  if (!sides) return false;
  Eigen::Vector3f to = -p(lay->root);
  to -= to.dot(up) * up;
  if (!(dir.norm() > 0.5f) || !(to.norm() > 1e-3f)) return false;  // feet disagree
  *cosv = dir.normalized().dot(to.normalized());
  return true;
}

void CrossViewFront(const Eigen::Vector3f *fwd, const uint8_t *has, int n,
                    const Eigen::Vector3f *prev, const Eigen::Vector3f *feet,
                    uint8_t *front, Eigen::Vector3f *agreed) {
  const float agree_cos = 0.707f;  // within 45 degrees
  int best = -1;
  float best_prev = -2.0f, best_score = -1e9f;
  for (int c = 0; c < n; c++) {
    if (!has[c]) continue;
    int count = 0;
    for (int k = 0; k < n; k++)
      if (has[k] && fwd[c].dot(fwd[k]) > agree_cos) count++;
    float pd = prev ? fwd[c].dot(*prev) : 0.0f;
    // The feet outvote the group's size (a group outnumbers the other by
    // at most a camera or two); without them, the larger group.
    const float score = count + (feet ? 4.0f * fwd[c].dot(*feet) : 0.0f);
    if (score > best_score || (score == best_score && pd > best_prev)) {
      best = c;
      best_prev = pd;
      best_score = score;
    }
  }
  Eigen::Vector3f mean = Eigen::Vector3f::Zero();
  for (int c = 0; c < n; c++) {
    if (!has[c]) continue;
    front[c] = best >= 0 && fwd[best].dot(fwd[c]) > agree_cos;
    if (front[c]) mean += fwd[c];
  }
  if (best >= 0 && mean.norm() > 1e-6f) *agreed = mean.normalized();
}

}  // namespace mocap
