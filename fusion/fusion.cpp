// fusion.cpp - the C entry points of fusion.h and the paper's pipeline,
// one module per step of Fig. 2:
//
//   front.h    step 5: front-facing cameras (face test + sanity checks)
//   score.h    step 6: Eq. 1, primary joint confidence
//   bones.h    step 6: the ideal bone lengths of the B term, learned
//   calib.h    step 7: dynamic extrinsic calibration from Eq. 1 joints
//   cloud.h    step 4/7: depth to the unified world cloud (evaluation)
//   normals.h  step 8: a normal per joint from the unified cloud
//   select.h   steps 9-10: Eq. 2 and the best joint per joint type
//   views.h    beyond: side and back views join the selection
//   smooth.h   beyond: the fixed-lag smoother
//
// The configuration is config.cpp; the calibration file, calib_file.h.
//
// Everything the per-frame path needs is allocated in fusion_create(); the
// step itself allocates nothing except inside OpenCV's face detector (see
// docs/fusion.md). No exception leaves this file: every extern "C" entry
// point runs its body in Guard() (guard.h), which maps whatever was thrown
// (std::bad_alloc, cv::Exception, ...) to -ENOMEM or -EIO and a message.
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
#include <Eigen/Geometry>
#include <Eigen/LU>

#include "align.h"
#include "bones.h"
#include "calib.h"
#include "calib_file.h"
#include "combine.h"
#include "config.h"
#include "front.h"
#include "guard.h"
#include "normals.h"
#include "score.h"
#include "select.h"
#include "smooth.h"
#include "views.h"
#include "world.h"

namespace {

using Eigen::Matrix3d;
using Eigen::Matrix3f;
using Eigen::Vector3d;
using Eigen::Vector3f;
using namespace mocap;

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

// A quantity's lead over a running mean of itself (time constant kRootTau)
// over kRootTau: how fast it moves, without a tracker's frame-to-frame
// jitter (1 cm a frame is 0.3 m/s) reading as motion (LeadRate).
struct Lead {
  Vector3f mean;
  Vector3f last;    // the last x
  int64_t prev_us;  // 0: starts afresh
  float rate;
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
  // FeetFacingCos over the last few framesets (front.h): > 0 the feet point
  // at this camera, < 0 away (a sensor skeleton fitted to the back).
  float feet_cos;
  float feet_now;  // this frameset's, unsmoothed (feet_age 0)
  int feet_age;  // framesets since the feet were seen
  // Its torso (shoulders, hips, camera frame) in the last frameset, to see
  // its own skeleton flip left for right between two framesets; and
  // whether it is held mirrored: it turned so since the last unified torso
  // (a Kinect past about 110 degrees) and has not flipped back.
  Vector3f torso[4];
  int torso_age;  // framesets since torso[] was set
  // How fast its skeleton's root moves (m/s, camera frame) and how fast
  // the body turns (deg/s): whether a side-on tracker view may pair
  // (Process; LeadRate).
  Lead root_lead, turn_lead;
  // Framesets it was kept from pairing only by that rule since it was
  // last calibrated (fusion_calib_report).
  int side_on_wait;
  bool mirror_held;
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
  // Ideal bone lengths (B term of Eq. 1): given, or learned (bones.h).
  BoneLearner bones;
  // The body's facing from the previous frameset (front.h's root normal).
  Vector3f root_n;
  Vector3f root_pos;
  bool root_ok;
  int root_age;          // framesets since root_n was measured
  Vector3f fwd;
  bool fwd_ok;
  // Where the feet point in the world (horizontal, smoothed; its length
  // says how much the cameras agree), and the layout's {ankle, foot}.
  Vector3f feet_fwd, feet_unit;
  int feet[2][2];
  // all_views: side and back views (views.h).
  OtherViews views;
  // The world frame of a self-calibrated rig (world.h).
  WorldFrame world;
  int world_how;          // WorldFrame::k* bits of the last estimate
  int world_settled;      // framesets with every present camera calibrated
  // The cameras used as front in the last frameset that had one, and how
  // many framesets since then have carried them over (Process()).
  uint8_t last_front[MOCAP_MAX_CAMERAS];
  int front_carried;
  bool world_frozen;
  int no_body;            // framesets in a row with no tracked joint
  int rotate_next;
  // A frameset whose depth-only cameras (layout 0) were given a skeleton
  // of every joint NOT_TRACKED (Step()).
  frameset none_fs;
  // align: the frameset with every camera's skeleton at its instant, the
  // unified skeleton's velocities, and the interval each camera was moved
  // over, by frameset (the report is of a frameset up to face_lookahead
  // back).
  frameset aligned_fs;
  AlignParams alp;
  Aligner aligner;
  // noise_weights: each camera's measured noise per joint (combine.h).
  NoiseParams nzp;
  NoiseModel noise;
  int shift_us[16][MOCAP_MAX_CAMERAS];
  // Look-ahead ring.
  Held *held;
  int nheld;
  int64_t steps;
  int64_t drained;  // held framesets processed by fusion_drain()
  fusion_timing timing;
  bool timing_valid;
  // What the last failed call without an err buffer of its own (fusion_step,
  // ...) caught: fusion_last_error().
  char error[FUSION_ERROR_LEN];
};

// ---------------------------------------------------------------- create

namespace {

// The parameters read per frameset, from the configuration (at create and
// on fusion_reconfigure).
void SetParams(fusion *f, const fusion_config *c) {
  f->alp.max_s = c->align_max_ms * 1e-3f;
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
}

// Everything fusion_create() allocates; 0, or a negative errno with err.
int Init(fusion *f, const fusion_config *c, char *err, size_t errlen) {
  f->cfg = *c;
  f->lay = skeleton_layout_get(c->layout);
  f->views.Reset();
  f->world.Reset();
  f->world_how = 0;
  f->world_settled = 0;
  std::memset(f->last_front, 0, sizeof(f->last_front));
  f->front_carried = 0;
  f->world_frozen = false;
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
  SetParams(f, c);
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
    k.feet_cos = k.feet_now = 0.0f;
    k.feet_age = 1 << 20;
    k.torso_age = 1 << 20;
    k.root_lead.prev_us = k.turn_lead.prev_us = 0;
    k.side_on_wait = 0;
    k.root_lead.rate = k.turn_lead.rate = 0.0f;
    k.mirror_held = false;
    std::memset(k.terms, 0, sizeof(k.terms));
    std::memset(k.s2, 0, sizeof(k.s2));
    for (auto &w : k.world) w.setZero();
  }
  f->sel.Reset();
  f->aligner.Reset();
  f->noise.Reset(f->nzp);
  std::memset(f->shift_us, 0, sizeof(f->shift_us));
  const bool bones_ok = f->bones.Init(f->lay, *c);
  f->root_ok = f->fwd_ok = false;
  f->root_age = 0;
  f->root_n.setZero();
  f->root_pos.setZero();
  f->fwd.setZero();
  f->feet_fwd.setZero();
  f->feet_unit.setZero();
  f->feet[0][0] = skeleton_joint_index(f->lay, "ankle_left");
  f->feet[0][1] = skeleton_joint_index(f->lay, "foot_left");
  f->feet[1][0] = skeleton_joint_index(f->lay, "ankle_right");
  f->feet[1][1] = skeleton_joint_index(f->lay, "foot_right");
  if (!bones_ok) {
    std::snprintf(err, errlen, "fusion: out of memory");
    return -ENOMEM;
  }
  if (c->face_detection) {
    f->det.reset(new FaceDetector());
    FaceParams fparams;
    fparams.arena_bytes = static_cast<size_t>(c->face_arena_kb) << 10;
    if (!f->det->Load(c->cascade_dir, fparams, err, errlen)) return -ENOENT;
  }
  if (c->face_lookahead > 0) {
    f->nheld = c->face_lookahead + 1;
    f->held = new (std::nothrow) Held[f->nheld]();
    if (!f->held) {
      std::snprintf(err, errlen, "fusion: out of memory");
      return -ENOMEM;
    }
    for (int h = 0; h < f->nheld; h++) {
      for (int k = 0; k < c->ncameras; k++) {
        f->held[h].depth[k] = static_cast<uint16_t *>(std::malloc(
            sizeof(uint16_t) * MOCAP_MAX_WIDTH * MOCAP_MAX_HEIGHT));
        if (!f->held[h].depth[k]) {
          std::snprintf(err, errlen, "fusion: out of memory (look-ahead)");
          return -ENOMEM;
        }
      }
    }
  }
  return 0;
}

void Destroy(fusion *f) {
  if (f->held) {
    for (int h = 0; h < f->nheld; h++)
      for (int k = 0; k < MOCAP_MAX_CAMERAS; k++) std::free(f->held[h].depth[k]);
    delete[] f->held;
  }
  delete f;
}

// For the entry points without an err buffer of their own.
int GuardError(const char *fn, const fusion *f) {
  return CaughtException(fn, const_cast<fusion *>(f)->error,
                         sizeof(f->error));
}

}  // namespace

extern "C" fusion *fusion_create(const fusion_config *c, char *err,
                                 size_t errlen) {
  char why[200];
  int rc = Guard("fusion_create", err, errlen, [&] {
    return fusion_config_check(c, why, sizeof(why));
  });
  if (rc < 0) {
    if (rc == -EINVAL) std::snprintf(err, errlen, "fusion: %s", why);
    return nullptr;
  }
  fusion *f = new (std::nothrow) fusion();
  if (!f) {
    std::snprintf(err, errlen, "fusion: out of memory");
    return nullptr;
  }
  rc = Guard("fusion_create", err, errlen, [&] { return Init(f, c, err, errlen); });
  if (rc < 0) {
    fusion_destroy(f);
    return nullptr;
  }
  return f;
}

extern "C" int fusion_reconfigure(fusion *f, const fusion_config *c, char *why,
                                  size_t whylen) {
  if (!f || !c) return -EINVAL;
  return Guard("fusion_reconfigure", why, whylen, [&] {
    int rc = fusion_config_check(c, why, whylen);
    if (rc < 0) return rc;
    char restart[512];
    fusion_config_diff(&f->cfg, c, nullptr, 0, restart, sizeof(restart));
    if (restart[0]) {
      std::snprintf(why, whylen, "[fusion] %s: need a restart", restart);
      return -EPERM;
    }
    f->cfg = *c;
    SetParams(f, c);
    return 0;
  });
}

extern "C" void fusion_destroy(fusion *f) {
  if (!f) return;
  char dummy[8];
  Guard("fusion_destroy", dummy, sizeof(dummy), [&] {
    Destroy(f);
    return 0;
  });
}

extern "C" int fusion_set_extrinsics(fusion *f, int camera, const pose *p) {
  if (!f || !p || camera < 0 || camera >= f->cfg.ncameras) return -EINVAL;
  try {
    Matrix3d r;
    Vector3d t;
    if (!PoseToRigid(*p, &r, &t)) return -EINVAL;
    f->calib.SetGiven(camera, r, t);
    return 0;
  } catch (...) {
    return GuardError("fusion_set_extrinsics", f);
  }
}

extern "C" int fusion_get_extrinsics(const fusion *f, int camera, pose *out,
                                     float *residual_m, int *joints_used) {
  if (!f || camera < 0 || camera >= f->cfg.ncameras || !f->calib.Known(camera))
    return -ENOENT;
  try {
    const Matrix3d &r = f->calib.R(camera);
    const Vector3d &t = f->calib.T(camera);
    for (int i = 0; i < 9; i++) out->r[i] = r(i / 3, i % 3);
    for (int i = 0; i < 3; i++) out->t[i] = t(i);
    if (residual_m) *residual_m = f->calib.Residual(camera);
    if (joints_used) *joints_used = f->calib.JointsUsed(camera);
    return 0;
  } catch (...) {
    return GuardError("fusion_get_extrinsics", f);
  }
}

// ---------------------------------------------------------------- step

namespace {

int ValidateFrameset(const fusion *f, const frameset *fs) {
  if (!fs || fs->ncameras != f->cfg.ncameras) return -EINVAL;
  for (int c = 0; c < fs->ncameras; c++) {
    if (!fs->present[c]) continue;
    const camera_frame &cf = fs->cam[c];
    // layout 0: a depth-only camera without a skeleton this frame (its
    // tracker is off or failed); Step() makes it one of NOT_TRACKED joints.
    if (cf.skel.layout != f->cfg.layout && cf.skel.layout != 0) return -EINVAL;
    if (cf.depth || cf.colour) {
      if (cf.k.width < 8 || cf.k.width > MOCAP_MAX_WIDTH || cf.k.height < 8 ||
          cf.k.height > MOCAP_MAX_HEIGHT)
        return -EINVAL;
      if (!(cf.k.fx > 0.0f) || !(cf.k.fy > 0.0f) || !std::isfinite(cf.k.cx) ||
          !std::isfinite(cf.k.cy))
        return -EINVAL;
    }
    for (int j = 0; j < cf.skel.layout; j++) {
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

// A skeleton that tracks the body: enough TRACKED joints to fit a pose.
bool Tracks(const skeleton &s) {
  int n = 0;
  for (int j = 0; j < s.layout; j++) n += s.joint[j].state == JOINT_TRACKED;
  return n >= 6;
}

// The cosine of the angle between the body's forward (its own left across
// hips and shoulders, crossed with its own up) and the direction from its
// root to the camera, in the camera's frame: meaningful only for a
// skeleton that names the body's own left and right (SKELETON_BODY).
bool BodyFacingCos(const skeleton_layout *lay, const skeleton &s, float *cosv,
                   Vector3f *forward = nullptr) {
  auto p = [&](int j) {
    return Vector3f(s.joint[j].pos[0], s.joint[j].pos[1], s.joint[j].pos[2]);
  };
  auto ok = [&](int j) { return s.joint[j].state != JOINT_NOT_TRACKED; };
  // the body's up: to the neck, or to the spine when the image cuts the
  // neck off (a camera close above the actor)
  const int top = ok(lay->neck) ? lay->neck : lay->spine;
  if (!ok(lay->hip_left) || !ok(lay->hip_right) || !ok(lay->root) || !ok(top))
    return false;
  Vector3f left = p(lay->hip_left) - p(lay->hip_right);
  if (ok(lay->shoulder_left) && ok(lay->shoulder_right))
    left += p(lay->shoulder_left) - p(lay->shoulder_right);
  const Vector3f up = p(top) - p(lay->root);
  Vector3f fwd = left.cross(up);
  Vector3f to = -p(lay->root);
  fwd -= fwd.dot(up.normalized()) * up.normalized();
  to -= to.dot(up.normalized()) * up.normalized();
  if (fwd.norm() < 1e-6f || to.norm() < 1e-6f) return false;
  *cosv = fwd.normalized().dot(to.normalized());
  if (forward) *forward = fwd.normalized();
  return true;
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
    float fc;
    if (cf.skel.convention == SKELETON_BODY) {
      // A skeleton that knows which way the body faces (mocapd's tracker):
      // no face test needed, beyond the paper (it faces the camera within
      // 70 degrees).
      if (Tracks(cf.skel) && BodyFacingCos(f->lay, cf.skel, &fc))
        ev[c] = Evidence{fc > 0.34f, FACE_UNKNOWN, 0};
      searched[c] = 1;
      continue;
    }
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
      if (fs->present[c] && fs->cam[c].colour && !searched[c]) detect(c);
    return;
  }
  float need[MOCAP_MAX_CAMERAS];
  for (int c = 0; c < n; c++) {
    need[c] = -1.0f;
    if (!fs->present[c] || !fs->cam[c].colour || searched[c]) continue;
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

// A torso (left shoulder, right shoulder, left hip, right hip) against an
// earlier one, as it came and with left and right exchanged: true when
// exchanged fits clearly better (mean over the 4 joints: under 0.6 x, and
// as it came over 12 cm).
bool TorsoExchanged(const Vector3f cur[4], const Vector3f ref[4]) {
  float as_is = 0.0f, mirrored = 0.0f;
  for (int i = 0; i < 4; i++) {
    as_is += (cur[i] - ref[i]).norm();
    mirrored += (cur[i ^ 1] - ref[i]).norm();
  }
  return as_is > 4 * 0.12f && mirrored < 0.6f * as_is;
}

// Camera c's torso (a skeleton's joints: world or camera[c] frame) into
// out; false when one of them is not tracked.
bool Torso(const skeleton_layout *lay, const skeleton &s, const Vector3f *world,
           Vector3f out[4]) {
  const int torso[4] = {lay->shoulder_left, lay->shoulder_right, lay->hip_left,
                        lay->hip_right};
  for (int i = 0; i < 4; i++) {
    const int j = torso[i];
    if (s.joint[j].state == JOINT_NOT_TRACKED) return false;
    out[i] = world ? world[j]
                   : Vector3f(s.joint[j].pos[0], s.joint[j].pos[1], s.joint[j].pos[2]);
  }
  return true;
}

// Camera c's torso against the last unified one (TorsoExchanged). fresh:
// only against a torso selected in the frameset just before.
bool FlippedAgainstLast(const fusion *f, const frameset *fs, int c,
                        bool fresh = false) {
  const skeleton_layout *lay = f->lay;
  const int torso[4] = {lay->shoulder_left, lay->shoulder_right, lay->hip_left,
                        lay->hip_right};
  Vector3f cur[4], last[4];
  for (int i = 0; i < 4; i++) {
    const int j = torso[i];
    if (!f->sel.have[j] || (fresh && !f->sel.fresh[j])) return false;
    last[i] = f->sel.pos[j];
  }
  return Torso(lay, fs->cam[c].skel, f->cam[c].world, cur) &&
         TorsoExchanged(cur, last);
}

// Whether camera c's own skeleton exchanged left for right since its last
// frameset (TorsoExchanged in its own frame, no pose needed), keeping its
// torso for the next.
bool SelfFlipped(const fusion *f, const frameset *fs, int c, Cam *k) {
  Vector3f cur[4];
  if (!Torso(f->lay, fs->cam[c].skel, nullptr, cur)) {
    if (k->torso_age < (1 << 20)) k->torso_age++;
    return false;
  }
  const bool flipped = k->torso_age <= 2 && TorsoExchanged(cur, k->torso);
  for (int i = 0; i < 4; i++) k->torso[i] = cur[i];
  k->torso_age = 0;
  return flipped;
}

// A camera's pose in the rig: the reference camera's frame.
void RigPose(const fusion *f, int c, Matrix3d *r, Vector3d *t) {
  const int ref = f->cfg.reference_camera;
  const Matrix3d rr = f->calib.R(ref).transpose();
  *r = rr * f->calib.R(c);
  *t = rr * (f->calib.T(c) - f->calib.T(ref));
}

// A self-calibrated rig in the world frame docs/lcm.md promises (world.h):
// the floor from depth now and then, the capture centre from the cameras'
// optical axes; settled once every camera has been calibrated for 10 s.
void PlaceRig(fusion *f, const frameset *fs) {
  if (f->cfg.calibration == FUSION_CALIB_FIXED || f->calib.HasGiven() ||
      f->world_frozen)
    return;
  const int n = f->cfg.ncameras;
  Matrix3d rr[MOCAP_MAX_CAMERAS];
  Vector3d rt[MOCAP_MAX_CAMERAS];
  uint8_t known[MOCAP_MAX_CAMERAS] = {};
  bool all = true;
  for (int c = 0; c < n; c++) {
    known[c] = f->calib.Known(c) && f->calib.State(c) == kCalCalibrated;
    if (fs->present[c] && !known[c]) all = false;
    if (known[c]) RigPose(f, c, &rr[c], &rt[c]);
  }
  if (fs->frame % 15 == 0)
    for (int c = 0; c < n; c++)
      if (known[c] && fs->present[c] && fs->cam[c].depth)
        f->world.AddDepth(fs->cam[c], rr[c], rt[c]);
  f->world_settled = all ? f->world_settled + 1 : 0;
  if (fs->frame % 30 != 0 && f->world_how) return;
  Matrix3d r;
  Vector3d t;
  int how = 0;
  if (!f->world.Estimate(rr, rt, known, n, &r, &t, &how)) return;
  f->calib.SetReferencePose(r, t);
  f->world_how = how;
  if (f->world_settled >= 300) f->world_frozen = true;
}

// A camera's smoothed FeetFacingCos beyond which its feet point at it (or,
// negated, away): cos 73 degrees, clear of profile views' noise.
constexpr float kFeetFacing = 0.3f;
// ... and the cosine above which they do not point away: 93 degrees, 17
// short of where a Kinect's fit turns mirrored (about 110, sensor.c).
constexpr float kFeetNotAway = -0.05f;
// A camera's feet direction is known for this many framesets after it was
// last seen.
constexpr int kFeetAge = 5;
// A sensor skeleton turned further than this from its camera (cosine) is
// side-on, and pairs only as front.
constexpr float kSideOnCos = 0.34f;
// A tracker's skeleton turned further than this from its camera (50 deg:
// its fitted torso read up to 56 deg on idle's side views, never more) is
// side-on, and pairs only while its root moves or the body turns faster
// than these (each over the last kRootTau).
constexpr float kTrackerSideOnCos = 0.64f;
constexpr float kTrackerWalkingMps = 0.25f;
constexpr float kTrackerTurningDps = 30.0f;
constexpr float kRootTau = 0.33f;  // s

// Follows x (null: not seen this frameset, the mean starts afresh next
// time) at utime, and returns the lead's rate: m/s of a position, or, with
// `angular`, deg/s of a direction. 0 before it is known.
float LeadRate(Lead *l, const Vector3f *x, int64_t utime, bool angular) {
  if (!x) {
    l->prev_us = 0;
    return l->rate;
  }
  const int64_t dt = utime - l->prev_us;
  // A direction reversed between two framesets is a skeleton flipped front
  // for back, not a turn: read as one (500 deg/s for 10 framesets), it let
  // idle's side view pair while flipped, calibrated 8.8 cm off (petite).
  const bool flipped = angular && l->prev_us != 0 && x->dot(l->last) < 0.0f;
  l->last = *x;
  if (l->prev_us == 0 || dt <= 0 || dt > 200000 || flipped) {
    l->mean = *x;
    l->rate = 0.0f;
  } else {
    const float a = std::min(1.0f, 1e-6f * dt / kRootTau);
    l->mean += a * (*x - l->mean);
    if (angular) {
      const float n = l->mean.norm();
      const float cosv = n > 1e-6f ? x->dot(l->mean) / n : 1.0f;
      l->rate = std::acos(std::max(-1.0f, std::min(1.0f, cosv))) * 57.29578f /
                kRootTau;
    } else {
      l->rate = (*x - l->mean).norm() / kRootTau;
    }
  }
  l->prev_us = utime;
  return l->rate;
}

// Where the feet point (front.h, FeetFacingCos): per camera in its own
// frame, smoothed over about five framesets; and in the world from every
// posed camera, smoothed alike. Returns the world direction when the
// cameras agree on it (a unit vector), else null.
const Vector3f *FeetForward(fusion *f, const frameset *fs,
                            const uint8_t *posed) {
  constexpr float kKeep = 0.8f;
  Vector3f sum = Vector3f::Zero();
  for (int c = 0; c < f->cfg.ncameras; c++) {
    if (!fs->present[c]) continue;
    const skeleton &s = fs->cam[c].skel;
    float fc = 0.0f;
    Cam &k = f->cam[c];
    if (Tracks(s) && FeetFacingCos(f->lay, f->feet, s, &fc)) {
      k.feet_cos = k.feet_age > kFeetAge ? fc : kKeep * k.feet_cos + (1 - kKeep) * fc;
      k.feet_now = fc;
      k.feet_age = 0;
    } else if (k.feet_age <= kFeetAge) {
      k.feet_age++;  // a Kinect from behind infers the feet: soon unknown
    }
    if (!posed[c]) continue;
    for (int sd = 0; sd < 2; sd++) {
      const int a = f->feet[sd][0], b = f->feet[sd][1];
      if (a < 0 || b < 0 || s.joint[a].state != JOINT_TRACKED ||
          s.joint[b].state != JOINT_TRACKED)
        continue;
      Vector3f d = f->cam[c].world[b] - f->cam[c].world[a];
      d.y() = 0.0f;
      const float len = d.norm();
      if (len > 0.03f && len < 0.35f) sum += d / len;
    }
  }
  if (sum.norm() > 1e-3f) sum.normalize();
  // (first sight, or after the feet were lost for long: at once, so that
  // the stream's first framesets have the feet to decide by too)
  if (f->feet_fwd.norm() < 0.1f)
    f->feet_fwd = sum;
  else
    f->feet_fwd = kKeep * f->feet_fwd + (1 - kKeep) * sum;
  const float agree = f->feet_fwd.norm();
  if (!(agree > 0.5f)) return nullptr;
  f->feet_unit = f->feet_fwd / agree;
  return &f->feet_unit;
}

// A self-calibrated rig whose world frame has not been placed yet.
bool WorldPending(const fusion *f) {
  return f->cfg.calibration != FUSION_CALIB_FIXED && !f->calib.HasGiven() &&
         f->world_how == 0;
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
  uint8_t flipped[MOCAP_MAX_CAMERAS] = {};
  fusion_timing &tm = f->timing;

  // Step 5, second half: the front decision with its sanity checks.
  for (int c = 0; c < n; c++) {
    posed[c] = fs->present[c] && f->calib.Known(c);
    if (posed[c]) WorldJoints(f, fs, c);
  }
  const Vector3f *feet_fwd = FeetForward(f, fs, posed);
  for (int c = 0; c < n; c++) {
    Cam &k = f->cam[c];
    if (!fs->present[c] || !Tracks(fs->cam[c].skel)) {
      k.mirror_held = false;  // it lost the body: it starts afresh
      continue;
    }
    // Flipped back (the actor turned toward it again), or its feet point
    // at it now: no longer mirrored.
    if (SelfFlipped(f, fs, c, &k) ||
        (k.feet_age == 0 && k.feet_now > kFeetFacing))
      k.mirror_held = false;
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
    CrossViewFront(fwd, has_fwd, n, f->fwd_ok ? &f->fwd : nullptr, feet_fwd,
                   xfront, &agreed);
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
    // A tracker that names the body's own left and right can still take
    // the body's front for its back now and then: a skeleton that matches
    // the last unified torso clearly better mirrored is left out.
    if (posed[c] && fs->cam[c].skel.convention == SKELETON_BODY &&
        FlippedAgainstLast(f, fs, c)) {
      front[c] = 0;
      flipped[c] = 1;
    }
  }
  clk->Lap(&tm, FUSION_STAGE_FRONT);

  // Step 6: Eq. 1 for every present camera (the D history needs every frame).
  for (int c = 0; c < n; c++) {
    if (!fs->present[c]) continue;
    ScoreFrame(f->sp, lay, fs->cam[c], fs->frame,
               f->bones.Known() ? f->bones.Ideal() : nullptr, &f->cam[c].hist,
               f->cam[c].terms);
  }
  f->bones.Learn(fs, front);
  clk->Lap(&tm, FUSION_STAGE_SCORE);

  // Step 7: dynamic extrinsic calibration between front cameras.
  const skeleton *skel[MOCAP_MAX_CAMERAS];
  const JointTerms(*terms)[SKELETON_MAX_JOINTS] = nullptr;
  JointTerms all_terms[MOCAP_MAX_CAMERAS][SKELETON_MAX_JOINTS];
  uint8_t cal_ok[MOCAP_MAX_CAMERAS] = {}, anchor[MOCAP_MAX_CAMERAS] = {};
  // While some camera that tracks the body is not calibrated yet, every
  // camera that tracks it may pair, face or no face: cameras 100 degrees or
  // more apart never see the face together, and a camera calibrates
  // through whichever neighbour it shares the person with.
  bool pending = false;
  for (int c = 0; c < n; c++)
    pending |= fs->present[c] && Tracks(fs->cam[c].skel) &&
               f->calib.State(c) != kCalCalibrated;
  for (int c = 0; c < n; c++) {
    skel[c] = &fs->cam[c].skel;
    // The paper's rule: front cameras. Beyond it (calib.h, any_pair): a
    // camera whose skeleton names the body's own left and right, or one
    // with no face evidence at all (no colour, no hint: a skeleton-only
    // recording), pairs whenever it tracks the body, and so does any while
    // a camera is still uncalibrated; a mirrored frameset is told apart by
    // the skeletons themselves. Once every camera is calibrated, a sensor
    // skeleton with face evidence refines only as front (a side view's
    // noise would drag a good pose), and one seen side-on (shoulders and
    // hips turned more than 50 degrees from the camera, either way: where
    // a Kinect's joints jitter and fail) pairs only as front at any time.
    float fc = 0.0f;
    Vector3f body_fwd;
    const bool facing_known =
        BodyFacingCos(lay, fs->cam[c].skel, &fc, &body_fwd);
    const bool side_on =
        fs->cam[c].skel.convention != SKELETON_BODY &&
        !(facing_known && std::fabs(fc) > kSideOnCos);
    // A tracker's skeleton (body convention) seen side-on pairs only while
    // the body moves: walks or turns. Side-on its far limbs are hidden and
    // the near arm pulls the fit toward the camera: on idle (the actor
    // still, facing camera 0) camera 3 at 90 deg was 16.9 cm off per joint,
    // hips 15 cm toward it, TRACKED (1.0-1.1 cm from the front and the
    // back). While the body moves, that pull meets the pair at ever other
    // places and angles and averages out of its least squares; while it
    // stands still it repeats and goes straight into the pose (idle: the
    // side cameras 1.0-1.3 m / 22-30 deg off, reported calibrated). Always
    // left out, side views cost walk 2-3 cm and box (the reference camera
    // side-on, swaying +-30 deg) every camera but the reference.
    // (both measured every frameset: their running means must not skip)
    const joint_sample &root = fs->cam[c].skel.joint[lay->root];
    const Vector3f root_p(root.pos[0], root.pos[1], root.pos[2]);
    const bool here = fs->present[c];
    const float root_mps = LeadRate(
        &f->cam[c].root_lead,
        here && root.state != JOINT_NOT_TRACKED ? &root_p : nullptr,
        fs->cam[c].utime, false);
    const float turn_dps = LeadRate(
        &f->cam[c].turn_lead, here && facing_known ? &body_fwd : nullptr,
        fs->cam[c].utime, true);
    const bool moving =
        root_mps >= kTrackerWalkingMps || turn_dps >= kTrackerTurningDps;
    const bool tracker_side_on =
        fs->cam[c].skel.convention == SKELETON_BODY &&
        !(facing_known && std::fabs(fc) > kTrackerSideOnCos) && !moving;
    // And a sensor skeleton whose feet point away from its camera never
    // pairs (FeetForward): one fitted to the actor's back has its joints on
    // the back surface, and two such cameras agree with each other,
    // mirrored alike, on joints pushed 4-8 cm toward each: measured on a
    // ring of five (no images), cameras 6-29 cm off with back views paired,
    // under 1.1 cm without (docs/fusion.md).
    const bool body = fs->cam[c].skel.convention == SKELETON_BODY;
    // A pair needs one camera known to see the front (an anchor: a face, a
    // tracker that names the body's sides, or feet pointing at it); the
    // other's skeleton then fits the anchor's as it is only if it was not
    // fitted to the back either (the mirror test, calib.cpp), which covers
    // cameras that do not see the feet.
    const bool feet_known = f->cam[c].feet_age <= kFeetAge;
    const float feet_cos = f->cam[c].feet_cos;
    const bool away = !body && feet_known && feet_cos < kFeetNotAway;
    const bool may_pair =
        fs->present[c] && !away &&
        (front[c] ||
         (f->cp.any_pair && Tracks(fs->cam[c].skel) && !side_on &&
          (pending || body || ev[c].value == -1)));
    cal_ok[c] = may_pair && !tracker_side_on;
    // Said in status and the log: an installer sees why a camera stays
    // uncalibrated, and that the actor walking or turning cures it.
    if (f->calib.State(c) == kCalCalibrated)
      f->cam[c].side_on_wait = 0;
    else if (may_pair && tracker_side_on && f->cam[c].side_on_wait < (1 << 30))
      f->cam[c].side_on_wait++;
    anchor[c] = body || ev[c].value == 1 || (feet_known && feet_cos > kFeetFacing);
    std::memcpy(all_terms[c], f->cam[c].terms, sizeof(all_terms[c]));
  }
  terms = all_terms;
  f->calib.Update(cal_ok, skel, terms, nj, anchor);
  PlaceRig(f, fs);
  for (int c = 0; c < n; c++) {
    // Only a calibrated camera's joints enter the unified skeleton: a
    // converging pose may still be wrong (issue 12).
    posed[c] = fs->present[c] && f->calib.Known(c) &&
               f->calib.State(c) == kCalCalibrated;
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
      // (not a skeleton just found mirrored against the last unified
      // torso: taken here it mirrored the unified skeleton, whose root
      // normal then chose the camera opposite, and so on, every other
      // frameset: dance, a tracker reading the body front for back)
      if (!posed[c] || flipped[c]) continue;
      Vector3f v = f->calib.T(c).cast<float>() - f->root_pos;
      v.y() = 0.0f;
      float vn = v.norm();
      front[c] = vn > 1e-3f && f->root_n.dot(v / vn) > f->fp.keep_cos;
      nfront += front[c];
    }
  }
  // (Not at start-up with face evidence and no root normal yet either:
  // sensor skeletons seen from behind are mirrored the same way, so the
  // cameras behind the actor agree with each other as well as those in
  // front; measured: a 90-frameset log fused mirrored from its first frame
  // to its last. The stream starts with the first face or the first
  // skeleton that names the body's own left and right.)
  // With the feet's direction known (FeetForward), the cameras behind the
  // actor no longer pass for those in front, faces to be found or not.
  if (nfront == 0 && (!face_evidence || feet_fwd)) {
    for (int c = 0; c < n; c++)
      if (posed[c])
        has_fwd[c] = SkeletonForward(lay, f->cam[c].world, fs->cam[c].skel,
                                     &fwd[c]);
    CrossViewFront(fwd, has_fwd, n, f->fwd_ok ? &f->fwd : nullptr, feet_fwd,
                   xfront, &agreed);
    for (int c = 0; c < n; c++)
      front[c] = posed[c] && has_fwd[c] && xfront[c] && !flipped[c];
    for (int c = 0; c < n; c++) nfront += front[c];
  }
  // Still none, while the cameras track the body (the face test between
  // two cameras' views, a turn faster than the root normal follows): the
  // last frameset's front cameras stand for up to kFrontCarry framesets,
  // rather than a gap in the stream ("unlikely that the actor was rotated
  // by 90 degrees in a single frame").
  constexpr int kFrontCarry = 6;
  if (nfront == 0 && f->front_carried < kFrontCarry) {
    for (int c = 0; c < n; c++) {
      front[c] = posed[c] && f->last_front[c] && !flipped[c] &&
                 Tracks(fs->cam[c].skel);
      nfront += front[c];
    }
    if (nfront) f->front_carried++;
  } else if (nfront) {
    for (int c = 0; c < n; c++) f->last_front[c] = front[c] && posed[c];
    f->front_carried = 0;
  }
  // And when those lost the body this frameset (a sensor's tracking
  // failure): the cameras that see it from the side, within 100 degrees
  // of the root normal (a Kinect mirrors only past about 110 degrees).
  if (nfront == 0 && f->root_ok) {
    for (int c = 0; c < n; c++) {
      if (!posed[c] || flipped[c] || !Tracks(fs->cam[c].skel)) continue;
      Vector3f v = f->calib.T(c).cast<float>() - f->root_pos;
      v.y() = 0.0f;
      const float vn = v.norm();
      front[c] = vn > 1e-3f && f->root_n.dot(v / vn) > -0.17f;
      nfront += front[c];
    }
  }

  // The sanity check beyond the paper's (its Discussion): a sensor skeleton
  // whose feet point away from its camera was fitted to the actor's back,
  // whatever the face test, the carry-over or the root normal said.
  // Its own smoothed view of the feet lags a fast spin (about 20 degrees a
  // frameset at its peak), so this frameset's says so too. Such a camera,
  // and one that turned mirrored since the last frameset (a Kinect past
  // about 110 degrees: its torso no longer fits the unified one as it is),
  // is held mirrored until its own skeleton flips back, its feet point at
  // it or it loses the body (above): a Kinect from behind soon infers the
  // feet, and its feet alone would let it pass again a few framesets on.
  // And a camera that sees no feet of its own is judged by where the posed
  // cameras see them point in the world.
  for (int c = 0; c < n; c++) {
    Cam &k = f->cam[c];
    if (!fs->present[c] || fs->cam[c].skel.convention == SKELETON_BODY) continue;
    if ((k.feet_age <= kFeetAge &&
         (k.feet_cos < -kFeetFacing || (k.feet_age == 0 && k.feet_now < -kFeetFacing))) ||
        (posed[c] && FlippedAgainstLast(f, fs, c, true)))
      k.mirror_held = true;
    if (k.mirror_held) front[c] = 0;
    if (front[c] && feet_fwd && f->root_ok && posed[c]) {
      Vector3f v = f->calib.T(c).cast<float>() - f->root_pos;
      v.y() = 0.0f;
      const float vn = v.norm();
      if (vn > 1e-3f && feet_fwd->dot(v / vn) < -kFeetFacing) front[c] = 0;
    }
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
  ViewFrame vf;
  vf.lay = lay;
  vf.fs = fs;
  vf.calib = &f->calib;
  for (int c = 0; c < MOCAP_MAX_CAMERAS; c++) {
    vf.world[c] = f->cam[c].world;
    vf.terms[c] = f->cam[c].terms;
  }
  const Facing facing{f->root_ok, f->root_pos, f->root_n};
  uint8_t view[MOCAP_MAX_CAMERAS];
  f->views.Classify(vf, n, f->cfg.all_views != 0, front, posed, f->sel, facing,
                    view);
  for (int c = 0; c < n; c++)
    if (flipped[c]) view[c] = FUSION_VIEW_NONE;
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
          f->views.Sample(vf, c, j, view[c], best >= 0 ? &cand[best] : nullptr,
                          &other[no]))
        no++;
    if (f->cfg.noise_weights) f->noise.Weigh(f->nzp, j, cand, nc, other, no);
    SelectJoint(f->selp, j, cand, nc, other, no, f->parent_of[j], &f->sel,
                &out->joint[j]);
  }
  for (int j = nj; j < SKELETON_MAX_JOINTS; j++) {
    std::memset(&out->joint[j], 0, sizeof(out->joint[j]));
    out->joint[j].camera = -1;
  }
  // INFERRED joints at the ideal bone lengths (bones.h).
  if (f->cfg.inferred_bones && f->bones.Known())
    PlaceInferred(lay, f->bones.Ideal(), out);
  // The lowest foot and the root, for the world frame's floor without
  // depth and the capture centre without axes (world.h), in the rig frame.
  if (!f->world_frozen && !f->calib.HasGiven()) {
    const int ref = f->cfg.reference_camera;
    const Matrix3d rr = f->calib.R(ref).transpose();
    const Vector3d tr = f->calib.T(ref);
    int lowest = -1;
    double lo = 1e9;
    const int feet[4] = {f->lay->hip_left + 3, f->lay->hip_right + 3,
                         f->lay->hip_left + 2, f->lay->hip_right + 2};
    Vector3d up = rr.col(1);  // the world's up in the rig frame
    for (int j : feet) {
      if (out->joint[j].state != JOINT_TRACKED) continue;
      const Vector3d p = rr * (Vector3d(out->joint[j].pos[0], out->joint[j].pos[1],
                                        out->joint[j].pos[2]) - tr);
      const double h = up.dot(p);
      if (h < lo) {
        lo = h;
        lowest = j;
      }
    }
    const unified_joint &rj = out->joint[f->lay->root];
    if (lowest >= 0 && rj.state != JOINT_NOT_TRACKED) {
      const unified_joint &fj = out->joint[lowest];
      f->world.AddBody(rr * (Vector3d(fj.pos[0], fj.pos[1], fj.pos[2]) - tr),
                       rr * (Vector3d(rj.pos[0], rj.pos[1], rj.pos[2]) - tr));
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
    r.shift_us = f->shift_us[fs->frame & 15][c];
    for (int j = 0; j < SKELETON_MAX_JOINTS; j++) r.score[j] = f->cam[c].s2[j];
  }
}

// The fixed-lag smoother (smooth.h) on *out: 1 with the skeleton it
// gives, 0 while it fills (its lag 0: *out as it is).
int Smooth(fusion *f, unified_skeleton *out) {
  if (f->smoother.lag() <= 0) return 1;
  const unified_skeleton fused = *out;
  return f->smoother.Push(fused, out);
}

// The held frameset of step index `index` through steps 5-10, with the
// faces of those held after it known (up to face_lookahead of them).
void ProcessHeld(fusion *f, int64_t index, unified_skeleton *out,
                 StageClock *clk) {
  const int64_t L = f->nheld - 1;
  Held &o = f->held[index % f->nheld];
  int ahead[MOCAP_MAX_CAMERAS];
  for (int c = 0; c < f->cfg.ncameras; c++) {
    ahead[c] = 0;
    for (int64_t k = 1; k <= L && index + k < f->steps; k++)
      if (f->held[(index + k) % f->nheld].ev[c].value == 1) ahead[c] = 1;
  }
  std::memset(out, 0, sizeof(*out));
  Process(f, &o.fs, o.ev, ahead, out, clk);
  f->aligner.Observe(f->alp, *out, out->utime);
}

// What comes out of a step (ready: 1 a skeleton, 0 none yet): -1 when it
// has nobody tracked or the world frame is not placed yet.
int Finish(fusion *f, int ready, unified_skeleton *out) {
  if (ready) {
    int tracked = 0;
    for (int j = 0; j < out->layout; j++)
      tracked += out->joint[j].state != JOINT_NOT_TRACKED;
    if (!tracked) ready = -1;
    // A self-calibrating rig before its world frame is first placed (the
    // floor, the capture centre: world.h) would publish in the reference
    // camera's frame, tens of centimetres and a tilt away from the frame
    // docs/lcm.md promises: nothing rather than that (issue 12).
    if (WorldPending(f)) {
      ready = -1;
      for (int j = 0; j < SKELETON_MAX_JOINTS; j++) {
        std::memset(&out->joint[j], 0, sizeof(out->joint[j]));
        out->joint[j].camera = -1;
      }
    }
  }
  return ready;
}

// align (align.h): each present camera's skeleton moved from its own utime
// to the frameset's, into f->aligned_fs: along the unified skeleton's
// velocities once the camera has a pose (a mirrored back view, as the last
// frameset judged it, takes the mirrored joints'), its own before.
const frameset *Align(fusion *f, const frameset *fs) {
  int *shift = f->shift_us[fs->frame & 15];
  for (int c = 0; c < MOCAP_MAX_CAMERAS; c++) shift[c] = 0;
  if (!f->cfg.align) return fs;
  f->aligned_fs = *fs;
  for (int c = 0; c < fs->ncameras; c++) {
    if (!fs->present[c]) continue;
    // the world frame the unified skeleton is in (WorldJoints)
    const bool posed = f->calib.Known(c);
    const Matrix3f r = posed ? Matrix3f(f->calib.R(c).cast<float>())
                             : Matrix3f::Identity();
    const uint8_t *mirror =
        f->report[c].view == FUSION_VIEW_BACK ? f->lay->mirror : nullptr;
    shift[c] = f->aligner.Shift(f->alp, c, posed ? &r : nullptr, mirror,
                                fs->cam[c].utime, fs->utime,
                                &f->aligned_fs.cam[c].skel);
    f->aligner.ObserveCamera(f->alp, c, fs->cam[c].skel, fs->cam[c].utime);
  }
  return &f->aligned_fs;
}

// fusion_step()'s body.
int Step(fusion *f, const frameset *fs, unified_skeleton *out) {
  int rc = ValidateFrameset(f, fs);
  if (rc < 0) return rc;
  // A present camera with no skeleton (layout 0) is a camera whose joints
  // are all NOT_TRACKED this frame, not a malformed frameset: the rest of
  // the pipeline reads joints up to cfg.layout, so give it those.
  bool none = false;
  for (int c = 0; c < fs->ncameras; c++)
    none |= fs->present[c] && fs->cam[c].skel.layout == 0;
  if (none) {
    f->none_fs = *fs;
    for (int c = 0; c < fs->ncameras; c++) {
      skeleton &s = f->none_fs.cam[c].skel;
      if (!fs->present[c] || s.layout != 0) continue;
      std::memset(&s, 0, sizeof(s));
      s.layout = f->cfg.layout;
      s.convention = SKELETON_SENSOR;
    }
    fs = &f->none_fs;
  }
  StageClock clk;
  StageClock total;
  clk.Start(f->cfg.timing != 0);
  total.Start(f->cfg.timing != 0);
  // (timed with the front stage)
  fs = Align(f, fs);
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
    f->aligner.Observe(f->alp, *out, out->utime);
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
    ProcessHeld(f, f->steps - 1 - L, out, &clk);
  }
  // The fixed-lag smoother (smooth.h), after everything else.
  int ready = Smooth(f, out);
  clk.Lap(&f->timing, FUSION_STAGE_SMOOTH);
  f->timing.face_cascades = cascades;
  ready = Finish(f, ready, out);
  if (f->cfg.timing) {
    double w = NowUs(CLOCK_MONOTONIC), c = NowUs(CLOCK_THREAD_CPUTIME_ID);
    f->timing.wall_us[FUSION_STAGE_TOTAL] = w - total.w0;
    f->timing.cpu_us[FUSION_STAGE_TOTAL] = c - total.c0;
    f->timing_valid = true;
  }
  return ready > 0 ? 0 : ready < 0 ? -ENODATA : -EAGAIN;
}

// fusion_drain()'s body: the held framesets after the newest processed
// (the face look-ahead's, their faces ahead known as far as they go), then
// the smoother's.
int Drain(fusion *f, unified_skeleton *out) {
  StageClock clk;
  clk.Start(false);
  while (f->held) {
    const int64_t L = f->nheld - 1;
    const int64_t next = (f->steps > L ? f->steps - L : 0) + f->drained;
    if (next >= f->steps) break;
    f->drained++;
    ProcessHeld(f, next, out, &clk);
    if (!Smooth(f, out)) continue;  // the smoother filling: the next one
    return Finish(f, 1, out) > 0 ? 0 : -ENODATA;
  }
  if (f->smoother.lag() > 0 && f->smoother.Flush(out))
    return Finish(f, 1, out) > 0 ? 0 : -ENODATA;
  return -ENOENT;
}


}  // namespace

extern "C" int fusion_step(fusion *f, const frameset *fs,
                           unified_skeleton *out) {
  if (!f || !out) return -EINVAL;
  f->error[0] = '\0';
  return Guard("fusion_step", f->error, sizeof(f->error),
               [&] { return Step(f, fs, out); });
}

extern "C" int fusion_drain(fusion *f, unified_skeleton *out) {
  if (!f || !out) return -EINVAL;
  f->error[0] = '\0';
  return Guard("fusion_drain", f->error, sizeof(f->error),
               [&] { return Drain(f, out); });
}

extern "C" const char *fusion_last_error(const fusion *f) {
  return f ? f->error : "";
}

extern "C" int fusion_face_arena(const fusion *f, fusion_arena_stats *out) {
  if (!f || !out) return -EINVAL;
  if (!f->det) return -ENOENT;
  try {
    FaceDetector::ArenaStatsOut s;
    f->det->GetArenaStats(&s);
    *out = fusion_arena_stats{s.bytes, s.high, s.allocs, s.overflows, s.live};
    return 0;
  } catch (...) {
    return GuardError("fusion_face_arena", f);
  }
}

extern "C" int fusion_camera_report(const fusion *f, int camera,
                                    struct fusion_camera_report *out) {
  if (!f || !out || camera < 0 || camera >= f->cfg.ncameras) return -EINVAL;
  *out = f->report[camera];
  return 0;
}

extern "C" int fusion_calibration_report(const fusion *f, int camera,
                                         struct fusion_calib_report *out) {
  if (!f || !out || camera < 0 || camera >= f->cfg.ncameras) return -EINVAL;
  out->state = f->calib.State(camera);
  out->residual_m = f->calib.Residual(camera);
  out->joints_used = f->calib.JointsUsed(camera);
  out->frames = f->calib.Frames(camera);
  out->world = f->calib.HasGiven() ? FUSION_WORLD_GIVEN : f->world_how;
  out->mirrored = f->calib.Mirrored();
  out->side_on_wait = f->cam[camera].side_on_wait;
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
  try {
    if (f->bones.Known()) {
      std::memcpy(out, f->bones.Ideal(), sizeof(float) * f->lay->nbones);
      return 1;
    }
    skeleton_ideal_bone_lengths(f->lay, 1.75f, out);
    return 0;
  } catch (...) {
    return GuardError("fusion_ideal_bones", f);
  }
}

extern "C" int fusion_save_calibration(const fusion *f, const char *path,
                                       char *err, size_t errlen) {
  if (!f || !path) return -EINVAL;
  return Guard("fusion_save_calibration", err, errlen, [&] {
    return SaveCalibrationFile(f->calib, f->cfg.ncameras, path, err, errlen);
  });
}

extern "C" int fusion_load_calibration(fusion *f, const char *path, char *err,
                                       size_t errlen) {
  if (!f || !path) return -EINVAL;
  return Guard("fusion_load_calibration", err, errlen, [&] {
    return LoadCalibrationFile(&f->calib, f->cfg.ncameras, path, err, errlen);
  });
}
