// scenario.h - run the simulator through fusion and the evaluation (shared
// by the scenario tests; header-only, test code).
#ifndef MOCAP_TESTS_FUSION_SCENARIO_H
#define MOCAP_TESTS_FUSION_SCENARIO_H

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "drivers/sim/sim.h"
#include "fusion/cloud.h"
#include "fusion/eval.h"
#include "fusion/fusion.h"
#include "tracker/tracker.h"

// The angle between two poses' rotations, degrees.
static inline double AngleDeg(const pose &a, const pose &b) {
  double tr = 0;
  for (int i = 0; i < 3; i++)
    for (int k = 0; k < 3; k++) tr += a.r[3 * k + i] * b.r[3 * k + i];
  double c = (tr - 1.0) / 2.0;
  c = c > 1 ? 1 : c < -1 ? -1 : c;
  return std::acos(c) * 180.0 / M_PI;
}

// Where a self-placed world frame's origin sits on the floor and which way
// is +z are conventions (the simulator: its rig's centre, toward camera 0;
// fusion: under the point nearest the cameras' optical axes, toward the
// reference camera, docs/lcm.md), and tilted cameras' axes do not meet over
// the rig's centre. RigToTruth finds the turn about the vertical and the
// shift along the floor (3 degrees of freedom, least squares over the
// calibrated cameras' positions: nothing from the body, so a mirrored
// skeleton cannot pull it) that takes the solved rig onto the truth; the
// floor's tilt and height and every camera's pose relative to the others
// stay as solved. have[c] (out, may be NULL): camera c is calibrated; got[c]
// its solved pose. Returns false with no calibrated camera.
struct RigFit {
  double yaw = 0, ox = 0, oz = 0;  // p' = Ry(yaw) p + (ox, 0, oz)
  void Apply(float p[3]) const {
    const double c = std::cos(yaw), s = std::sin(yaw), x = p[0], z = p[2];
    p[0] = static_cast<float>(c * x - s * z + ox);
    p[2] = static_cast<float>(s * x + c * z + oz);
  }
  void Apply(pose *g) const {
    const double c = std::cos(yaw), s = std::sin(yaw);
    const pose o = *g;
    for (int k = 0; k < 3; k++) {  // rows x and z of Ry * R
      g->r[0 + k] = c * o.r[0 + k] - s * o.r[6 + k];
      g->r[6 + k] = s * o.r[0 + k] + c * o.r[6 + k];
    }
    g->t[0] = c * o.t[0] - s * o.t[2] + ox;
    g->t[2] = s * o.t[0] + c * o.t[2] + oz;
  }
};

static inline bool RigToTruth(fusion *fu, const pose *truth, int ncams,
                              RigFit *fit, bool *have = nullptr,
                              pose *got = nullptr) {
  pose g[MOCAP_MAX_CAMERAS];
  bool h[MOCAP_MAX_CAMERAS] = {};
  double sx = 0, sz = 0, tx = 0, tz = 0;
  int nk = 0;
  for (int c = 0; c < ncams; c++) {
    fusion_calib_report cr;
    float res = 0;
    int used = 0;
    fusion_calibration_report(fu, c, &cr);
    h[c] = cr.state == FUSION_CALIB_CALIBRATED &&
           fusion_get_extrinsics(fu, c, &g[c], &res, &used) == 0;
    if (have) have[c] = h[c];
    if (got) got[c] = g[c];
    if (!h[c]) continue;
    sx += g[c].t[0];
    sz += g[c].t[2];
    tx += truth[c].t[0];
    tz += truth[c].t[2];
    nk++;
  }
  *fit = RigFit();
  if (!nk) return false;
  sx /= nk, sz /= nk, tx /= nk, tz /= nk;
  double a = 0, b = 0;
  for (int c = 0; c < ncams; c++) {
    if (!h[c]) continue;
    const double px = g[c].t[0] - sx, pz = g[c].t[2] - sz;
    const double qx = truth[c].t[0] - tx, qz = truth[c].t[2] - tz;
    a += px * qx + pz * qz;
    b += px * qz - pz * qx;
  }
  fit->yaw = std::atan2(b, a);
  if (nk == 1) {
    // One camera: its own optical axis gives the turn (column 2 of R).
    for (int c = 0; c < ncams; c++) {
      if (!h[c]) continue;
      const double ga = std::atan2(g[c].r[2], g[c].r[8]);
      const double ta = std::atan2(truth[c].r[2], truth[c].r[8]);
      fit->yaw = -(ta - ga);
    }
  }
  fit->ox = tx - (std::cos(fit->yaw) * sx - std::sin(fit->yaw) * sz);
  fit->oz = tz - (std::sin(fit->yaw) * sx + std::cos(fit->yaw) * sz);
  return true;
}

struct ScenarioResult {
  bool ok = false;
  char err[256] = "";
  int frames = 0;
  int ncams = 0;
  int back_frames[MOCAP_MAX_CAMERAS] = {};   // sim: mirrored skeleton
  int back_judged[MOCAP_MAX_CAMERAS] = {};   // ... and judged not front
  int uni_missing = 0;                       // unified joints with camera -1
  // all_views: camera-framesets used as side / back views, and those whose
  // use contradicts the sim's skeleton (a side view that was mirrored, a
  // back view that was not): each would put a limb on the wrong side.
  int side_views = 0, back_views = 0, wrong_views = 0;
  std::vector<int64_t> swapped_frames;  // unified left/right swapped (truth)
  // Framesets from eval_from on, and those that gave a unified skeleton
  // with 10 or more joints tracked or inferred (published); of those, the
  // ones with no joint TRACKED (every joint inferred: a back view's joints
  // before its surface depth is learned, views.h).
  int evaluated = 0, covered = 0, covered_inferred = 0;
};

// opts: extra "key=value" pairs for the simulator, separated by spaces;
// fopts: same for [fusion]. given_poses: 1 = all true extrinsics, 0 = only
// the reference camera's (self-calibration), -1 none (self-calibration and
// the world frame from the floor, as a new rig). Frames without a skeleton
// ([sim] sensor_skeleton = no, as a Kinect on Linux) go through one of
// mocapd's trackers per camera first, as [tracker] enable = auto does.
// eval_from: framesets before it are fused but not evaluated. With
// given_poses -1 the unified skeleton is taken into the truth's world by
// RigToTruth before it is evaluated.
// width: 320 (x240) or 640 (x480; the real face detector needs it: at
// 320x240 a face at 2.5 m is 14 px, below the cascades' 20-24 px windows).
// face_hints: 1 = stand in for a working face detector at the capture node:
// each frame's face hint is FRONTAL when the sim's truth says the actor
// faces the camera within 75 degrees, with 10 % seeded misses (the paper's
// detector misses some frames too), NONE otherwise.
static inline bool RunScenario(const char *scenario, int ncams, int frames,
                               uint64_t seed, const char *opts,
                               const char *fopts, int given_poses,
                               mocap::Evaluator *ev, ScenarioResult *res,
                               fusion **keep = nullptr, int face_hints = 0,
                               int width = 320, int eval_from = 0) {
  uint64_t miss_rng = seed * 2654435761u + 1;
  sim_options so;
  sim_options_default(&so);
  char why[256];
  std::snprintf(so.scenario, sizeof(so.scenario), "%s", scenario);
  so.ncameras = ncams;
  so.width = width;
  so.height = width * 3 / 4;
  so.frames = 0;  // unbounded: the loop below runs the look-ahead's steps more
  so.seed = seed;
  const char *build = std::getenv("BUILD");
  std::snprintf(so.face_image, sizeof(so.face_image), "%s/share/face.ppm",
                build ? build : "build");
  auto apply = [&](const char *list, bool fusion_keys, fusion_config *fc) {
    if (!list) return true;
    std::string s(list);
    size_t p = 0;
    while (p < s.size()) {
      size_t e = s.find(' ', p);
      if (e == std::string::npos) e = s.size();
      std::string kv = s.substr(p, e - p);
      p = e + 1;
      if (kv.empty()) continue;
      size_t eq = kv.find('=');
      std::string k = kv.substr(0, eq), v = kv.substr(eq + 1);
      int rc = fusion_keys ? fusion_config_set(fc, k.c_str(), v.c_str(), why, sizeof(why))
                           : sim_options_set(&so, k.c_str(), v.c_str(), why, sizeof(why));
      if (rc < 0) {
        std::snprintf(res->err, sizeof(res->err), "%s: %s", k.c_str(), why);
        return false;
      }
    }
    return true;
  };
  if (!apply(opts, false, nullptr)) return false;
  sim *sm = sim_create(&so, res->err, sizeof(res->err));
  if (!sm) return false;
  fusion_config fc;
  fusion_config_default(&fc, ncams, 20);
  if (!apply(fopts, true, &fc)) {
    sim_destroy(sm);
    return false;
  }
  fusion *fu = fusion_create(&fc, res->err, sizeof(res->err));
  if (!fu) {
    sim_destroy(sm);
    return false;
  }
  pose truth_pose[MOCAP_MAX_CAMERAS];
  frameset *fs = new frameset();
  skeleton truth;
  for (int c = 0; c < ncams; c++) sim_extrinsics(sm, c, &truth_pose[c]);
  for (int c = 0; c < ncams; c++)
    if (given_poses > 0 || (given_poses == 0 && c == fc.reference_camera))
      fusion_set_extrinsics(fu, c, &truth_pose[c]);
  mocap::Cloud cloud;
  // The evaluation's cloud samples every cstride-th pixel: about 77 k
  // points per camera whatever the resolution.
  const int cstride = width >= 640 ? 2 : 1;
  cloud.Init(static_cast<size_t>(ncams) * so.width * so.height);
  mocap::EvalOptions eo;
  eo.cloud_stride = 2;
  res->ncams = ncams;
  ev->Init(20, ncams, nullptr, eo);
  // Each frameset's evaluation data waits until fusion outputs its unified
  // skeleton, face_lookahead + smooth_lookahead steps later; `frames`
  // framesets are evaluated, so that many steps more are run.
  const int lag = fc.face_lookahead + fc.smooth_lookahead;
  mocap::EvalHold hold;
  hold.Init(lag);
  std::vector<uint8_t> back(static_cast<size_t>(frames + lag) * MOCAP_MAX_CAMERAS);
  tracker *trk[MOCAP_MAX_CAMERAS] = {};
  for (int i = 0; i < frames + lag; i++) {
    int rc = sim_next(sm, fs, &truth);
    if (rc < 0) break;
    for (int c = 0; c < ncams; c++) {
      if (!fs->present[c] || fs->cam[c].skel.layout != 0) continue;
      if (!trk[c]) {
        tracker_config tc;
        tracker_config_default(&tc, so.layout);
        trk[c] = tracker_create(&tc, res->err, sizeof(res->err));
        if (!trk[c]) break;
      }
      tracker_step(trk[c], &fs->cam[c], &fs->cam[c].skel, nullptr);
    }
    for (int c = 0; c < ncams; c++) sim_extrinsics(sm, c, &truth_pose[c]);
    if (face_hints) {
      for (int c = 0; c < ncams; c++) {
        miss_rng = miss_rng * 6364136223846793005ull + 1442695040888963407ull;
        bool miss = (miss_rng >> 33) % 10 == 0;
        fs->cam[c].face = sim_facing_deg(sm, c) < 75.0 && !miss ? FACE_FRONTAL : FACE_NONE;
      }
    }
    mocap::EvalFrame f;
    f.frame = fs->frame;
    f.have_truth = true;
    f.truth = truth;
    f.ncams = ncams;
    for (int c = 0; c < ncams; c++) {
      f.present[c] = fs->present[c];
      struct sim_cam_truth st;
      sim_camera_truth(sm, c, &st);
      f.facing_deg[c] = static_cast<float>(st.facing_deg);
      back[static_cast<size_t>(i) * MOCAP_MAX_CAMERAS + c] = static_cast<uint8_t>(st.back_facing);
      if (fs->present[c]) {
        f.cam[c] = fs->cam[c].skel;
        for (int j = 0; j < 20; j++)
          pose_apply(&truth_pose[c], fs->cam[c].skel.joint[j].pos, f.cam[c].joint[j].pos);
      }
    }
    hold.Hold(fs->frame, f, fs->cam, truth_pose);
    unified_skeleton u;
    rc = fusion_step(fu, fs, &u);
    if (rc == -EAGAIN) continue;  // the look-ahead filling
    // -ENODATA: nobody tracked this frameset; u has every joint NOT_TRACKED
    if (rc < 0 && rc != -ENODATA) {
      std::snprintf(res->err, sizeof(res->err), "fusion_step: %d", rc);
      break;
    }
    // The report is of the frameset fusion processed last (r.frame).
    for (int c = 0; c < ncams; c++) {
      struct fusion_camera_report r;
      fusion_camera_report(fu, c, &r);
      hold.Judge(r.frame, c, r.front != 0);
      const bool mirrored = r.frame >= 0 && r.frame < frames + lag &&
                            back[static_cast<size_t>(r.frame) * MOCAP_MAX_CAMERAS + c];
      res->side_views += r.view == FUSION_VIEW_SIDE;
      res->back_views += r.view == FUSION_VIEW_BACK;
      res->wrong_views += (r.view == FUSION_VIEW_SIDE && mirrored) ||
                          (r.view == FUSION_VIEW_BACK && !mirrored);
    }
    mocap::EvalHold::Slot *out = hold.Find(u.frame);
    if (!out || u.frame < 0 || u.frame >= frames + lag) {
      std::snprintf(res->err, sizeof(res->err), "unified frame %lld not held",
                    static_cast<long long>(u.frame));
      break;
    }
    mocap::EvalFrame &e = out->f;
    if (given_poses < 0) {
      // A world frame the rig placed itself: the truth's by the fit above,
      // from the calibration as it stands when this frameset comes out.
      RigFit fit;
      RigToTruth(fu, truth_pose, ncams, &fit);
      for (int j = 0; j < u.layout; j++) fit.Apply(u.joint[j].pos);
    }
    e.uni = u;
    for (int c = 0; c < ncams; c++) {
      if (e.present[c] && back[static_cast<size_t>(u.frame) * MOCAP_MAX_CAMERAS + c]) {
        res->back_frames[c]++;
        res->back_judged[c] += !e.judged_front[c];
      }
    }
    for (int j = 0; j < 20; j++) res->uni_missing += u.joint[j].camera < 0;
    // The actor's points of the paper's unified cloud (the front cameras'
    // depth in the world): above a floor cut (5 cm over the world's floor
    // plane, y = 0) and within 1 m of the unified root's vertical axis (the
    // room's walls and furniture left out); no truth involved.
    mocap::DepthView views[MOCAP_MAX_CAMERAS];
    const int nv = mocap::EvalHold::FrontViews(*out, views);
    e.cloud = nullptr;
    e.npoints = 0;
    if (u.joint[V1_HIP_CENTER].camera >= 0 && nv > 0) {
      const float *root = u.joint[V1_HIP_CENTER].pos;
      cloud.Build(views, nv, cstride, 0.05f, root[0], root[2], 1.0f);
      e.cloud = cloud.xyz();
      e.npoints = static_cast<int>(cloud.size());
    }
    // (the first eval_from framesets run but are not evaluated: a new rig
    // calibrating itself)
    if (u.frame >= eval_from) {
      int have = 0, tracked = 0;
      for (int j = 0; j < u.layout; j++) {
        have += u.joint[j].state != JOINT_NOT_TRACKED;
        tracked += u.joint[j].state == JOINT_TRACKED;
      }
      res->evaluated++;
      res->covered += rc == 0 && have >= 10;
      res->covered_inferred += rc == 0 && have >= 10 && tracked == 0;
      ev->Add(e);
      skeleton us;
      us.layout = u.layout;
      for (int j = 0; j < u.layout; j++) {
        std::memcpy(us.joint[j].pos, u.joint[j].pos, sizeof(us.joint[j].pos));
        us.joint[j].state = u.joint[j].state;
      }
      if (mocap::LeftRightSwapped(skeleton_layout_get(u.layout), us, e.truth))
        res->swapped_frames.push_back(u.frame);
    }
    res->frames++;
  }
  delete fs;
  for (int c = 0; c < MOCAP_MAX_CAMERAS; c++) tracker_destroy(trk[c]);
  sim_destroy(sm);
  if (keep)
    *keep = fu;
  else
    fusion_destroy(fu);
  res->ok = res->frames == frames;
  return res->ok;
}

#endif  // MOCAP_TESTS_FUSION_SCENARIO_H
