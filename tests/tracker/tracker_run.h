// tracker_run.h - run the simulator's depth through one tracker per camera
// and measure it against the ground truth (shared by the tracker tests;
// header-only, test code).
#ifndef MOCAP_TESTS_TRACKER_RUN_H
#define MOCAP_TESTS_TRACKER_RUN_H

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "drivers/sim/sim.h"
#include "tracker/tracker.h"
#include "tracker/debug.h"

struct TrackerRun {
  bool ok = false;
  char err[256] = "";
  int frames = 0, ncams = 0;
  // Per camera, over frames where it faces the actor within `faced_deg`:
  double err_sum[MOCAP_MAX_CAMERAS] = {};   // tracker, m, over reported joints
  int err_n[MOCAP_MAX_CAMERAS] = {};
  double kin_sum[MOCAP_MAX_CAMERAS] = {};   // the sim's Kinect-like skeleton
  int kin_n[MOCAP_MAX_CAMERAS] = {};
  int faced_frames[MOCAP_MAX_CAMERAS] = {};
  int faced_tracked[MOCAP_MAX_CAMERAS] = {};  // ... with a skeleton
  int swapped[MOCAP_MAX_CAMERAS] = {};        // left/right swapped frames
  // All frames where the actor is in view of the camera:
  int present_frames[MOCAP_MAX_CAMERAS] = {};
  int present_tracked[MOCAP_MAX_CAMERAS] = {};
  int ghost_frames = 0;                       // skeleton while nobody there
  // Side views (the camera 60-120 degrees round the body): joints whose true
  // place is more than 12 cm behind the body's middle (the far side, hidden
  // by the near one while the body stands square), and of them TRACKED.
  int side_far_n[MOCAP_MAX_CAMERAS] = {};
  int side_far_tracked[MOCAP_MAX_CAMERAS] = {};
  double side_far_share(int c) const {
    return side_far_n[c] ? static_cast<double>(side_far_tracked[c]) / side_far_n[c]
                         : NAN;
  }
  // Framesets with the actor in some camera's view once acquired (since
  // they last came in), and those in which some camera gave a skeleton.
  int covered_sets = 0, covered_with = 0;
  // Acquisition: frames from the actor coming into a camera's view (after
  // being out of it) until that camera's tracker reports a skeleton.
  std::vector<int> acquire_frames;
  int entries = 0;
  std::vector<double> cost_us;                // per camera frame
  std::vector<double> frame_err;              // per faced camera frame, m
  int acquisitions = 0, losses = 0;
  double height_est[MOCAP_MAX_CAMERAS] = {};
  double zbias_sum[MOCAP_MAX_CAMERAS] = {};     // signed depth error, m
  double joint_zsum[SKELETON_MAX_JOINTS] = {};  // the same per joint
  double zbias(int c) const { return err_n[c] ? zbias_sum[c] / err_n[c] : NAN; }
  double joint_sum[SKELETON_MAX_JOINTS] = {};
  int joint_n[SKELETON_MAX_JOINTS] = {};
  double mpjpe(int c) const { return err_n[c] ? err_sum[c] / err_n[c] : NAN; }
  double kinect(int c) const { return kin_n[c] ? kin_sum[c] / kin_n[c] : NAN; }
  double worst() const {
    double w = 0;
    for (int c = 0; c < ncams; c++)
      if (err_n[c]) w = std::max(w, mpjpe(c));
    return w;
  }
  double Percentile(double q) const {
    if (cost_us.empty()) return 0;
    std::vector<double> v = cost_us;
    std::sort(v.begin(), v.end());
    size_t i = static_cast<size_t>(q * (v.size() - 1));
    return v[i];
  }
};

// Mean joint distance between a skeleton and truth (camera frame), over
// joints the skeleton reports (not NOT_TRACKED); and whether it is closer
// mirrored (left and right swapped).
static inline double SkelError(const skeleton &s, const skeleton &truth_cam,
                               int *n, bool *swapped) {
  const skeleton_layout *l = skeleton_layout_get(truth_cam.layout);
  double e = 0, em = 0;
  int k = 0;
  for (int j = 0; j < l->njoints; j++) {
    // joints the tracker reports, where the truth has the joint (not
    // hidden beyond a wall of the room)
    if (s.joint[j].state == JOINT_NOT_TRACKED ||
        truth_cam.joint[j].state == JOINT_NOT_TRACKED)
      continue;
    const float *p = s.joint[j].pos, *q = truth_cam.joint[j].pos,
                *m = truth_cam.joint[l->mirror[j]].pos;
    e += std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                   (p[2] - q[2]) * (p[2] - q[2]));
    em += std::sqrt((p[0] - m[0]) * (p[0] - m[0]) + (p[1] - m[1]) * (p[1] - m[1]) +
                    (p[2] - m[2]) * (p[2] - m[2]));
    k++;
  }
  *n = k;
  if (swapped) *swapped = k > 0 && em < 0.7 * e;
  return e;
}

// opts: "key=value ..." for [sim]; topts the same for [tracker].
static inline bool RunTracker(const char *scenario, int ncams, int frames,
                              uint64_t seed, const char *opts,
                              const char *topts, TrackerRun *res,
                              float faced_deg = 60.0f, int verbose = 0) {
  sim_options so;
  sim_options_default(&so);
  char why[256];
  std::snprintf(so.scenario, sizeof(so.scenario), "%s", scenario);
  so.ncameras = ncams;
  so.frames = frames;
  so.seed = seed;
  // Simultaneous sampling: each camera's skeleton is compared with the
  // truth at the frameset's instant, and with issue 17's default offsets a
  // camera samples 1-7 ms from it (opts may set sample_offsets_us again).
  for (int c = 0; c < MOCAP_MAX_CAMERAS; c++) so.sample_offset_us[c] = 0;
  so.sample_jitter_us = 0;
  const char *build = std::getenv("BUILD");
  std::snprintf(so.face_image, sizeof(so.face_image), "%s/share/face.ppm",
                build ? build : "build");
  tracker_config tc;
  tracker_config_default(&tc, 20);
  auto apply = [&](const char *list, bool trk) {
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
      int rc = trk ? tracker_config_set(&tc, k.c_str(), v.c_str(), why, sizeof(why))
                   : sim_options_set(&so, k.c_str(), v.c_str(), why, sizeof(why));
      if (rc < 0) {
        std::snprintf(res->err, sizeof(res->err), "%s: %s", k.c_str(), why);
        return false;
      }
    }
    return true;
  };
  if (!apply(opts, false) || !apply(topts, true)) return false;
  tc.layout = so.layout;
  sim *sm = sim_create(&so, res->err, sizeof(res->err));
  if (!sm) return false;
  tracker *tr[MOCAP_MAX_CAMERAS] = {};
  for (int c = 0; c < ncams; c++) {
    tr[c] = tracker_create(&tc, res->err, sizeof(res->err));
    if (!tr[c]) {
      sim_destroy(sm);
      return false;
    }
  }
  res->ncams = ncams;
  frameset *fs = new frameset();
  skeleton truth;
  int since_entry[MOCAP_MAX_CAMERAS];
  bool was_inview[MOCAP_MAX_CAMERAS] = {};
  bool acquired = false;
  for (int c = 0; c < MOCAP_MAX_CAMERAS; c++) since_entry[c] = -1;
  for (int i = 0; i < frames; i++) {
    if (sim_next(sm, fs, &truth) < 0) break;
    bool actor_there = sim_actor_present(sm) &&
                       truth.joint[0].state != JOINT_NOT_TRACKED;
    bool set_inview = false, set_has = false;
    for (int c = 0; c < ncams; c++) {
      if (!fs->present[c]) continue;
      camera_frame f = fs->cam[c];
      skeleton kin;  // the simulator's Kinect-like skeleton, for comparison
      sim_kinect_skeleton(sm, c, &kin);
      skeleton out;
      tracker_report rep;
      tracker_step(tr[c], &f, &out, &rep);
      res->cost_us.push_back(static_cast<double>(rep.cost_us));
      pose ext;
      sim_extrinsics(sm, c, &ext);
      skeleton tc_cam = truth;
      for (int j = 0; j < truth.layout; j++)
        pose_apply_inverse(&ext, truth.joint[j].pos, tc_cam.joint[j].pos);
      // The actor in view of this camera: its root projects into the image.
      float u, v;
      const intrinsics &k = f.k;
      // The actor is there for this camera when its root is in the image
      // and within the sensor's rated working range (the tracker's
      // max_body_range, 4.5 m by default).
      const bool inview = actor_there &&
          camera_project(&k, tc_cam.joint[0].pos, &u, &v) == 0 && u >= 0 &&
          v >= 0 && u < k.width && v < k.height &&
          tc_cam.joint[0].pos[2] < tc.max_body_range_m;
      bool has = false;
      for (int j = 0; j < out.layout; j++)
        has |= out.joint[j].state != JOINT_NOT_TRACKED;
      if (!actor_there && has) res->ghost_frames++;
      if (inview && !was_inview[c]) {
        since_entry[c] = 0;
        res->entries++;
      }
      was_inview[c] = inview;
      if (since_entry[c] >= 0) {
        if (has) {
          res->acquire_frames.push_back(since_entry[c]);
          since_entry[c] = -1;
        } else if (!inview) {
          since_entry[c] = -1;  // left again before it was acquired
        } else {
          since_entry[c]++;
        }
      }
      set_inview |= inview;
      set_has |= has && inview;
      if (inview) {
        res->present_frames[c]++;
        res->present_tracked[c] += has;
      }
      const double facing = sim_facing_deg(sm, c);
      if (inview && has && facing >= 60.0 && facing <= 120.0)
        for (int j = 0; j < out.layout; j++)
          if (tc_cam.joint[j].pos[2] > tc_cam.joint[0].pos[2] + 0.12f &&
              out.joint[j].state != JOINT_NOT_TRACKED) {
            res->side_far_n[c]++;
            res->side_far_tracked[c] += out.joint[j].state == JOINT_TRACKED;
          }
      if (!inview || facing > faced_deg) continue;
      res->faced_frames[c]++;
      res->faced_tracked[c] += has;
      int n = 0;
      bool sw = false;
      double e = SkelError(out, tc_cam, &n, &sw);
      if (n) {
        res->frame_err.push_back(e / n);
        res->err_sum[c] += e;
        res->err_n[c] += n;
        res->swapped[c] += sw;
        for (int j = 0; j < out.layout; j++) {
          if (out.joint[j].state == JOINT_NOT_TRACKED ||
              tc_cam.joint[j].state == JOINT_NOT_TRACKED)
            continue;
          const float *p = out.joint[j].pos, *q = tc_cam.joint[j].pos;
          res->zbias_sum[c] += p[2] - q[2];
          res->joint_zsum[j] += p[2] - q[2];
          res->joint_sum[j] += std::sqrt((p[0] - q[0]) * (p[0] - q[0]) +
                                         (p[1] - q[1]) * (p[1] - q[1]) +
                                         (p[2] - q[2]) * (p[2] - q[2]));
          res->joint_n[j]++;
        }
      }
      if (kin.layout) {
        int kn = 0;
        double ke = SkelError(kin, tc_cam, &kn, nullptr);
        res->kin_sum[c] += ke;
        res->kin_n[c] += kn;
      }
      if (verbose > 1) {
        float em = 0, et = 0;
        if (verbose > 2) tracker_debug_energy(tr[c], &tc_cam, &em, &et);
        std::printf("  dist %.2f f%d c%d facing %.0f err %.3f st %d res %.3f pts %d "
                    "face %.0f h %.2f in %d sil %d E %.5f Etruth %.5f cue %.2f\n", tc_cam.joint[0].pos[2], i, c, facing, n ? e / n : -1.0,
                    rep.state, rep.residual_m, rep.points, rep.facing_deg,
                    rep.height_m, rep.inliers, rep.silhouette_misses, em, et, rep.colour_cue);
      }
    }
    // (acquired: some camera gave a skeleton since the actor last came in)
    if (!actor_there) acquired = false;
    if (set_inview && acquired) {
      res->covered_sets++;
      res->covered_with += set_has;
    }
    acquired |= set_has;
    res->frames++;
  }
  for (int c = 0; c < ncams; c++) {
    tracker_report rep;
    skeleton junk;
    tracker_step(tr[c], nullptr, &junk, &rep);  // -EINVAL; the report stays
    res->acquisitions += rep.acquisitions;
    res->losses += rep.losses;
    res->height_est[c] = rep.height_m;
    tracker_destroy(tr[c]);
  }
  delete fs;
  sim_destroy(sm);
  res->ok = res->frames == frames;
  return res->ok;
}

#endif  // MOCAP_TESTS_TRACKER_RUN_H
