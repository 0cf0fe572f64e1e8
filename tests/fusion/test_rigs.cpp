// test_rigs.cpp - the rig matrix of issue 12: calibration from nothing on
// rigs unlike the simulator's default one (no extrinsics given, not even
// the reference camera's: the world frame from the floor and the cameras'
// axes, scenario.h given_poses = -1), with the sensors' own skeletons (the
// Kinect SDK's, mirrored from behind), each rig with and without images:
//  - without: no colour and no face hints, every frame's face "not
//    decided" (-1), as a skeleton-only recording (Kinect v2, Azure);
//  - with: depth and colour at 640x480, the real face cascades.
// The matrix: 3 cameras 120 deg apart; 4 unevenly spaced (gaps 40-150 deg)
// at heights 0.8-2.2 m with tilts up to 20 deg; 5 in a ring; 6 at mixed
// heights; actors walking, turning, squatting (crouch) and spinning, of
// several shapes; seeds fixed. Checked for every run, after 20 s (600
// framesets):
//  - every camera reported calibrated is within 3 cm / 2 deg of the truth
//    (a wrong calibration is never reported as calibrated);
//  - at least 3 of every 4 cameras are calibrated (a rig mostly unused
//    fails too);
//  - no unified frame from 5 s on has left and right swapped (against the
//    truth, after the solved world is turned and shifted onto the truth's:
//    scenario.h RigToTruth);
//  - from 5 s on, >= 98 % of the framesets give a unified skeleton (with
//    10 or more joints tracked or inferred; how many had every joint
//    inferred is printed with it);
//  - skeletons only cost at most 10 % in unified MPJPE against the same
//    run with images.
// Each in both profiles, with the [fusion] keys etc/mocapd.conf ships: live,
// and recording (the look-ahead smoother). Measured and printed: the
// unified MPJPE.
// Runs go two at a time, on the machine's two cores. `test_rigs 1s 2ir`
// runs only rig 1 without images (both profiles) and rig 2 with images,
// recording (Wanted below).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "tests/fusion/scenario.h"
#include "tests/harness.h"

namespace {

constexpr int kFrames = 600, kSettle = 150;

struct Rig {
  const char *name;
  const char *scenario;
  int ncams;
  const char *sim;  // [sim] keys, space-separated
  uint64_t seed;
  bool images;
  bool recording;  // the recording profile (look-ahead), else live
  // results
  mocap::Evaluator ev;
  ScenarioResult res;
  fusion *fu = nullptr;
  bool ok = false;
  double mpjpe = -1;  // unified, m (after Check)
  int spec = 0;
};

std::string SimOpts(const Rig &r) {
  return std::string(r.sim) +
         (r.images ? " render_colour=1" : " render_colour=0 render_depth=1");
}

// The [fusion] keys etc/mocapd.conf ships, live, and for a box that only
// records (docs/operations.md).
#define SHIPPED_KEYS                                                   \
  "blend=1 blend_margin=1 hysteresis=0.3 smoothing=0.4 relative_filter=1 " \
  "coherence=0.6 all_views=1"
const char *FusionOpts(const Rig &r) {
  return r.recording ? SHIPPED_KEYS " smoothing=0 smooth_lookahead=4"
                     : SHIPPED_KEYS;
}

void Go(Rig *r) {
  r->ok = RunScenario(r->scenario, r->ncams, kFrames, r->seed,
                      SimOpts(*r).c_str(), FusionOpts(*r), -1, &r->ev, &r->res,
                      &r->fu, 0,
                      r->images ? 640 : 320, kSettle);
}

void Check(Rig *r) {
  char name[128];
  std::snprintf(name, sizeof(name), "%s, %s, %s, %s", r->name, r->scenario,
                r->images ? "with images" : "skeletons only",
                r->recording ? "recording" : "live");
  if (!CHECK(r->ok && r->fu, "%s: %d framesets fused (%s)", name, kFrames,
             r->res.err))
    return;
  // The truth's rig from the same options.
  sim_options so;
  sim_options_default(&so);
  std::snprintf(so.scenario, sizeof(so.scenario), "%s", r->scenario);
  so.ncameras = r->ncams;
  so.seed = r->seed;
  char err[256];
  const std::string opts = SimOpts(*r);
  size_t p = 0;
  bool set_ok = true;
  while (p < opts.size()) {
    size_t e = opts.find(' ', p);
    if (e == std::string::npos) e = opts.size();
    const std::string kv = opts.substr(p, e - p);
    p = e + 1;
    if (kv.empty()) continue;
    const size_t eq = kv.find('=');
    set_ok &= sim_options_set(&so, kv.substr(0, eq).c_str(),
                              kv.substr(eq + 1).c_str(), err, sizeof(err)) == 0;
  }
  so.render_colour = so.render_depth = 0;
  sim *sm = set_ok ? sim_create(&so, err, sizeof(err)) : nullptr;
  if (!CHECK(sm, "%s: the truth's rig (%s)", name, err)) return;
  // The solved rig onto the truth's world (scenario.h RigToTruth: a turn
  // about the vertical and a shift along the floor, conventions only).
  pose truth_all[MOCAP_MAX_CAMERAS], got_all[MOCAP_MAX_CAMERAS];
  bool have[MOCAP_MAX_CAMERAS] = {};
  for (int c = 0; c < r->ncams; c++) sim_extrinsics(sm, c, &truth_all[c]);
  RigFit fit;
  RigToTruth(r->fu, truth_all, r->ncams, &fit, have, got_all);
  const double yaw = fit.yaw, ox = fit.ox, oz = fit.oz;
  std::printf("# %s: the solved rig turned %.2f deg and shifted (%.1f, %.1f) "
              "cm along the floor onto the truth\n", name, yaw * 180 / M_PI,
              100 * ox, 100 * oz);
  int calibrated = 0;
  std::string states;
  for (int c = 0; c < r->ncams; c++) {
    pose truth = truth_all[c], got = got_all[c];
    float res = 0;
    int used = 0;
    fusion_calib_report cr;
    fusion_calibration_report(r->fu, c, &cr);
    const int rc = fusion_get_extrinsics(r->fu, c, &got, &res, &used);
    if (rc == 0) fit.Apply(&got);
    char st[64];
    if (cr.state != FUSION_CALIB_CALIBRATED || rc < 0) {
      std::snprintf(st, sizeof(st), " %d:state %d", c, cr.state);
      states += st;
      continue;
    }
    calibrated++;
    double dt = 0;
    for (int k = 0; k < 3; k++)
      dt += (truth.t[k] - got.t[k]) * (truth.t[k] - got.t[k]);
    dt = std::sqrt(dt);
    const double da = AngleDeg(truth, got);
    // relative to camera 0, no world frame involved
    double rdt = 0, rda = 0;
    if (have[0]) {
      auto rel = [](const pose &a, const pose &b) {
        pose o;
        for (int i = 0; i < 3; i++)
          for (int k = 0; k < 3; k++) {
            double v = 0;
            for (int m = 0; m < 3; m++) v += a.r[3 * m + i] * b.r[3 * m + k];
            o.r[3 * i + k] = v;
          }
        for (int i = 0; i < 3; i++) {
          double v = 0;
          for (int m = 0; m < 3; m++) v += a.r[3 * m + i] * (b.t[m] - a.t[m]);
          o.t[i] = v;
        }
        return o;
      };
      pose g0;
      float r0;
      int u0;
      fusion_get_extrinsics(r->fu, 0, &g0, &r0, &u0);
      pose rt = rel(truth_all[0], truth_all[c]), rg = rel(g0, got_all[c]);
      for (int k = 0; k < 3; k++)
        rdt += (rt.t[k] - rg.t[k]) * (rt.t[k] - rg.t[k]);
      rdt = std::sqrt(rdt);
      rda = AngleDeg(rt, rg);
    }
    std::snprintf(st, sizeof(st), " %d:%.1fcm/%.1fdeg(rel %.1f/%.1f)", c,
                  100 * dt, da, 100 * rdt, rda);
    states += st;
    CHECK(dt < 0.03 && da < 2.0,
          "%s: camera %d, reported calibrated, is within 3 cm / 2 deg of the "
          "truth (%.2f cm, %.2f deg, residual %.2f cm over %d joints)", name,
          c, 100 * dt, da, 100 * res, used);
  }
  sim_destroy(sm);
  CHECK(4 * calibrated >= 3 * r->ncams,
        "%s: %d of %d cameras calibrated after 20 s (%s)", name, calibrated,
        r->ncams, states.c_str());
  const double cov =
      r->res.evaluated ? double(r->res.covered) / r->res.evaluated : 0;
  CHECK(cov >= 0.98,
        "%s: from 5 s on, >= 98 %% of the framesets give a unified skeleton "
        "(%.1f %% of %d; %d of them with every joint inferred)", name,
        100 * cov, r->res.evaluated, r->res.covered_inferred);
  std::string frames;
  for (size_t i = 0; i < r->res.swapped_frames.size() && i < 8; i++)
    frames += " " + std::to_string(r->res.swapped_frames[i]);
  CHECK(r->res.swapped_frames.empty(),
        "%s: no unified frame has left and right swapped (%zu%s%s)", name,
        r->res.swapped_frames.size(), frames.empty() ? "" : ":",
        frames.c_str());
  const double u = r->ev.Mpjpe(r->ev.unified(), -1, false);
  r->mpjpe = u;
  std::printf("# %s: unified MPJPE %.2f cm, cameras%s\n", name, 100 * u,
              states.c_str());
  fusion_destroy(r->fu);
}

// Arguments pick runs by the start of their key, rig, images (s: skeletons
// only, i: with), profile (l: live, r: recording): "2s" is rig 2 without
// images in both profiles, "1ir" rig 1 with images, recording.
bool Wanted(int argc, char **argv, const std::string &key) {
  if (argc < 2) return true;
  for (int i = 1; i < argc; i++)
    if (key.compare(0, std::strlen(argv[i]), argv[i]) == 0) return true;
  return false;
}

}  // namespace

int main(int argc, char **argv) {
  struct Spec {
    const char *name, *scenario;
    int ncams;
    const char *sim;
    uint64_t seed;
  };
  const Spec specs[] = {
      {"3 cameras 120 deg apart", "walk", 3, "body=slim", 21},
      {"4 uneven (0/40/190/260), heights 0.8-2.2 m, tilts to 20 deg",
       "turn", 4,
       "camera_azimuths=0,40,190,260 camera_heights=1.0,0.8,2.2,1.5 "
       "camera_tilts=0,-10,20,8 body=broad",
       22},
      {"5 in a ring", "crouch", 5, "body=petite", 23},
      {"6 at mixed heights", "spin", 6,
       "camera_heights=0.9,1.4,2.0,1.1,1.7,2.2 body=average", 24},
  };
  std::vector<Rig *> rigs;
  for (const Spec &s : specs)
    for (int k = 0; k < 4; k++) {
      const int images = k & 1, recording = k >> 1;
      const std::string key = std::to_string(&s - specs) +
                              (images ? 'i' : 's') + (recording ? 'r' : 'l');
      if (!Wanted(argc, argv, key)) continue;
      Rig *r = new Rig;
      r->name = s.name;
      r->scenario = s.scenario;
      r->ncams = s.ncams;
      r->sim = s.sim;
      r->seed = s.seed;
      r->images = images != 0;
      r->recording = recording != 0;
      r->spec = static_cast<int>(&s - specs);
      rigs.push_back(r);
    }
  for (size_t i = 0; i < rigs.size(); i += 2) {
    std::thread a(Go, rigs[i]);
    if (i + 1 < rigs.size()) {
      std::thread b(Go, rigs[i + 1]);
      b.join();
    }
    a.join();
  }
  for (Rig *r : rigs) Check(r);
  // Skeleton-only input costs at most 10 % in MPJPE against the same scene
  // with images (issue 12), per rig and profile.
  for (Rig *a : rigs)
    for (Rig *b : rigs)
      if (a->spec == b->spec && a->recording == b->recording && !a->images &&
          b->images && a->mpjpe > 0 && b->mpjpe > 0)
        CHECK(a->mpjpe <= 1.10 * b->mpjpe,
              "%s, %s, %s: skeletons only cost at most 10 %% in unified MPJPE "
              "against images (%.2f vs %.2f cm: %+.0f %%)", a->name,
              a->scenario, a->recording ? "recording" : "live",
              100 * a->mpjpe, 100 * b->mpjpe,
              100 * (a->mpjpe / b->mpjpe - 1));
  for (Rig *r : rigs) delete r;
  return test_done();
}
