// fusion.cpp - the C entry points of fusion.h and the paper's pipeline,
// one module per step of Fig. 2:
//
//   front.h    step 5: front-facing cameras (face test + sanity checks)
//   score.h    step 6: Eq. 1, primary joint confidence
//   calib.h    step 7: dynamic extrinsic calibration from Eq. 1 joints
//   cloud.h    step 4/7: depth to the unified world cloud (evaluation)
//   normals.h  step 8: a normal per joint from the unified cloud
//   select.h   steps 9-10: Eq. 2 and the best joint per joint type
//
// Everything the per-frame path needs is allocated in fusion_create(); the
// step itself allocates nothing except inside OpenCV's face detector (see
// docs/fusion.md). No exception leaves this file: every entry point is
// noexcept-by-construction (nothing below throws; allocations use nothrow).
#include "fusion.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>
#include <new>

#include <Eigen/Core>
#include <Eigen/LU>

#include "../util/num.h"
#include "calib.h"
#include "front.h"
#include "normals.h"
#include "score.h"
#include "select.h"
#include "smooth.h"

namespace {

using Eigen::Matrix3d;
using Eigen::Matrix3f;
using Eigen::Vector3d;
using Eigen::Vector3f;
using namespace mocap;

constexpr int kMaxLookahead = 8;
// Samples per bone the learned ideal lengths are refined with (LearnBones):
// about 17-35 s of one or two front cameras; 19 bones x 4 kB, at create.
constexpr int kLearnRefine = 1024;

// What the face test said about one camera in one frameset.
struct Evidence {
  int value;     // 1 face, 0 none, -1 nothing known
  int face;      // enum face_hint
  int cascades;
};

// A frameset kept for the look-ahead: the frames with their depth copied
// (colour is consumed by the face test on arrival).
struct Held {
  frameset fs;
  uint16_t *depth[MOCAP_MAX_CAMERAS];
  Evidence ev[MOCAP_MAX_CAMERAS];
};

struct Cam {
  FrontTrack track;
  ScoreHistory hist;
  JointTerms terms[SKELETON_MAX_JOINTS];
  float s2[SKELETON_MAX_JOINTS];
  Vector3f world[SKELETON_MAX_JOINTS];
  int last_face_value;  // rotation: the last detection's result
  int last_face_kind;
  int64_t last_face_frame;
};

double NowUs(clockid_t clk) {
  timespec ts;
  clock_gettime(clk, &ts);
  return ts.tv_sec * 1e6 + ts.tv_nsec * 1e-3;
}

}  // namespace

struct fusion {
  fusion_config cfg;
  const skeleton_layout *lay;
  int8_t parent_of[SKELETON_MAX_JOINTS];  // -1 for the root
  int8_t order[SKELETON_MAX_JOINTS];      // joints, every parent first
  ScoreParams sp;
  FrontParams fp;
  NormalParams np;
  SelectParams selp;
  CalibParams cp;
  Calibrator calib;
  std::unique_ptr<FaceDetector> det;
  Cam cam[MOCAP_MAX_CAMERAS];
  SelectState sel;
  FixedLagSmoother smoother;
  struct fusion_camera_report report[MOCAP_MAX_CAMERAS];
  // Ideal bone lengths (B term of Eq. 1): given, or learned as the median
  // of the front cameras' bones over the first learn_frames framesets, then
  // refined with every later sample until learn_cap per bone (LearnBones).
  float ideal[SKELETON_MAX_BONES];
  bool ideal_known;
  float *learn;          // [nbones][learn_cap], then 2 * learn_cap scratch
  int learn_cap;
  int learn_mirror[SKELETON_MAX_BONES];  // the other side's bone, or itself
  int learn_n[SKELETON_MAX_BONES];
  int learn_used[SKELETON_MAX_BONES];  // samples behind ideal[b]
  int learn_seen;
  int learn_next;        // next bone to refine (one per frameset)
  // The body's facing from the previous frameset (front.h's root normal).
  Vector3f root_n;
  Vector3f root_pos;
  bool root_ok;
  int root_age;          // framesets since root_n was measured
  Vector3f fwd;
  bool fwd_ok;
  // all_views: how far behind the joint a back view's sample sits along
  // its view ray (a Kinect fitting a body from behind puts the joints on
  // the back surface), learned against the front cameras' best samples.
  float back_depth[SKELETON_MAX_JOINTS];
  int back_depth_n[SKELETON_MAX_JOINTS];
  int rotate_next;
  // Look-ahead ring.
  Held *held;
  int nheld;
  int64_t steps;
  fusion_timing timing;
  bool timing_valid;
};

// ---------------------------------------------------------------- config

extern "C" void fusion_config_default(fusion_config *c, int ncameras,
                                      int layout) {
  std::memset(c, 0, sizeof(*c));
  c->ncameras = ncameras;
  c->layout = layout;
  c->sigma = 1.2f;
  c->rho = 2.0f;
  c->still_m = 0.005f;
  c->occlusion_m = 0.10f;
  c->learn_frames = 30;
  c->face_detection = 1;
  std::snprintf(c->cascade_dir, sizeof(c->cascade_dir), "%s",
                "/usr/share/opencv4/haarcascades");
  c->face_lookahead = 0;
  c->face_gap_max = 8;
  c->calibration = FUSION_CALIB_STATIC;
  c->reference_camera = 0;
  c->normals = 1;
  c->hysteresis = 0.0f;
  c->blend = 0;
  c->smoothing = 0.0f;
  c->coherence = 0.0f;
  c->relative_filter = 0;
  c->all_views = 0;
  c->smooth_lookahead = 0;
  c->normal_radius_m = 0.15f;
  c->face_rotate = 1;
  c->face_budget = 4;
  c->inferred_bones = 1;
  c->blend_margin = 0.5f;
  c->calib_min_score = 2.0f;
  c->timing = 0;
  c->face_keep_deg = 70.0f;
}

namespace {

// Numbers: util/num.h, the one parser.
bool ParseFloat(const char *v, float lo, float hi, float *out) {
  double d;
  if (num_double(v, lo, hi, &d) < 0) return false;
  *out = static_cast<float>(d);
  return true;
}

bool ParseInt(const char *v, long lo, long hi, int *out) {
  int64_t l;
  if (num_int(v, lo, hi, &l) < 0) return false;
  *out = static_cast<int>(l);
  return true;
}

int Bad(char *why, size_t n, const char *key, const char *value,
        const char *expected) {
  (void)key;
  (void)value;
  std::snprintf(why, n, "%s", expected);
  return -EINVAL;
}

}  // namespace

extern "C" int fusion_config_set(fusion_config *c, const char *key,
                                 const char *value, char *why, size_t whylen) {
  struct FloatKey {
    const char *name;
    float *dst;
    float lo, hi;
    const char *expect;
  };
  const FloatKey fkeys[] = {
      {"sigma", &c->sigma, 1.0f, 10.0f, "a number from 1 to 10 (paper: 1.2)"},
      {"rho", &c->rho, 1.0f, 20.0f, "a number from 1 to 20 (paper: 2.0)"},
      {"still_m", &c->still_m, 0.0f, 0.5f, "metres per frame, 0 to 0.5"},
      {"occlusion_m", &c->occlusion_m, 0.0f, 2.0f, "metres, 0 to 2"},
      {"hysteresis", &c->hysteresis, 0.0f, 5.0f, "a score margin, 0 to 5"},
      {"smoothing", &c->smoothing, 0.0f, 0.95f, "0 (off) to 0.95"},
      {"normal_radius_m", &c->normal_radius_m, 0.02f, 0.5f,
       "metres, 0.02 to 0.5"},
      {"blend_margin", &c->blend_margin, 0.01f, 5.0f, "a score margin, 0.01 to 5"},
      {"calib_min_score", &c->calib_min_score, 0.0f, 4.0f,
       "an Eq. 1 score, 0 to 4 (paper: 2)"},
      {"face_keep_deg", &c->face_keep_deg, 0.0f, 90.0f, "degrees, 0 to 90"},
      {"coherence", &c->coherence, 0.0f, 5.0f, "a score margin, 0 (off) to 5"},
  };
  for (const FloatKey &k : fkeys) {
    if (std::strcmp(key, k.name)) continue;
    if (!ParseFloat(value, k.lo, k.hi, k.dst))
      return Bad(why, whylen, key, value, k.expect);
    return 0;
  }
  struct IntKey {
    const char *name;
    int *dst;
    long lo, hi;
    const char *expect;
  };
  const IntKey ikeys[] = {
      {"learn_frames", &c->learn_frames, 1, 10000, "framesets, 1 to 10000"},
      {"face_detection", &c->face_detection, 0, 1, "0 or 1"},
      {"face_lookahead", &c->face_lookahead, 0, kMaxLookahead,
       "framesets, 0 (live) to 8"},
      {"face_gap_max", &c->face_gap_max, 0, 300, "framesets, 0 to 300"},
      {"smooth_lookahead", &c->smooth_lookahead, 0, FixedLagSmoother::kMaxLag,
       "framesets, 0 (live: off) to 8"},
      {"reference_camera", &c->reference_camera, 0, MOCAP_MAX_CAMERAS - 1,
       "a camera id, 0 to 7"},
      {"normals", &c->normals, 0, 1, "0 or 1"},
      {"blend", &c->blend, 0, 1, "0 or 1"},
      {"relative_filter", &c->relative_filter, 0, 1, "0 or 1"},
      {"all_views", &c->all_views, 0, 1, "0 or 1"},
      {"face_rotate", &c->face_rotate, 0, 1, "0 or 1"},
      {"inferred_bones", &c->inferred_bones, 0, 1, "0 or 1"},
      {"face_budget", &c->face_budget, 3, 60,
       "cascade runs per frameset, 3 to 60"},
      {"timing", &c->timing, 0, 1, "0 or 1"},
  };
  for (const IntKey &k : ikeys) {
    if (std::strcmp(key, k.name)) continue;
    if (!ParseInt(value, k.lo, k.hi, k.dst))
      return Bad(why, whylen, key, value, k.expect);
    return 0;
  }
  if (!std::strcmp(key, "calibration")) {
    if (!std::strcmp(value, "fixed"))
      c->calibration = FUSION_CALIB_FIXED;
    else if (!std::strcmp(value, "static"))
      c->calibration = FUSION_CALIB_STATIC;
    else if (!std::strcmp(value, "moving"))
      c->calibration = FUSION_CALIB_MOVING;
    else
      return Bad(why, whylen, key, value, "fixed, static or moving");
    return 0;
  }
  if (!std::strcmp(key, "cascade_dir")) {
    size_t n = std::strlen(value);
    if (n == 0 || n >= sizeof(c->cascade_dir))
      return Bad(why, whylen, key, value, "a directory path of 1 to 255 bytes");
    std::memcpy(c->cascade_dir, value, n + 1);
    return 0;
  }
  if (!std::strcmp(key, "ideal_bones")) {
    // Comma-separated lengths in metres, in the layout's bone order
    // (model/skeleton.c), or "learn" to learn them from the first frames.
    if (!std::strcmp(value, "learn")) {
      c->have_ideal_bones = 0;
      return 0;
    }
    const skeleton_layout *lay = skeleton_layout_get(c->layout);
    int want = lay ? lay->nbones : SKELETON_MAX_BONES;
    double list[SKELETON_MAX_BONES];
    float tmp[SKELETON_MAX_BONES];
    int n = 0;
    if (num_list(value, 0.0, 2.0, list, SKELETON_MAX_BONES, &n) < 0) {
      char exp[96];
      std::snprintf(exp, sizeof(exp),
                    "%d comma-separated lengths in metres (0 to 2), or learn",
                    want);
      return Bad(why, whylen, key, value, exp);
    }
    for (int b = 0; b < n; b++) {
      if (!(list[b] > 0.0)) {
        char exp[96];
        std::snprintf(exp, sizeof(exp),
                      "%d comma-separated lengths in metres (0 to 2), or learn",
                      want);
        return Bad(why, whylen, key, value, exp);
      }
      tmp[b] = static_cast<float>(list[b]);
    }
    if (n != want) {
      char exp[96];
      std::snprintf(exp, sizeof(exp), "%d lengths (one per bone), got %d",
                    want, n);
      return Bad(why, whylen, key, value, exp);
    }
    std::memcpy(c->ideal_bones, tmp, sizeof(float) * n);
    c->have_ideal_bones = 1;
    return 0;
  }
  std::snprintf(why, whylen,
                "unknown [fusion] key \"%s\" (known: sigma, rho, still_m, "
                "occlusion_m, learn_frames, ideal_bones, face_detection, "
                "cascade_dir, face_lookahead, face_gap_max, face_rotate, "
                "face_budget, inferred_bones, "
                "face_keep_deg, calibration, reference_camera, "
                "calib_min_score, normals, normal_radius_m, hysteresis, "
                "blend, blend_margin, smoothing, coherence, relative_filter, all_views, "
                "smooth_lookahead, timing)",
                key);
  return -ENOENT;
}

extern "C" int fusion_config_check(const fusion_config *c, char *why,
                                   size_t whylen) {
  if (c->ncameras < 1 || c->ncameras > MOCAP_MAX_CAMERAS) {
    std::snprintf(why, whylen, "ncameras = %d: expected 1 to %d", c->ncameras,
                  MOCAP_MAX_CAMERAS);
    return -EINVAL;
  }
  if (!skeleton_layout_get(c->layout)) {
    std::snprintf(why, whylen, "layout = %d: expected 20 or 25", c->layout);
    return -EINVAL;
  }
  if (!(c->rho >= c->sigma)) {
    std::snprintf(why, whylen, "rho = %g below sigma = %g: expected rho >= sigma",
                  c->rho, c->sigma);
    return -EINVAL;
  }
  if (c->reference_camera < 0 || c->reference_camera >= c->ncameras) {
    std::snprintf(why, whylen,
                  "reference_camera = %d: expected a camera 0 to %d",
                  c->reference_camera, c->ncameras - 1);
    return -EINVAL;
  }
  if (c->calibration < FUSION_CALIB_FIXED || c->calibration > FUSION_CALIB_MOVING) {
    std::snprintf(why, whylen, "calibration = %d: expected fixed, static or moving",
                  c->calibration);
    return -EINVAL;
  }
  if (c->face_lookahead < 0 || c->face_lookahead > kMaxLookahead) {
    std::snprintf(why, whylen, "face_lookahead = %d: expected 0 to %d",
                  c->face_lookahead, kMaxLookahead);
    return -EINVAL;
  }
  if (c->smooth_lookahead < 0 || c->smooth_lookahead > FixedLagSmoother::kMaxLag) {
    std::snprintf(why, whylen, "smooth_lookahead = %d: expected 0 to %d",
                  c->smooth_lookahead, FixedLagSmoother::kMaxLag);
    return -EINVAL;
  }
  if (c->all_views && !c->blend) {
    std::snprintf(why, whylen,
                  "all_views = 1 with blend = 0: side and back views join "
                  "the blend; expected blend = 1 or all_views = 0");
    return -EINVAL;
  }
  if (c->learn_frames < 1) {
    std::snprintf(why, whylen, "learn_frames = %d: expected at least 1",
                  c->learn_frames);
    return -EINVAL;
  }
  if (c->have_ideal_bones) {
    const skeleton_layout *lay = skeleton_layout_get(c->layout);
    for (int b = 0; b < lay->nbones; b++) {
      if (!(c->ideal_bones[b] > 0.0f)) {
        std::snprintf(why, whylen,
                      "ideal_bones[%d] = %g: expected a length > 0 m", b,
                      c->ideal_bones[b]);
        return -EINVAL;
      }
    }
  }
  return 0;
}

// ---------------------------------------------------------------- create

extern "C" fusion *fusion_create(const fusion_config *c, char *err,
                                 size_t errlen) {
  char why[200];
  if (fusion_config_check(c, why, sizeof(why)) < 0) {
    std::snprintf(err, errlen, "fusion: %s", why);
    return nullptr;
  }
  fusion *f = new (std::nothrow) fusion();
  if (!f) {
    std::snprintf(err, errlen, "fusion: out of memory");
    return nullptr;
  }
  f->cfg = *c;
  f->lay = skeleton_layout_get(c->layout);
  for (int j = 0; j < SKELETON_MAX_JOINTS; j++) {
    f->back_depth[j] = 0.0f;
    f->back_depth_n[j] = 0;
  }
  for (int j = 0; j < SKELETON_MAX_JOINTS; j++) f->parent_of[j] = -1;
  for (int b = 0; b < f->lay->nbones; b++)
    f->parent_of[f->lay->bones[b].child] =
        static_cast<int8_t>(f->lay->bones[b].parent);
  {
    // Topological order from the root(s): Kinect v2's spine_shoulder (20)
    // is the parent of joints numbered below it.
    bool placed[SKELETON_MAX_JOINTS] = {};
    int no = 0;
    while (no < f->lay->njoints) {
      int before = no;
      for (int j = 0; j < f->lay->njoints; j++) {
        const int pj = f->parent_of[j];
        if (placed[j] || (pj >= 0 && !placed[pj])) continue;
        placed[j] = true;
        f->order[no++] = static_cast<int8_t>(j);
      }
      if (no == before) break;  // a cycle: cannot happen in our layouts
    }
    for (int j = 0; j < f->lay->njoints; j++)
      if (!placed[j]) f->order[no++] = static_cast<int8_t>(j);
    f->smoother.Init(c->smooth_lookahead, c->layout);
  }
  f->sp.sigma = c->sigma;
  f->sp.rho = c->rho;
  f->sp.still_m = c->still_m;
  f->sp.occlusion_m = c->occlusion_m;
  f->fp.gap_max = c->face_gap_max;
  f->fp.keep_cos = std::cos(c->face_keep_deg * static_cast<float>(M_PI) / 180.0f);
  f->np.radius_m = c->normal_radius_m;
  f->selp.hysteresis = c->hysteresis;
  f->selp.blend = c->blend;
  f->selp.blend_margin = c->blend_margin;
  f->selp.smoothing = c->smoothing;
  f->selp.coherence = c->coherence;
  f->selp.relative = c->relative_filter;
  f->cp.mode = c->calibration;
  f->cp.reference = c->reference_camera;
  f->cp.min_score = c->calib_min_score;
  f->calib.Init(f->cp, c->ncameras);
  for (int i = 0; i < MOCAP_MAX_CAMERAS; i++) {
    Cam &k = f->cam[i];
    k.track.Reset();
    k.hist.Reset();
    k.last_face_value = -1;
    k.last_face_kind = FACE_UNKNOWN;
    k.last_face_frame = -1;
    std::memset(k.terms, 0, sizeof(k.terms));
    std::memset(k.s2, 0, sizeof(k.s2));
    for (auto &w : k.world) w.setZero();
  }
  f->sel.Reset();
  f->ideal_known = c->have_ideal_bones != 0;
  if (f->ideal_known)
    std::memcpy(f->ideal, c->ideal_bones, sizeof(f->ideal));
  // Room for the first estimate (learn_frames framesets of every camera)
  // and for its refinement up to kLearnRefine samples per bone.
  f->learn_cap = std::max(c->learn_frames * c->ncameras, kLearnRefine);
  f->learn = static_cast<float *>(
      std::calloc(static_cast<size_t>(f->learn_cap) * (SKELETON_MAX_BONES + 2),
                  sizeof(float)));
  for (int b = 0; b < f->lay->nbones; b++) {
    const int mp = f->lay->mirror[f->lay->bones[b].parent];
    const int mc = f->lay->mirror[f->lay->bones[b].child];
    f->learn_mirror[b] = b;
    for (int b2 = 0; b2 < f->lay->nbones; b2++)
      if (f->lay->bones[b2].parent == mp && f->lay->bones[b2].child == mc)
        f->learn_mirror[b] = b2;
  }
  f->root_ok = f->fwd_ok = false;
  f->root_age = 0;
  f->root_n.setZero();
  f->root_pos.setZero();
  f->fwd.setZero();
  if (!f->learn) {
    std::snprintf(err, errlen, "fusion: out of memory");
    fusion_destroy(f);
    return nullptr;
  }
  if (c->face_detection) {
    f->det.reset(new (std::nothrow) FaceDetector());
    FaceParams fparams;
    if (!f->det || !f->det->Load(c->cascade_dir, fparams, err, errlen)) {
      fusion_destroy(f);
      return nullptr;
    }
  }
  if (c->face_lookahead > 0) {
    f->nheld = c->face_lookahead + 1;
    f->held = new (std::nothrow) Held[f->nheld]();
    if (!f->held) {
      std::snprintf(err, errlen, "fusion: out of memory");
      fusion_destroy(f);
      return nullptr;
    }
    for (int h = 0; h < f->nheld; h++) {
      for (int k = 0; k < c->ncameras; k++) {
        f->held[h].depth[k] = static_cast<uint16_t *>(std::malloc(
            sizeof(uint16_t) * MOCAP_MAX_WIDTH * MOCAP_MAX_HEIGHT));
        if (!f->held[h].depth[k]) {
          std::snprintf(err, errlen, "fusion: out of memory (look-ahead)");
          fusion_destroy(f);
          return nullptr;
        }
      }
    }
  }
  return f;
}

extern "C" void fusion_destroy(fusion *f) {
  if (!f) return;
  if (f->held) {
    for (int h = 0; h < f->nheld; h++)
      for (int k = 0; k < MOCAP_MAX_CAMERAS; k++) std::free(f->held[h].depth[k]);
    delete[] f->held;
  }
  std::free(f->learn);
  delete f;
}

extern "C" int fusion_set_extrinsics(fusion *f, int camera, const pose *p) {
  if (!f || !p || camera < 0 || camera >= f->cfg.ncameras) return -EINVAL;
  Matrix3d r;
  Vector3d t;
  for (int i = 0; i < 9; i++) {
    if (!std::isfinite(p->r[i])) return -EINVAL;
    r(i / 3, i % 3) = p->r[i];
  }
  for (int i = 0; i < 3; i++) {
    if (!std::isfinite(p->t[i])) return -EINVAL;
    t(i) = p->t[i];
  }
  // A rotation: orthonormal with determinant +1 (to float precision).
  if ((r * r.transpose() - Matrix3d::Identity()).norm() > 1e-3 ||
      r.determinant() < 0.0)
    return -EINVAL;
  f->calib.SetGiven(camera, r, t);
  return 0;
}

extern "C" int fusion_get_extrinsics(const fusion *f, int camera, pose *out,
                                     float *residual_m, int *joints_used) {
  if (!f || camera < 0 || camera >= f->cfg.ncameras || !f->calib.Known(camera))
    return -ENOENT;
  const Matrix3d &r = f->calib.R(camera);
  const Vector3d &t = f->calib.T(camera);
  for (int i = 0; i < 9; i++) out->r[i] = r(i / 3, i % 3);
  for (int i = 0; i < 3; i++) out->t[i] = t(i);
  if (residual_m) *residual_m = f->calib.Residual(camera);
  if (joints_used) *joints_used = f->calib.JointsUsed(camera);
  return 0;
}

// ---------------------------------------------------------------- step

namespace {

int ValidateFrameset(const fusion *f, const frameset *fs) {
  if (!fs || fs->ncameras != f->cfg.ncameras) return -EINVAL;
  for (int c = 0; c < fs->ncameras; c++) {
    if (!fs->present[c]) continue;
    const camera_frame &cf = fs->cam[c];
    if (cf.skel.layout != f->cfg.layout) return -EINVAL;
    if (cf.depth || cf.colour) {
      if (cf.k.width < 8 || cf.k.width > MOCAP_MAX_WIDTH || cf.k.height < 8 ||
          cf.k.height > MOCAP_MAX_HEIGHT)
        return -EINVAL;
      if (!(cf.k.fx > 0.0f) || !(cf.k.fy > 0.0f) || !std::isfinite(cf.k.cx) ||
          !std::isfinite(cf.k.cy))
        return -EINVAL;
    }
    for (int j = 0; j < f->cfg.layout; j++) {
      const joint_sample &s = cf.skel.joint[j];
      if (s.state < JOINT_NOT_TRACKED || s.state > JOINT_TRACKED) return -EINVAL;
      if (s.state == JOINT_NOT_TRACKED) continue;
      for (int k = 0; k < 3; k++)
        if (!std::isfinite(s.pos[k]) || std::fabs(s.pos[k]) > 100.0f)
          return -EINVAL;
    }
  }
  return 0;
}

// Step 5, first half: the face test's evidence for each camera of fs.
//
// face_rotate = 0 runs the cascades on every camera with colour. With
// face_rotate = 1 (the default) a frameset spends at most face_budget
// cascade runs (each camera costs 1 when the frontal cascade finds the
// face, 3 when both profile directions are tried too), on the cameras in
// order of need: frames since their last detection, times 4 when the
// previous frame's root normal puts the camera in the uncertain band
// (45-135 deg from the body's facing) where a turn changes the decision.
// A camera not searched this frameset has no new evidence (value -2 once it
// has been searched before): FrontDecide then keeps its decision only while
// the root normal agrees, so a stale face never overrides the root-normal
// checks.
void GatherEvidence(fusion *f, const frameset *fs, Evidence *ev) {
  const int n = f->cfg.ncameras;
  uint8_t searched[MOCAP_MAX_CAMERAS] = {};
  for (int c = 0; c < n; c++) {
    ev[c] = Evidence{-1, FACE_UNKNOWN, 0};
    if (!fs->present[c]) continue;
    const camera_frame &cf = fs->cam[c];
    if (f->det && cf.colour) {
      // No new evidence unless searched below.
      if (f->cam[c].last_face_frame >= 0) ev[c] = Evidence{-2, FACE_NONE, 0};
    } else if (cf.face != FACE_UNKNOWN) {
      // A decision made at a capture node (or the source's own hint).
      ev[c].value = cf.face > 0;
      ev[c].face = cf.face;
    }
  }
  if (!f->det) return;
  auto detect = [&](int c) {
    const camera_frame &cf = fs->cam[c];
    Cam &k = f->cam[c];
    const joint_sample &head = cf.skel.joint[f->lay->head];
    FaceHit hit;
    int kind = FACE_NONE;
    hit.cascades = 0;
    if (head.state != JOINT_NOT_TRACKED)
      kind = f->det->DetectRoi(cf, head.pos, &hit);
    ev[c].value = kind != FACE_NONE;
    ev[c].face = kind;
    ev[c].cascades = hit.cascades;
    k.last_face_value = ev[c].value;
    k.last_face_kind = kind;
    k.last_face_frame = fs->frame;
    searched[c] = 1;
    return hit.cascades;
  };
  if (!f->cfg.face_rotate) {
    for (int c = 0; c < n; c++)
      if (fs->present[c] && fs->cam[c].colour) detect(c);
    return;
  }
  float need[MOCAP_MAX_CAMERAS];
  for (int c = 0; c < n; c++) {
    need[c] = -1.0f;
    if (!fs->present[c] || !fs->cam[c].colour) continue;
    const Cam &k = f->cam[c];
    float age = k.last_face_frame < 0
                    ? 1e6f
                    : static_cast<float>(fs->frame - k.last_face_frame);
    bool uncertain = false;
    if (f->root_ok && f->calib.Known(c)) {
      Vector3f v = f->calib.T(c).cast<float>() - f->root_pos;
      v.y() = 0.0f;
      float vn = v.norm();
      if (vn > 1e-3f) uncertain = std::fabs(f->root_n.dot(v / vn)) < 0.707f;
    }
    // Ties (the first framesets) go round the rig.
    need[c] = age * (uncertain ? 4.0f : 1.0f) +
              0.01f * static_cast<float>((c + n - f->rotate_next) % n == 0);
  }
  // A camera never searched is searched now, budget or not (start-up, or
  // a camera that joins): until then its decision has nothing to go on.
  int spent = 0;
  for (int c = 0; c < n; c++)
    if (need[c] >= 0.0f && f->cam[c].last_face_frame < 0) spent += detect(c);
  for (;;) {
    int best = -1;
    for (int c = 0; c < n; c++)
      if (need[c] >= 0.0f && !searched[c] && (best < 0 || need[c] > need[best]))
        best = c;
    // Start a camera only if its worst case (3 runs) fits the budget.
    if (best < 0 || spent + 3 > f->cfg.face_budget) break;
    spent += detect(best);
    f->rotate_next = (best + 1) % n;
  }
}

void WorldJoints(fusion *f, const frameset *fs, int c) {
  Cam &k = f->cam[c];
  const Matrix3f r = f->calib.R(c).cast<float>();
  const Vector3f t = f->calib.T(c).cast<float>();
  for (int j = 0; j < f->cfg.layout; j++) {
    const float *p = fs->cam[c].skel.joint[j].pos;
    k.world[j] = r * Vector3f(p[0], p[1], p[2]) + t;
  }
}

// Step 6 helper: the median of bone b's samples pooled with those of its
// mirror bone (the other side's), written to both; the pool's size goes to
// learn_used of both. Copies into the scratch rows: no allocation.
void LearnMedian(fusion *f, int b, float fallback) {
  const int m = f->learn_mirror[b];
  float *tmp = f->learn + static_cast<size_t>(SKELETON_MAX_BONES) * f->learn_cap;
  int n = f->learn_n[b];
  std::memcpy(tmp, f->learn + static_cast<size_t>(b) * f->learn_cap,
              sizeof(float) * n);
  if (m != b) {
    std::memcpy(tmp + n, f->learn + static_cast<size_t>(m) * f->learn_cap,
                sizeof(float) * f->learn_n[m]);
    n += f->learn_n[m];
  }
  float v = fallback;
  if (n > 0) {
    std::nth_element(tmp, tmp + n / 2, tmp + n);
    v = tmp[n / 2];
  }
  f->ideal[b] = f->ideal[m] = v;
  f->learn_used[b] = f->learn_used[m] = n;
}

// Step 6 helper: the ideal bone lengths from the front cameras' TRACKED
// bones. The first estimate, after learn_frames framesets with a front
// camera, is the per-bone median, a left or right bone pooled with its
// mirror (the body is symmetric: one ideal length per pair, which also
// doubles the samples of the side the front cameras see worse). A bone's
// samples then keep coming in until learn_cap of them, and its median is
// recomputed: one pair per frameset, round robin, and at every frameset a
// pair whose estimate rests on fewer than learn_frames samples. Why:
// the first estimate of a bone that the front cameras rarely see TRACKED
// rests on a handful of samples. Measured on box (3 cameras): the right
// upper leg's first estimate came out 1.74 cm long (the only front camera
// saw the right hip INFERRED most of the time), and the inferred-joint step
// then put every inferred right hip at that wrong length for the rest of
// the take (docs/fusion.md).
void LearnBones(fusion *f, const frameset *fs, const uint8_t *front) {
  if (f->cfg.have_ideal_bones) return;
  const int nb = f->lay->nbones;
  bool any = false;
  for (int c = 0; c < f->cfg.ncameras; c++) {
    if (!front[c]) continue;
    any = true;
    const skeleton &s = fs->cam[c].skel;
    for (int b = 0; b < nb; b++) {
      int pa = f->lay->bones[b].parent, ch = f->lay->bones[b].child;
      if (s.joint[pa].state != JOINT_TRACKED || s.joint[ch].state != JOINT_TRACKED)
        continue;
      if (f->learn_n[b] >= f->learn_cap) continue;
      float dx = s.joint[pa].pos[0] - s.joint[ch].pos[0];
      float dy = s.joint[pa].pos[1] - s.joint[ch].pos[1];
      float dz = s.joint[pa].pos[2] - s.joint[ch].pos[2];
      f->learn[b * f->learn_cap + f->learn_n[b]++] =
          std::sqrt(dx * dx + dy * dy + dz * dz);
    }
  }
  if (f->ideal_known) {
    const int next = f->learn_next;
    f->learn_next = (next + 1) % nb;
    for (int b = 0; b < nb; b++) {
      const int m = f->learn_mirror[b];
      if (m < b) continue;  // a pair is handled at its first bone
      const int n = f->learn_n[b] + (m != b ? f->learn_n[m] : 0);
      if (n <= f->learn_used[b]) continue;
      if (b != next && m != next && f->learn_used[b] >= f->cfg.learn_frames)
        continue;
      LearnMedian(f, b, f->ideal[b]);
    }
    return;
  }
  if (!any) return;
  if (++f->learn_seen < f->cfg.learn_frames) return;
  // The median resists the tracking failures of the first frames.
  float fallback[SKELETON_MAX_BONES];
  skeleton_ideal_bone_lengths(f->lay, 1.75f, fallback);
  for (int b = 0; b < nb; b++)
    if (f->learn_mirror[b] >= b) LearnMedian(f, b, fallback[b]);
  f->ideal_known = true;
  f->learn_next = 0;
}

struct StageClock {
  bool on = false;
  double w0 = 0.0, c0 = 0.0;
  void Start(bool enable) {
    on = enable;
    if (on) {
      w0 = NowUs(CLOCK_MONOTONIC);
      c0 = NowUs(CLOCK_THREAD_CPUTIME_ID);
    }
  }
  void Lap(fusion_timing *t, int stage) {
    if (!on) return;
    double w = NowUs(CLOCK_MONOTONIC), c = NowUs(CLOCK_THREAD_CPUTIME_ID);
    t->wall_us[stage] = w - w0;
    t->cpu_us[stage] = c - c0;
    w0 = w;
    c0 = c;
  }
};

// all_views: how each camera not judged front may contribute. A Kinect
// tracks a body seen from behind as a frontal one, left and right swapped,
// its joints on the back surface (the trap the face test is for); side-on
// it may or may not have swapped. So the camera's torso (shoulders, hips)
// is compared with the last unified torso, as it came and mirrored: a side
// view is used as it is when that fits (mean distance under 15 cm) 1.5 x
// better than mirrored; a back view is used mirrored back when the
// mirrored torso fits 1.5 x better and the last root normal puts the
// camera behind the actor. Anything else, and before the first unified
// skeleton, the camera is left out, as the paper leaves it.
void OtherViews(const fusion *f, const frameset *fs, const uint8_t *front,
                const uint8_t *posed, uint8_t *view) {
  const skeleton_layout *lay = f->lay;
  const int torso[4] = {lay->shoulder_left, lay->shoulder_right,
                        lay->hip_left, lay->hip_right};
  for (int c = 0; c < f->cfg.ncameras; c++) {
    view[c] = FUSION_VIEW_NONE;
    if (front[c] && posed[c]) view[c] = FUSION_VIEW_FRONT;
    if (!f->cfg.all_views || front[c] || !posed[c] || !f->root_ok) continue;
    float as_is = 0.0f, mirrored = 0.0f;
    bool ok = true;
    for (int j : torso) {
      const int m = lay->mirror[j];
      if (!f->sel.have[j] || fs->cam[c].skel.joint[j].state == JOINT_NOT_TRACKED ||
          fs->cam[c].skel.joint[m].state == JOINT_NOT_TRACKED) {
        ok = false;
        break;
      }
      as_is += (f->cam[c].world[j] - f->sel.pos[j]).norm();
      mirrored += (f->cam[c].world[m] - f->sel.pos[j]).norm();
    }
    if (!ok) continue;
    Vector3f v = f->calib.T(c).cast<float>() - f->root_pos;
    v.y() = 0.0f;
    const float vn = v.norm();
    const bool behind = vn > 1e-3f && f->root_n.dot(v / vn) < 0.0f;
    if (as_is < 4 * 0.15f && mirrored > 1.5f * as_is)
      view[c] = FUSION_VIEW_SIDE;
    else if (behind && mirrored < 4 * 0.15f && as_is > 1.5f * mirrored)
      view[c] = FUSION_VIEW_BACK;
  }
}

// all_views: camera c's sample of joint j as an extra candidate. A side
// view's as it is; a back view's mirrored back and moved along its view
// ray by the learned depth of the back surface, which learns from it
// against `ref` (the best TRACKED front sample) when one is given: false
// until it has 30 samples. Scored by Eq. 2 without the orientation term
// (the normal faces the front).
bool OtherSample(fusion *f, const frameset *fs, int c, int j, int view,
                 const Candidate *ref, Candidate *out) {
  const int m = view == FUSION_VIEW_BACK ? f->lay->mirror[j] : j;
  const joint_sample &s = fs->cam[c].skel.joint[m];
  if (s.state != JOINT_TRACKED) return false;
  const Vector3f raw = f->cam[c].world[m];
  Vector3f pos = raw;
  if (view == FUSION_VIEW_BACK) {
    Vector3f ray = f->calib.T(c).cast<float>() - raw;
    const float rn = ray.norm();
    if (!(rn > 1e-3f)) return false;
    ray /= rn;
    if (ref) {
      const float e = (raw - ref->pos).dot(ray);
      if (std::fabs(e) < 0.2f) {
        // A running mean, then a slow exponential one (about 500 samples).
        int &k = f->back_depth_n[j];
        if (k < 500) k++;
        f->back_depth[j] += (e - f->back_depth[j]) / static_cast<float>(k);
      }
    }
    if (f->back_depth_n[j] < 30) return false;
    pos = raw - f->back_depth[j] * ray;
  }
  *out = Candidate{c, s.state, Eq2(f->cam[c].terms[m], 0.0f), pos};
  return true;
}

// Steps 5 (decision) to 10 on one frameset whose evidence is known.
// ahead[c]: -1 live, else whether a face comes back within the look-ahead.
void Process(fusion *f, const frameset *fs, const Evidence *ev,
             const int *ahead, unified_skeleton *out, StageClock *clk) {
  const int n = f->cfg.ncameras;
  const int nj = f->cfg.layout;
  const skeleton_layout *lay = f->lay;
  uint8_t front[MOCAP_MAX_CAMERAS] = {};
  uint8_t posed[MOCAP_MAX_CAMERAS] = {};
  fusion_timing &tm = f->timing;

  // Step 5, second half: the front decision with its sanity checks.
  for (int c = 0; c < n; c++) {
    posed[c] = fs->present[c] && f->calib.Known(c);
    if (posed[c]) WorldJoints(f, fs, c);
  }
  Evidence e[MOCAP_MAX_CAMERAS];
  for (int c = 0; c < n; c++) e[c] = ev[c];
  // No colour and no hint: cross-view left/right consistency (beyond the
  // paper), from the cameras whose pose is known.
  Vector3f fwd[MOCAP_MAX_CAMERAS];
  uint8_t has_fwd[MOCAP_MAX_CAMERAS] = {}, xfront[MOCAP_MAX_CAMERAS] = {};
  bool need_cross = false;
  for (int c = 0; c < n; c++) {
    if (posed[c])
      has_fwd[c] = SkeletonForward(lay, f->cam[c].world, fs->cam[c].skel, &fwd[c]);
    if (fs->present[c] && e[c].value == -1) need_cross = true;
  }
  Vector3f agreed = f->fwd;
  if (need_cross) {
    CrossViewFront(fwd, has_fwd, n, f->fwd_ok ? &f->fwd : nullptr, xfront,
                   &agreed);
    for (int c = 0; c < n; c++)
      if (fs->present[c] && e[c].value == -1 && has_fwd[c]) e[c].value = xfront[c];
  }
  for (int c = 0; c < n; c++) {
    if (!fs->present[c]) continue;
    float rdot = 0.0f;
    bool rok = f->root_ok && f->calib.Known(c);
    if (rok) {
      Vector3f v = f->calib.T(c).cast<float>() - f->root_pos;
      v.y() = 0.0f;
      float vn = v.norm();
      rok = vn > 1e-3f;
      if (rok) rdot = f->root_n.dot(v / vn);
    }
    front[c] = static_cast<uint8_t>(
        FrontDecide(&f->cam[c].track, e[c].value, rok, rdot, ahead[c],
                    fs->frame, f->fp));
  }
  clk->Lap(&tm, FUSION_STAGE_FRONT);

  // Step 6: Eq. 1 for every present camera (the D history needs every frame).
  for (int c = 0; c < n; c++) {
    if (!fs->present[c]) continue;
    ScoreFrame(f->sp, lay, fs->cam[c], fs->frame,
               f->ideal_known ? f->ideal : nullptr, &f->cam[c].hist,
               f->cam[c].terms);
  }
  LearnBones(f, fs, front);
  clk->Lap(&tm, FUSION_STAGE_SCORE);

  // Step 7: dynamic extrinsic calibration between front cameras.
  const skeleton *skel[MOCAP_MAX_CAMERAS];
  const JointTerms(*terms)[SKELETON_MAX_JOINTS] = nullptr;
  JointTerms all_terms[MOCAP_MAX_CAMERAS][SKELETON_MAX_JOINTS];
  uint8_t cal_ok[MOCAP_MAX_CAMERAS] = {};
  for (int c = 0; c < n; c++) {
    skel[c] = &fs->cam[c].skel;
    cal_ok[c] = fs->present[c] && front[c];
    std::memcpy(all_terms[c], f->cam[c].terms, sizeof(all_terms[c]));
  }
  terms = all_terms;
  f->calib.Update(cal_ok, skel, terms, nj);
  for (int c = 0; c < n; c++) {
    posed[c] = fs->present[c] && f->calib.Known(c);
    if (posed[c]) WorldJoints(f, fs, c);
  }
  clk->Lap(&tm, FUSION_STAGE_CALIB);

  // If the face test found nobody, fall back for this frameset (front
  // tracks untouched): on the cameras the previous frame's root normal
  // faces within face_keep_deg ("it is unlikely that the actor was rotated
  // by 90 degrees in a single frame"; a Kinect mirrors only past about 110
  // deg). Cross-view consistency only when there is
  // no face evidence at all (no colour, no hints): measured on the turn
  // scenario, it picks two mirrored cameras when the one faced camera drops
  // a frame, and a wrong unified frame then misleads the root normal. With
  // face evidence and no camera left, the frameset publishes no joints.
  bool face_evidence = false;
  for (int c = 0; c < n; c++)
    if (fs->present[c] && ev[c].value != -1) face_evidence = true;
  int nfront = 0;
  for (int c = 0; c < n; c++) nfront += front[c] && posed[c];
  if (nfront == 0 && f->root_ok) {
    for (int c = 0; c < n; c++) {
      if (!posed[c]) continue;
      Vector3f v = f->calib.T(c).cast<float>() - f->root_pos;
      v.y() = 0.0f;
      float vn = v.norm();
      front[c] = vn > 1e-3f && f->root_n.dot(v / vn) > f->fp.keep_cos;
      nfront += front[c];
    }
  }
  if (nfront == 0 && !face_evidence) {
    for (int c = 0; c < n; c++)
      if (posed[c])
        has_fwd[c] = SkeletonForward(lay, f->cam[c].world, fs->cam[c].skel,
                                     &fwd[c]);
    CrossViewFront(fwd, has_fwd, n, f->fwd_ok ? &f->fwd : nullptr, xfront,
                   &agreed);
    for (int c = 0; c < n; c++) front[c] = posed[c] && has_fwd[c] && xfront[c];
  }

  // Step 8: normals from the unified cloud of the front cameras.
  DepthView views[MOCAP_MAX_CAMERAS];
  int nviews = 0;
  for (int c = 0; c < n; c++) {
    if (!front[c] || !posed[c] || !fs->cam[c].depth) continue;
    DepthView &v = views[nviews++];
    v.f = &fs->cam[c];
    v.r = f->calib.R(c).cast<float>();
    v.t = f->calib.T(c).cast<float>();
    v.rt = v.r.transpose();
  }
  float orient[MOCAP_MAX_CAMERAS][SKELETON_MAX_JOINTS] = {};
  for (int c = 0; c < n; c++) {
    if (!front[c] || !posed[c]) continue;
    const Vector3f cam_pos = f->calib.T(c).cast<float>();
    for (int j = 0; j < nj; j++) {
      if (fs->cam[c].skel.joint[j].state == JOINT_NOT_TRACKED) continue;
      Vector3f nrm;
      NormalFit fit;
      bool ok = false;
      if (f->cfg.normals && nviews > 0) {
        ok = FitNormal(views, nviews, f->cam[c].world[j], f->np, &fit);
        nrm = fit.n;
      }
      if (!ok) {
        // No depth around the joint: the body's facing stands in for it.
        if (!f->fwd_ok) continue;
        nrm = f->fwd;
      }
      Vector3f v = (cam_pos - f->cam[c].world[j]).normalized();
      orient[c][j] = OrientationTerm(nrm, v);
    }
  }
  clk->Lap(&tm, FUSION_STAGE_NORMALS);

  // Steps 9-10: Eq. 2 and the best camera per joint (select.h).
  out->utime = fs->utime;
  out->frame = fs->frame;
  out->layout = nj;
  for (int c = 0; c < n; c++) {
    Cam &k = f->cam[c];
    for (int j = 0; j < SKELETON_MAX_JOINTS; j++) k.s2[j] = 0.0f;
    if (!front[c] || !posed[c]) continue;
    for (int j = 0; j < nj; j++)
      if (fs->cam[c].skel.joint[j].state != JOINT_NOT_TRACKED)
        k.s2[j] = Eq2(k.terms[j], orient[c][j]);
  }
  uint8_t view[MOCAP_MAX_CAMERAS];
  OtherViews(f, fs, front, posed, view);
  // Parents before children (limb coherence looks at the parent's camera).
  for (int k = 0; k < nj; k++) {
    const int j = f->order[k];
    Candidate cand[MOCAP_MAX_CAMERAS], other[MOCAP_MAX_CAMERAS];
    int nc = 0, no = 0, best = -1;
    for (int c = 0; c < n; c++) {
      if (!front[c] || !posed[c]) continue;
      const joint_sample &s = fs->cam[c].skel.joint[j];
      if (s.state == JOINT_NOT_TRACKED) continue;
      cand[nc] = Candidate{c, s.state, f->cam[c].s2[j], f->cam[c].world[j]};
      if (s.state == JOINT_TRACKED && (best < 0 || cand[nc].score > cand[best].score))
        best = nc;
      nc++;
    }
    for (int c = 0; c < n; c++)
      if (view[c] >= FUSION_VIEW_SIDE &&
          OtherSample(f, fs, c, j, view[c], best >= 0 ? &cand[best] : nullptr,
                      &other[no]))
        no++;
    SelectJoint(f->selp, j, cand, nc, other, no, f->parent_of[j], &f->sel,
                &out->joint[j]);
  }
  for (int j = nj; j < SKELETON_MAX_JOINTS; j++) {
    std::memset(&out->joint[j], 0, sizeof(out->joint[j]));
    out->joint[j].camera = -1;
  }
  // Beyond the paper: a joint the Kinect only INFERRED ("calculated from
  // other joints", R = 0.5) is an estimate that drifts; where its parent is
  // TRACKED (or an INFERRED joint so placed) it is moved along the bone to
  // the ideal length (the B term's lengths), keeping the direction the
  // camera reported, and with a TRACKED child also at the ideal length from
  // that child. Bones in the
  // layout's table run from the root outward, so a parent is final before
  // its children. MPJPE (ground truth) is the independent check of this
  // step; docs/fusion.md has the figures with and without it.
  if (f->cfg.inferred_bones && f->ideal_known) {
    // anchored[j]: j is TRACKED, or INFERRED and already put at its length
    // from an anchored parent (a chain of inferred joints follows it).
    uint8_t anchored[SKELETON_MAX_JOINTS] = {};
    for (int j = 0; j < nj; j++) anchored[j] = out->joint[j].state == JOINT_TRACKED;
    // An INFERRED root (hip centre) with a TRACKED spine: at the pelvis
    // length from the spine joint, then the anchor of the legs.
    unified_joint &rj = out->joint[lay->root];
    for (int b = 0; b < lay->nbones && rj.state == JOINT_INFERRED; b++) {
      if (lay->bones[b].parent != lay->root || lay->bones[b].child != lay->spine)
        continue;
      const unified_joint &sj = out->joint[lay->spine];
      if (sj.state != JOINT_TRACKED) break;
      Vector3f sp(sj.pos[0], sj.pos[1], sj.pos[2]);
      Vector3f d = Vector3f(rj.pos[0], rj.pos[1], rj.pos[2]) - sp;
      float len = d.norm();
      if (!(len > 1e-3f)) break;
      Vector3f q = sp + d * (f->ideal[b] / len);
      for (int k = 0; k < 3; k++) rj.pos[k] = q[k];
      anchored[lay->root] = 1;
    }
    for (int b = 0; b < lay->nbones; b++) {
      unified_joint &pj = out->joint[lay->bones[b].parent];
      unified_joint &cj = out->joint[lay->bones[b].child];
      if (!anchored[lay->bones[b].parent] || cj.state != JOINT_INFERRED) continue;
      anchored[lay->bones[b].child] = 1;
      const int child = lay->bones[b].child;
      Vector3f pp(pj.pos[0], pj.pos[1], pj.pos[2]);
      Vector3f m(cj.pos[0], cj.pos[1], cj.pos[2]);
      Vector3f d = m - pp;
      float len = d.norm();
      if (!(len > 1e-3f)) continue;
      const float l1 = f->ideal[b];
      Vector3f q = pp + d * (l1 / len);
      // With a single TRACKED child k the joint also sits at its ideal
      // length from k: the nearest point to the measurement on the circle
      // where the two spheres meet (when they do).
      int kb = -1, nkids = 0;
      for (int b2 = 0; b2 < lay->nbones; b2++)
        if (lay->bones[b2].parent == child) {
          kb = b2;
          nkids++;
        }
      if (nkids == 1 && out->joint[lay->bones[kb].child].state == JOINT_TRACKED) {
        const float *kp = out->joint[lay->bones[kb].child].pos;
        Vector3f kk(kp[0], kp[1], kp[2]);
        const float l2 = f->ideal[kb];
        Vector3f ax = kk - pp;
        float dd = ax.norm();
        if (dd > 1e-3f && dd < l1 + l2 && dd > std::fabs(l1 - l2)) {
          ax /= dd;
          float h = (dd * dd + l1 * l1 - l2 * l2) / (2.0f * dd);
          float r = std::sqrt(std::max(0.0f, l1 * l1 - h * h));
          Vector3f c0 = pp + h * ax;
          Vector3f w = (m - c0) - (m - c0).dot(ax) * ax;
          if (w.norm() > 1e-4f) q = c0 + r * w.normalized();
        }
      }
      for (int k = 0; k < 3; k++) cj.pos[k] = q[k];
    }
  }

  // The body's facing for the next frameset's front decision: the root
  // joint's normal in the unified cloud, checked against (and, failing a
  // good plane, replaced by) the unified skeleton's own left/right axis.
  Vector3f uw[SKELETON_MAX_JOINTS];
  skeleton us;
  us.layout = nj;
  for (int j = 0; j < nj; j++) {
    uw[j] = Vector3f(out->joint[j].pos[0], out->joint[j].pos[1],
                     out->joint[j].pos[2]);
    us.joint[j].state = out->joint[j].state;
  }
  Vector3f sf;
  bool sf_ok = SkeletonForward(lay, uw, us, &sf);
  const int root = lay->root;
  bool have_root = out->joint[root].camera >= 0;
  // Without a root joint this frameset the last root normal stands in, for
  // a few framesets (a dropped frame of the only front camera).
  if (!have_root && f->root_ok && ++f->root_age > 3) f->root_ok = false;
  if (have_root) {
    f->root_ok = false;
    f->root_age = 0;
    f->root_pos = uw[root];
    NormalFit fit;
    if (f->cfg.normals && nviews > 0 &&
        FitNormal(views, nviews, uw[root], f->np, &fit) &&
        fit.planarity > 0.5f) {
      Vector3f h(fit.n.x(), 0.0f, fit.n.z());
      if (h.norm() > 0.3f) {
        h.normalize();
        if (!sf_ok || h.dot(sf) > 0.5f) {
          f->root_n = h;
          f->root_ok = true;
        }
      }
    }
    if (!f->root_ok && sf_ok) {
      f->root_n = sf;
      f->root_ok = true;
    }
  }
  if (sf_ok) {
    f->fwd = sf;
    f->fwd_ok = true;
  } else if (need_cross) {
    f->fwd = agreed;
  }
  clk->Lap(&tm, FUSION_STAGE_SELECT);

  for (int c = 0; c < n; c++) {
    struct fusion_camera_report &r = f->report[c];
    r.frame = fs->frame;
    r.present = fs->present[c];
    r.front = fs->present[c] && front[c];
    r.face = ev[c].face;
    r.view = view[c];
    for (int j = 0; j < SKELETON_MAX_JOINTS; j++) r.score[j] = f->cam[c].s2[j];
  }
}

}  // namespace

extern "C" int fusion_step(fusion *f, const frameset *fs,
                           unified_skeleton *out) {
  if (!f || !out) return -EINVAL;
  int rc = ValidateFrameset(f, fs);
  if (rc < 0) return rc;
  StageClock clk;
  StageClock total;
  clk.Start(f->cfg.timing != 0);
  total.Start(f->cfg.timing != 0);
  Evidence ev[MOCAP_MAX_CAMERAS];
  GatherEvidence(f, fs, ev);
  int cascades = 0;
  for (int c = 0; c < f->cfg.ncameras; c++) cascades += ev[c].cascades;
  f->steps++;
  if (!f->held) {
    int ahead[MOCAP_MAX_CAMERAS];
    for (int c = 0; c < MOCAP_MAX_CAMERAS; c++) ahead[c] = -1;
    std::memset(out, 0, sizeof(*out));
    Process(f, fs, ev, ahead, out, &clk);
  } else {
    // Look-ahead: keep this frameset, process the one L steps back with the
    // faces of the L framesets after it known.
    Held &h = f->held[(f->steps - 1) % f->nheld];
    h.fs = *fs;
    for (int c = 0; c < f->cfg.ncameras; c++) {
      h.ev[c] = ev[c];
      camera_frame &cf = h.fs.cam[c];
      cf.colour = nullptr;
      if (fs->present[c] && cf.depth) {
        std::memcpy(h.depth[c], cf.depth,
                    sizeof(uint16_t) * cf.k.width * cf.k.height);
        cf.depth = h.depth[c];
      } else {
        cf.depth = nullptr;
      }
    }
    const int L = f->nheld - 1;
    if (f->steps <= L) return -EAGAIN;
    int64_t oldest = f->steps - 1 - L;
    Held &o = f->held[oldest % f->nheld];
    int ahead[MOCAP_MAX_CAMERAS];
    for (int c = 0; c < f->cfg.ncameras; c++) {
      ahead[c] = 0;
      for (int k = 1; k <= L; k++)
        if (f->held[(oldest + k) % f->nheld].ev[c].value == 1) ahead[c] = 1;
    }
    std::memset(out, 0, sizeof(*out));
    Process(f, &o.fs, o.ev, ahead, out, &clk);
  }
  // The fixed-lag smoother (smooth.h), after everything else.
  int ready = 1;
  if (f->smoother.lag() > 0) {
    const unified_skeleton fused = *out;
    ready = f->smoother.Push(fused, out);
  }
  clk.Lap(&f->timing, FUSION_STAGE_SMOOTH);
  f->timing.face_cascades = cascades;
  if (f->cfg.timing) {
    double w = NowUs(CLOCK_MONOTONIC), c = NowUs(CLOCK_THREAD_CPUTIME_ID);
    f->timing.wall_us[FUSION_STAGE_TOTAL] = w - total.w0;
    f->timing.cpu_us[FUSION_STAGE_TOTAL] = c - total.c0;
    f->timing_valid = true;
  }
  return ready ? 0 : -EAGAIN;
}

extern "C" int fusion_camera_report(const fusion *f, int camera,
                                    struct fusion_camera_report *out) {
  if (!f || !out || camera < 0 || camera >= f->cfg.ncameras) return -EINVAL;
  *out = f->report[camera];
  return 0;
}

extern "C" int fusion_last_timing(const fusion *f, fusion_timing *out) {
  if (!f || !out) return -EINVAL;
  if (!f->timing_valid) return -ENODATA;
  *out = f->timing;
  return 0;
}

extern "C" int fusion_ideal_bones(const fusion *f, float *out) {
  if (!f || !out) return -EINVAL;
  if (f->ideal_known) {
    std::memcpy(out, f->ideal, sizeof(float) * f->lay->nbones);
    return 1;
  }
  skeleton_ideal_bone_lengths(f->lay, 1.75f, out);
  return 0;
}

extern "C" int fusion_save_calibration(const fusion *f, const char *path,
                                       char *err, size_t errlen) {
  if (!f || !path) return -EINVAL;
  FILE *fp = std::fopen(path, "w");
  if (!fp) {
    int e = errno;
    std::snprintf(err, errlen, "%s: %s", path, std::strerror(e));
    return -e;
  }
  std::fprintf(fp, "# mocapd extrinsics: camera r00 r01 r02 r10 r11 r12 r20 "
                   "r21 r22 tx ty tz residual_m joints (world from camera)\n");
  for (int c = 0; c < f->cfg.ncameras; c++) {
    if (!f->calib.Known(c)) continue;
    const Matrix3d &r = f->calib.R(c);
    const Vector3d &t = f->calib.T(c);
    std::fprintf(fp, "camera %d", c);
    for (int i = 0; i < 9; i++) std::fprintf(fp, " %.9f", r(i / 3, i % 3));
    std::fprintf(fp, " %.6f %.6f %.6f %.5f %d\n", t(0), t(1), t(2),
                 f->calib.Residual(c), f->calib.JointsUsed(c));
  }
  if (std::fclose(fp) != 0) {
    int e = errno;
    std::snprintf(err, errlen, "%s: %s", path, std::strerror(e));
    return -e;
  }
  return 0;
}

extern "C" int fusion_load_calibration(fusion *f, const char *path, char *err,
                                       size_t errlen) {
  if (!f || !path) return -EINVAL;
  FILE *fp = std::fopen(path, "r");
  if (!fp) {
    int e = errno;
    std::snprintf(err, errlen, "%s: %s", path, std::strerror(e));
    return -e;
  }
  char line[1024];
  int lineno = 0, rc = 0;
  while (std::fgets(line, sizeof(line), fp)) {
    lineno++;
    if (line[0] == '#' || line[0] == '\n') continue;
    int cam, used;
    double v[13];
    float res;
    int got = std::sscanf(line,
                          "camera %d %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf "
                          "%lf %lf %f %d",
                          &cam, &v[0], &v[1], &v[2], &v[3], &v[4], &v[5], &v[6],
                          &v[7], &v[8], &v[9], &v[10], &v[11], &res, &used);
    pose p;
    if (got >= 13) {
      for (int i = 0; i < 9; i++) p.r[i] = v[i];
      for (int i = 0; i < 3; i++) p.t[i] = v[9 + i];
    }
    if (got < 13 || fusion_set_extrinsics(f, cam, &p) < 0) {
      std::snprintf(err, errlen,
                    "%s:%d: expected \"camera N\" (0..%d), 9 rotation values "
                    "(a rotation matrix) and 3 translation values",
                    path, lineno, f->cfg.ncameras - 1);
      rc = -EINVAL;
      break;
    }
  }
  std::fclose(fp);
  return rc;
}
