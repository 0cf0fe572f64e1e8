// test_align.cpp - issue 17: unsynchronised cameras fused at the
// frameset's instant. The simulator's cameras sample 0-16 ms apart (a
// fixed phase per camera plus 1 ms of jitter; their clock offsets, the
// time stamps' own error, stay the defaults) with the true extrinsics
// given, so calibration does not mix in. Each scenario runs with align = 1
// (the default) and align = 0, live and recording profiles, face hints
// standing in for the face test (the scenario tests run the real one).
// Asserted: the unified MPJPE with alignment not above the same without
// (+0.5 mm), and lower summed over the scenarios, in both profiles; below
// the best single camera's; with the correlated and real noise models
// (drivers/sim/sim.h noise_model), below the best camera's over its front
// frames. The ratios to the best camera are printed (all frames: a camera
// seeing the back reports a mirrored skeleton; and its front frames only).
#include <cmath>

#include "tests/fusion/scenario.h"
#include "tests/harness.h"

#define LIVE_KEYS                                                          \
  "face_detection=0 face_gap_max=30 blend=1 blend_margin=1 hysteresis=0.3 " \
  "smoothing=0.4 coherence=0.6 relative_filter=1 all_views=1"
#define REC_KEYS LIVE_KEYS " smoothing=0 smooth_lookahead=4"
#define OFFSETS "sample_offsets_us=0,16000,8000,12000 sample_jitter_us=1000"

struct Run {
  double uni = NAN, best = NAN, best_front = NAN, lag = NAN;
  int best_cam = -1;
};

static Run RunOne(const char *scenario, int ncams, uint64_t seed,
                  const char *sim_opts, const char *fopts, const char *label) {
  Run out;
  mocap::Evaluator ev;
  ScenarioResult r;
  bool ok = RunScenario(scenario, ncams, 450, seed, sim_opts, fopts, 1, &ev, &r,
                        nullptr, 1, 320);
  CHECK(ok, "%s: 450 framesets through sim and fusion (%s)", label, r.err);
  if (!ok) return out;
  out.uni = ev.Mpjpe(ev.unified(), -1, false);
  out.best = 1e9;
  for (int c = 0; c < ncams; c++) {
    double m = ev.Mpjpe(c, -1, false);
    if (m < out.best) {
      out.best = m;
      out.best_cam = c;
    }
  }
  out.lag = ev.LagFrames();
  out.best_front = 1e9;
  for (int c = 0; c < ncams; c++) {
    double m = ev.Mpjpe(c, -1, true);
    if (!std::isnan(m) && m < out.best_front) out.best_front = m;
  }
  printf("# %s: unified MPJPE %.4f m; best camera cam%d %.4f m (ratio %.3f); "
         "best over its front frames %.4f m (ratio %.3f); lag %.2f framesets\n",
         label, out.uni, out.best_cam, out.best, out.uni / out.best,
         out.best_front, out.uni / out.best_front, out.lag);
  return out;
}

int main() {
  uint64_t seed = test_seed();
  struct Sc {
    const char *name;
    int ncams;
  } const sc[] = {{"walk", 4}, {"turn", 4}, {"box", 3}};
  double gain[2] = {0, 0};  // unaligned - aligned MPJPE, summed
  for (const Sc &s : sc) {
    for (int rec = 0; rec < 2; rec++) {
      char label[96], fo[512];
      const char *base = rec ? REC_KEYS : LIVE_KEYS;
      std::snprintf(label, sizeof(label), "%s (%s, offsets, aligned)", s.name,
                    rec ? "recording" : "live");
      std::snprintf(fo, sizeof(fo), "%s align=1", base);
      Run a = RunOne(s.name, s.ncams, seed, "render_colour=0 " OFFSETS, fo, label);
      for (const char *model : {"correlated", "real"}) {
        char so[256], l2[96];
        std::snprintf(so, sizeof(so), "render_colour=0 noise_model=%s " OFFSETS,
                      model);
        std::snprintf(l2, sizeof(l2), "%s (%s, offsets, %s noise, aligned)",
                      s.name, rec ? "recording" : "live", model);
        Run m = RunOne(s.name, s.ncams, seed, so, fo, l2);
        CHECK(m.uni < m.best_front, "%s: unified MPJPE %.4f m below the best "
              "camera's over its front frames %.4f m", l2, m.uni, m.best_front);
      }
      std::snprintf(label, sizeof(label), "%s (%s, offsets, not aligned)",
                    s.name, rec ? "recording" : "live");
      std::snprintf(fo, sizeof(fo), "%s align=0", base);
      if (!rec)
        CHECK(std::fabs(a.lag) <= 1.0, "%s live: the unified skeleton lags "
              "the truth by %.2f framesets (|lag| <= 1)", s.name, a.lag);
      Run n = RunOne(s.name, s.ncams, seed, "render_colour=0 " OFFSETS, fo, label);
      CHECK(a.uni <= n.uni + 0.0005, "%s %s: aligned unified MPJPE %.4f m "
            "not above unaligned %.4f m (+0.5 mm)", s.name,
            rec ? "recording" : "live", a.uni, n.uni);
      gain[rec] += n.uni - a.uni;
      CHECK(a.uni < a.best, "%s %s: aligned unified MPJPE %.4f m below the "
            "best camera's %.4f m (ratio %.3f)", s.name,
            rec ? "recording" : "live", a.uni, a.best, a.uni / a.best);
    }
  }
  // The recording profile's fixed-lag smoother already averages a box's
  // slow joints over 9 framesets (aligned and not: 11.4 mm alike); over
  // the three scenarios alignment must win clearly in both profiles.
  CHECK(gain[0] > 0.003, "live: alignment lowers the unified MPJPE by %.1f mm "
        "summed over walk, turn, box (> 3 mm)", gain[0] * 1000);
  CHECK(gain[1] > 0.002, "recording: alignment lowers the unified MPJPE by "
        "%.1f mm summed over walk, turn, box (> 2 mm)", gain[1] * 1000);
  return test_done();
}
