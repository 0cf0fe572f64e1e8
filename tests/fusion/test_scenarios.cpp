// test_scenarios.cpp - the paper's three sequences on the simulator, 600
// framesets each, against ground truth: walk 360 deg and turn with 4
// cameras, box with 3, each in two fusion profiles (below). What is
// asserted is what the issue claims:
//  - unified bone-length deviation below every camera's, every bone (mean
//    absolute deviation per frame over each camera's frames; the paper's
//    |mean - ideal| and the unpaired comparison are printed);
//  - mean xi_t of the unified skeleton above the front cameras' xi_r
//    (boxes tight round the limbs, sized on the truth: eval.h): the claim
//    is 1.07 x recording and 1.03 x live; what make test asserts is below
//    that, see "Seeds and margins";
//  - unified MPJPE below the best single camera's, no frame left/right
//    swapped;
//  - back-facing cameras (the sim's mirrored skeletons) judged back in
//    >= 98 % of their frames;
//  - self-calibration from skeletons within 3 cm and 2 deg of the truth;
//  - and of our own: side and back views are used, never against the way
//    the tracker saw the body (a back view that was not mirrored).
// Every scenario runs the REAL face test end to end: the simulator renders
// 640x480 colour with the real photograph on the head, fusion runs the
// opencv-data Haar cascades in a head ROI (face_detection = 1, the default
// cascade budget of 4 runs per frameset), and the decisions, bridging and
// root-normal checks are production's. 640x480 because at 320x240 a face at
// 2.5 m is 14 px, below the cascades' windows. face_gap_max = 30: the sim's
// face is a flat photograph, which the profile cascade cannot find past
// about 40 deg of yaw (docs/fusion.md), so gaps are longer than a real
// profile's would be; the root normal still ends a gap at 70 deg.
//
// Seeds and margins. make test runs one fixed seed (the harness's default,
// 20261212; the Makefile clears TEST_SEED): walk on it, turn on seed + 1,
// box on seed + 2, the calibration on seed + 3, so a correct build gives
// the same figures every day. make sweep (tools/sweep.py) runs twelve
// seeds and reports every figure's spread against the claims without a
// margin; docs/fusion.md keeps its table. The bars here sit below the
// twelve seeds' worst by a margin (xi: 0.02, about the spread of one
// scenario across seeds), so a change that only moves the randomness, as a
// new seed does, does not fail CI; the claims are the sweep's to check.
#include <cmath>

#include "tests/fusion/scenario.h"
#include "tests/harness.h"

// Two profiles. Live: etc/mocapd.conf's [fusion] (the selection extras,
// the causal filter, side and back views). Recording: the same with the
// fixed-lag smoother instead of the causal filter (smooth_lookahead = 4,
// the skeletons 4 framesets late), for takes analysed afterwards.
struct Profile {
  const char *label;
  const char *fopts;
  double xi_min;    // asserted mean xi_t / mean xi_r (make test)
  double xi_claim;  // the claim, reported (make sweep checks it)
};
#define LIVE_KEYS                                                          \
  "face_detection=1 face_gap_max=30 blend=1 blend_margin=1 hysteresis=0.3 " \
  "smoothing=0.4 coherence=0.6 relative_filter=1 all_views=1"
// Claims: the 1.07 (the paper saw 7-10 %) for recordings, 1.03
// live. Over 12 seeds (make sweep, docs/fusion.md) the worst were 1.071
// (turn) recording and 1.046 (turn) live; asserted: those less 0.02.
static const Profile kLive = {"live", LIVE_KEYS, 1.02, 1.03};
static const Profile kRecording = {"recording", LIVE_KEYS " smoothing=0 smooth_lookahead=4",
                                   1.05, 1.07};

static void CheckScenario(const char *scenario, int ncams, uint64_t seed,
                          const Profile &pr) {
  char name[64];
  std::snprintf(name, sizeof(name), "%s (%s)", scenario, pr.label);
  mocap::Evaluator ev;
  ScenarioResult r;
  // Simultaneous sampling: xi_t measures the unified skeleton, moved to the
  // frameset's instant (align), against the front cameras' depth cloud,
  // which with the simulator's default sampling offsets (issue 17) mixes
  // instants 0-10 ms apart, while xi_r pairs each camera with its own
  // depth; walk's ratio fell to 1.002 live and 1.005 recording (bars 1.02,
  // 1.05). The paper's measure assumes one instant; test_align covers the
  // offsets against the truth (MPJPE, lag).
  bool ok = RunScenario(scenario, ncams, 600, seed,
                        "render_colour=1 sample_offsets_us=0 sample_jitter_us=0", pr.fopts, 1,
                        &ev, &r, nullptr, 0, 640);
  CHECK(ok, "%s: 600 framesets through sim and fusion (%s)", name, r.err);
  if (!ok) return;
  ev.Report(stdout);
  const int U = ev.unified();
  const mocap::Evaluator &e = ev;
  // Bone-length variation, asserted as the per-frame mean absolute
  // deviation |len_t - ideal| (Fig. 6: "over the course of the sequence,
  // the bone lengths of the unified skeleton are always closest to the
  // ideal"); Table 1's |mean - ideal| is printed beside it (on this
  // unbiased simulator the cameras' means sit within 0.1-5 mm of the ideal,
  // so that column measures sampling noise: docs/fusion.md).
  // Asserted paired: over the frames where camera c has the bone (its
  // front-facing frames), the unified skeleton's mean |len - ideal| below
  // camera c's over the same frames. The unpaired comparison (unified over
  // all frames against each camera over its own) is printed: a camera front
  // only in easy frames can win it without being better in any frame.
  int worse = 0, worse_unpaired = 0, worse_t1 = 0, pairs = 0;
  float margin = 1e9f;
  int margin_bone = -1, margin_cam = -1;
  for (int b = 0; b < e.layout()->nbones; b++) {
    float u = e.BoneAbsDev(U, b), u1 = e.BoneDev(U, b);
    for (int c = 0; c < ncams; c++) {
      float cd = e.BoneAbsDev(c, b), cd1 = e.BoneDev(c, b), pu, pc;
      if (std::isnan(cd)) continue;  // camera never front-facing
      if (!(u1 < cd1)) worse_t1++;
      if (!(u < cd)) worse_unpaired++;
      if (!e.BoneAbsDevPaired(c, b, &pu, &pc)) continue;
      pairs++;
      if (pc - pu < margin) {
        margin = pc - pu;
        margin_bone = b;
        margin_cam = c;
      }
      if (!(pu < pc)) {
        worse++;
        printf("# %s: %s unified %.4f vs cam%d %.4f over its frames\n", name,
               e.layout()->bones[b].name, pu, c, pc);
      }
    }
  }
  if (margin_bone >= 0)
    printf("# %s: smallest bone margin: %s against cam%d\n", name,
           e.layout()->bones[margin_bone].name, margin_cam);
  printf("# %s: Table 1 (|mean - ideal|): unified not below a camera in %d "
         "bone x camera pairs; unpaired mean |len - ideal|: in %d\n", name,
         worse_t1, worse_unpaired);
  CHECK(pairs > 0 && worse == 0, "%s: unified bone-length deviation (mean "
        "|len - ideal|) below every camera's over that camera's frames, every "
        "bone (%d of %d bone x camera pairs not; smallest margin %.4f m)",
        name, worse, pairs, margin);
  double xu = e.MeanXiUnified(), xr = e.MeanXiFront(), xt = e.MeanXiTruth();
  printf("# %s: xi_t / xi_r = %.3f (the truth's ceiling %.3f; the claim "
         "%.2f %s on this seed)\n", name, xu / xr, xt / xr, pr.xi_claim,
         xu >= pr.xi_claim * xr ? "met" : "NOT met");
  CHECK(xu >= pr.xi_min * xr, "%s: mean xi_t %.4f >= %.2f x mean xi_r %.4f "
        "(ratio %.3f; the truth's ratio %.3f; claim %.2f: make sweep)", name, xu,
        pr.xi_min, xr, xu / xr, xt / xr, pr.xi_claim);
  double best = 1e9;
  int best_cam = -1;
  for (int c = 0; c < ncams; c++) {
    double m = e.Mpjpe(c, -1, false);
    if (m < best) {
      best = m;
      best_cam = c;
    }
  }
  double um = e.Mpjpe(U, -1, false);
  CHECK(um < best, "%s: unified MPJPE %.4f m below the best camera's (cam%d %.4f m)",
        name, um, best_cam, best);
  // Stricter: below every camera even over only its front-judged frames.
  double best_front = 1e9;
  for (int c = 0; c < ncams; c++) {
    double m = e.Mpjpe(c, -1, true);
    if (!std::isnan(m) && m < best_front) best_front = m;
  }
  CHECK(um < best_front, "%s: unified MPJPE %.4f m below every camera's over its "
        "front-facing frames (best %.4f m)", name, um, best_front);
  CHECK(e.Swaps() == 0, "%s: no unified frame with left/right swapped (%d)", name,
        e.Swaps());
  printf("# %s: %d unified joints without a source camera\n", name, r.uni_missing);
  CHECK(r.side_views + r.back_views > 0 && r.wrong_views == 0,
        "%s: %d side and %d back views used, none against the way the "
        "tracker saw the body (%d)", name, r.side_views, r.back_views,
        r.wrong_views);
  for (int c = 0; c < ncams; c++) {
    if (!r.back_frames[c]) continue;
    double acc = static_cast<double>(r.back_judged[c]) / r.back_frames[c];
    CHECK(acc >= 0.98, "%s: cam%d back-facing judged back in %.1f%% of %d frames",
          name, c, 100.0 * acc, r.back_frames[c]);
  }
}

// A static rig refines its calibration over the take: 40 s of walking.
// With the simulator's side views noisier than faced ones, 600 framesets
// leave the worst camera up to 2.7 cm off over 10 seeds, 1200 up to 1.9 cm
// (docs/fusion.md).
static const int kCalibFrames = 1200;

static void CheckSelfCalibration(const char *name, int ncams, uint64_t seed) {
  mocap::Evaluator ev;
  ScenarioResult r;
  fusion *fu = nullptr;
  // Only camera 0's pose is given; the others come from the skeletons.
  // Stand-in face evidence here (scenario.h: the truth's facing with 10 %
  // seeded misses, labelled as such), at 320x240 without colour: what is
  // tested is the calibration from skeletons, and the real detector's runs
  // above already cover the face test.
  bool ok = RunScenario(name, ncams, kCalibFrames, seed, "render_colour=0",
                        "face_detection=0 calibration=static", 0, &ev, &r, &fu, 1);
  CHECK(ok && fu, "%s self-calibration run (%s)", name, r.err);
  if (!fu) return;
  sim_options so;
  sim_options_default(&so);
  std::snprintf(so.scenario, sizeof(so.scenario), "%s", name);
  so.ncameras = ncams;
  so.width = 320;
  so.height = 240;
  so.render_colour = 0;
  so.render_depth = 0;
  so.seed = seed;
  char err[256];
  sim *sm = sim_create(&so, err, sizeof(err));
  frameset *fs = new frameset();
  if (sm) sim_next(sm, fs, nullptr);
  for (int c = 1; c < ncams && sm; c++) {
    pose truth, got;
    float res = 0;
    int used = 0;
    sim_extrinsics(sm, c, &truth);
    int rc = fusion_get_extrinsics(fu, c, &got, &res, &used);
    double dt = 0;
    for (int k = 0; k < 3; k++) dt += (truth.t[k] - got.t[k]) * (truth.t[k] - got.t[k]);
    dt = std::sqrt(dt);
    double da = rc == 0 ? AngleDeg(truth, got) : 999;
    CHECK(rc == 0 && dt < 0.03 && da < 2.0,
          "%s: camera %d self-calibrated within 3 cm / 2 deg (%.4f m, %.3f deg, "
          "residual %.4f m over %d joints)", name, c, rc == 0 ? dt : 999.0, da, res, used);
  }
  delete fs;
  sim_destroy(sm);
  fusion_destroy(fu);
}

int main() {
  uint64_t seed = test_seed();
  for (const Profile *p : {&kLive, &kRecording}) {
    CheckScenario("walk", 4, seed, *p);
    CheckScenario("turn", 4, seed + 1, *p);
    CheckScenario("box", 3, seed + 2, *p);
  }
  CheckSelfCalibration("walk", 4, seed + 3);
  return test_done();
}
