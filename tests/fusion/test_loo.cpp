// test_loo.cpp - issue 17's leave-one-out check, the one real multi-view
// recordings allow (they have no truth): fuse the other cameras, and see
// how well the unified skeleton agrees with the camera left out, against
// the plain average of the kept cameras. On the simulator with the "real"
// noise model (errors correlated over time and along a limb, a view-angle
// bias, limb swaps: drivers/sim/sim.h) and its default sampling offsets;
// walk with 5 cameras in a ring, each left out in turn (with 4, leaving one
// out leaves a 180 deg gap, and on this seed the unified skeleton of the
// remaining three went left/right swapped from frameset ~390 on when cam0
// was left out: the front decision's weakness on such a rig, a separate
// matter; see the noise report); the live profile
// (etc/mocapd.conf's [fusion]), face hints standing in for the face test,
// the true extrinsics given. Over the framesets where the left-out camera
// faces the actor (within 75 deg: its skeleton is not mirrored) and its
// joint is TRACKED:
//  - agreement: mean distance from the left-out camera's joint, unified
//    against the average of the kept cameras that face the actor;
//  - jitter: mean |x(t) - 2 x(t-1) + x(t-2)| of each joint over
//    consecutive framesets, unified against that average.
// Asserted: unified agreement <= the average's, and jitter <= 0.7 x the
// average's (measured 0.58-0.63 x on the default seed).
#include <cmath>
#include <cstring>
#include <string>

#include "drivers/sim/sim.h"
#include "fusion/fusion.h"
#include "tests/harness.h"

namespace {

constexpr int kFrames = 450, kJ = 20, kCams = 5;
constexpr double kFrontDeg = 75.0;

struct Acc {
  double agree = 0, jit = 0;
  long n_agree = 0, n_jit = 0;
  float prev[2][kJ][3];
  bool have[2][kJ] = {};
  void Jitter(int j, const float *x, bool ok) {
    if (ok && have[0][j] && have[1][j]) {
      double d = 0;
      for (int i = 0; i < 3; i++) {
        double a = x[i] - 2 * prev[0][j][i] + prev[1][j][i];
        d += a * a;
      }
      jit += std::sqrt(d);
      n_jit++;
    }
    std::memcpy(prev[1][j], prev[0][j], sizeof(prev[0][j]));
    have[1][j] = have[0][j];
    if (ok) std::memcpy(prev[0][j], x, sizeof(prev[0][j]));
    have[0][j] = ok;
  }
};

double Dist(const float *a, const float *b) {
  double d = 0;
  for (int i = 0; i < 3; i++) d += (a[i] - b[i]) * (a[i] - b[i]);
  return std::sqrt(d);
}

bool LeaveOut(int left, uint64_t seed, const char *fopts, Acc *uni, Acc *avg) {
  sim_options so;
  sim_options_default(&so);
  char why[256], err[256];
  so.ncameras = kCams;
  so.width = 320;
  so.height = 240;
  so.render_colour = 0;
  so.seed = seed;
  if (sim_options_set(&so, "noise_model", "real", why, sizeof(why)) < 0) return false;
  sim *sm = sim_create(&so, err, sizeof(err));
  if (!CHECK(sm != nullptr, "sim (%s)", sm ? "ok" : err)) return false;
  fusion_config fc;
  fusion_config_default(&fc, kCams, 20);
  fc.reference_camera = (left + 1) % kCams;  // a camera that is there
  std::string s(fopts);
  for (size_t p = 0; p < s.size();) {
    size_t e = s.find(' ', p);
    if (e == std::string::npos) e = s.size();
    std::string kv = s.substr(p, e - p), k = kv.substr(0, kv.find('='));
    std::string v = kv.substr(kv.find('=') + 1);
    p = e + 1;
    if (fusion_config_set(&fc, k.c_str(), v.c_str(), why, sizeof(why)) < 0) {
      CHECK(0, "[fusion] %s: %s", k.c_str(), why);
      sim_destroy(sm);
      return false;
    }
  }
  fusion *fu = fusion_create(&fc, err, sizeof(err));
  if (!CHECK(fu != nullptr, "fusion (%s)", fu ? "ok" : err)) {
    sim_destroy(sm);
    return false;
  }
  pose P[kCams];
  for (int c = 0; c < kCams; c++) {
    sim_extrinsics(sm, c, &P[c]);
    fusion_set_extrinsics(fu, c, &P[c]);
  }
  frameset *fs = new frameset();
  skeleton truth;
  uint64_t miss = seed * 2654435761u + 1;
  for (int i = 0; i < kFrames; i++) {
    if (sim_next(sm, fs, &truth) < 0) break;
    bool front[kCams];
    for (int c = 0; c < kCams; c++) {
      front[c] = sim_facing_deg(sm, c) < kFrontDeg;
      miss = miss * 6364136223846793005ull + 1442695040888963407ull;
      fs->cam[c].face = front[c] && (miss >> 33) % 10 != 0 ? FACE_FRONTAL : FACE_NONE;
    }
    const bool have_left = fs->present[left] && front[left];
    skeleton lw = fs->cam[left].skel;
    for (int j = 0; j < kJ; j++) pose_apply(&P[left], fs->cam[left].skel.joint[j].pos, lw.joint[j].pos);
    fs->present[left] = 0;  // the camera left out
    unified_skeleton u;
    int rc = fusion_step(fu, fs, &u);
    for (int j = 0; j < kJ; j++) {
      float a[3] = {0, 0, 0};
      int na = 0;
      for (int c = 0; c < kCams; c++) {
        if (c == left || !fs->present[c] || !front[c] ||
            fs->cam[c].skel.joint[j].state != JOINT_TRACKED)
          continue;
        float w[3];
        pose_apply(&P[c], fs->cam[c].skel.joint[j].pos, w);
        for (int k = 0; k < 3; k++) a[k] += w[k];
        na++;
      }
      for (int k = 0; k < 3 && na; k++) a[k] /= na;
      const bool u_ok = rc == 0 && u.joint[j].state != JOINT_NOT_TRACKED;
      uni->Jitter(j, u.joint[j].pos, u_ok);
      avg->Jitter(j, a, na > 0);
      if (!have_left || lw.joint[j].state != JOINT_TRACKED || !u_ok || !na) continue;
      uni->agree += Dist(u.joint[j].pos, lw.joint[j].pos);
      avg->agree += Dist(a, lw.joint[j].pos);
      uni->n_agree++;
      avg->n_agree++;
    }
  }
  delete fs;
  fusion_destroy(fu);
  sim_destroy(sm);
  return true;
}

}  // namespace

int main() {
  const uint64_t seed = test_seed();
  const char *live =
      "face_detection=0 face_gap_max=30 blend=1 blend_margin=1 hysteresis=0.3 "
      "smoothing=0.4 coherence=0.6 relative_filter=1 all_views=1";
  for (int left = 0; left < kCams; left++) {
    Acc u, a;
    if (!LeaveOut(left, seed, live, &u, &a)) continue;
    const double ua = u.agree / u.n_agree, aa = a.agree / a.n_agree;
    const double uj = u.jit / u.n_jit, aj = a.jit / a.n_jit;
    printf("# cam%d left out: agreement unified %.4f m, average %.4f m "
           "(%ld joint samples); jitter unified %.4f m, average %.4f m (%.2f x)\n",
           left, ua, aa, u.n_agree, uj, aj, uj / aj);
    CHECK(u.n_agree > 1000 && ua <= aa, "cam%d left out: the unified skeleton "
          "of the kept cameras agrees with it within %.4f m, the plain average "
          "within %.4f m (unified <= average)", left, ua, aa);
    CHECK(uj <= 0.7 * aj, "cam%d left out: unified jitter %.4f m <= 0.7 x the "
          "average's %.4f m (%.2f x)", left, uj, aj, uj / aj);
  }
  return test_done();
}
