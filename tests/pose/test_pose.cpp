// test_pose.cpp - pose_t from the unified skeleton (model/pose.h) on every
// simulator scenario: the simulator's four sensor skeletons fused (face
// hints from the truth, as scenario.h's stand-in for the detector, given
// extrinsics, 160x120 without images: the pose needs the skeletons only),
// then the pose builder with fusion's learned bone lengths.
//
// Checks, per scenario: forward kinematics of rotations and offsets within
// 1 cm of the unified positions of every tracked joint on every frame; the
// aimed bones' offsets along their rest direction (the rotations, not the
// offsets, carry the bone directions); no quaternion sign flip (dot product
// of consecutive frames' local rotations > 0) and unit norm; no NaN. Also:
// the rigid rig (rest offsets) against the unified positions (reported,
// bounded), a gap and NaN joints held, a sign-flip detector that can fail,
// pose_t encode/decode, and zero heap allocations in pose_builder_step.
//
// With --write-takes DIR [FRAMES] it writes DIR/<scenario>.lcmlog instead
// (MOCAP_SKELETON and MOCAP_POSE, as mocapd publishes and records them),
// the takes the export and Blender tests read.
#include <lcm/eventlog.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <algorithm>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include "drivers/camera_msg.h"
#include "drivers/pose_msg.h"
#include "drivers/sim/sim.h"
#include "fusion/fusion.h"
#include "model/pose.h"
#include "tests/harness.h"

#include "tests/alloc_counter.h"

static const char *kScenarios[] = {"walk", "turn", "box", "idle", "crouch",
                                   "leave", "spin", "figure8", "dance", "reach"};

struct Stats {
  int frames = 0, fused = 0, posed = 0;
  std::vector<double> facing_deg;    // root's forward vs the truth's
  double fk_max = 0;                 // m, tracked joints
  double aim_max_deg = 0;            // aimed bones off their rest direction
  int flips = 0, nonunit = 0, nans = 0;
  std::vector<double> rigid;         // m, per tracked joint
};

static double Dist(const float *a, const float *b) {
  double s = 0;
  for (int i = 0; i < 3; i++) s += (double(a[i]) - b[i]) * (double(a[i]) - b[i]);
  return std::sqrt(s);
}

static int WriteEvent(lcm_eventlog_t *log, const char *ch, int64_t utime,
                      const uint8_t *buf, int len, int64_t *n) {
  lcm_eventlog_event_t ev;
  ev.eventnum = (*n)++;
  ev.timestamp = utime;
  ev.channellen = static_cast<int32_t>(std::strlen(ch));
  ev.datalen = len;
  ev.channel = const_cast<char *>(ch);
  ev.data = const_cast<uint8_t *>(buf);
  return lcm_eventlog_write_event(log, &ev);
}

// Runs one scenario; checks into st. With log, writes the take too.
static bool Run(const char *scen, int layout, int frames, Stats *st,
                lcm_eventlog_t *log = nullptr, bool count_allocs = false,
                long *allocs = nullptr) {
  sim_options so;
  sim_options_default(&so);
  char err[256], why[256];
  std::snprintf(so.scenario, sizeof(so.scenario), "%s", scen);
  so.width = 160;
  so.height = 120;
  so.render_depth = 0;
  so.render_colour = 0;
  so.layout = layout;
  so.frames = 0;
  const char *build = std::getenv("BUILD");
  std::snprintf(so.face_image, sizeof(so.face_image), "%s/share/face.ppm",
                build ? build : "build");
  sim *sm = sim_create(&so, err, sizeof(err));
  if (!sm) {
    std::printf("# sim: %s\n", err);
    return false;
  }
  fusion_config fc;
  fusion_config_default(&fc, so.ncameras, layout);
  fc.face_detection = 0;
  (void)why;
  fusion *fu = fusion_create(&fc, err, sizeof(err));
  pose_builder *pb = pose_builder_create(layout, err, sizeof(err));
  if (!fu || !pb) {
    std::printf("# %s\n", err);
    sim_destroy(sm);
    fusion_destroy(fu);
    pose_builder_destroy(pb);
    return false;
  }
  for (int c = 0; c < so.ncameras; c++) {
    pose p;
    sim_extrinsics(sm, c, &p);
    fusion_set_extrinsics(fu, c, &p);
  }
  const skeleton_layout *lay = skeleton_layout_get(layout);
  frameset *fs = new frameset();
  skeleton truth;
  body_pose bp, prev;
  bool have_prev = false;
  int64_t nev = 0;
  uint8_t buf[POSE_MSG_SIZE > SKELETON_MSG_SIZE ? POSE_MSG_SIZE : SKELETON_MSG_SIZE];
  for (int i = 0; i < frames; i++) {
    if (sim_next(sm, fs, &truth) < 0) break;
    for (int c = 0; c < so.ncameras; c++)
      fs->cam[c].face = sim_facing_deg(sm, c) < 75.0 ? FACE_FRONTAL : FACE_NONE;
    unified_skeleton u;
    int rc = fusion_step(fu, fs, &u);
    st->frames++;
    if (rc < 0) continue;
    st->fused++;
    float len[SKELETON_MAX_BONES];
    if (fusion_ideal_bones(fu, len) == 0) pose_builder_set_lengths(pb, len);
    if (count_allocs) g_armed = 1;
    rc = pose_builder_step(pb, &u, &bp);
    float fk[SKELETON_MAX_JOINTS][3];
    pose_forward(&bp, 0, fk);
    if (count_allocs) g_armed = 0;
    if (rc < 0) continue;
    st->posed++;
    float rig[SKELETON_MAX_JOINTS][3];
    pose_forward(&bp, 1, rig);
    for (int j = 0; j < lay->njoints; j++) {
      double n = 0;
      for (int k = 0; k < 4; k++) {
        n += double(bp.rotation[j][k]) * bp.rotation[j][k];
        if (!std::isfinite(bp.rotation[j][k])) st->nans++;
      }
      for (int k = 0; k < 3; k++)
        if (!std::isfinite(fk[j][k]) || !std::isfinite(bp.offset[j][k])) st->nans++;
      if (std::fabs(n - 1) > 1e-4) st->nonunit++;
      if (have_prev) {
        double d = 0;
        for (int k = 0; k < 4; k++) d += double(bp.rotation[j][k]) * prev.rotation[j][k];
        if (d <= 0) st->flips++;
      }
      if (u.joint[j].state == JOINT_TRACKED) {
        st->fk_max = std::max(st->fk_max, Dist(fk[j], u.joint[j].pos));
        st->rigid.push_back(Dist(rig[j], u.joint[j].pos));
      }
    }
    // The bones the rotations aim: the first child of each joint in the
    // bone table (the builder's primary), offset along the rest direction.
    for (int k = 0; k < lay->nbones; k++) {
      int p = lay->bones[k].parent, c = lay->bones[k].child;
      bool first = true;
      for (int m = 0; m < k; m++) first &= lay->bones[m].parent != p;
      // (the root's and the chest's first bone is the mid-line one)
      if (!first || bp.state[c] == 0 || bp.state[p] == 0) continue;
      double a = 0, na = 0, nb = 0;
      for (int x = 0; x < 3; x++) {
        a += double(bp.offset[c][x]) * bp.rest_offset[c][x];
        na += double(bp.offset[c][x]) * bp.offset[c][x];
        nb += double(bp.rest_offset[c][x]) * bp.rest_offset[c][x];
      }
      double cs = a / std::sqrt(na * nb + 1e-30);
      cs = cs > 1 ? 1 : cs;
      st->aim_max_deg = std::max(st->aim_max_deg, std::acos(cs) * 180 / M_PI);
    }
    // The twist of the pelvis from the body: the root's rest forward (+z)
    // against the truth's (the hip line x up), both on the floor plane.
    {
      float g[SKELETON_MAX_JOINTS][4], f[3];
      const float z[3] = {0, 0, 1};
      pose_global(&bp, g);
      quat_rotate(g[lay->root], z, f);
      const float *hl = truth.joint[lay->hip_left].pos, *hr = truth.joint[lay->hip_right].pos;
      double tx = -(hl[2] - hr[2]), tz = hl[0] - hr[0];  // (hl - hr) x (0, 1, 0)
      double a = std::atan2(double(f[0]), double(f[2])) - std::atan2(tx, tz);
      a = std::fabs(std::remainder(a, 2 * M_PI)) * 180 / M_PI;
      if (truth.layout && sim_actor_present(sm)) st->facing_deg.push_back(a);
    }
    prev = bp;
    have_prev = true;
    if (log) {
      int n = skeleton_msg_encode_unified(&u, buf, sizeof(buf));
      if (n < 0 || WriteEvent(log, "MOCAP_SKELETON", u.utime, buf, n, &nev) < 0) break;
      n = pose_msg_encode(&bp, buf, sizeof(buf));
      if (n < 0 || WriteEvent(log, "MOCAP_POSE", u.utime, buf, n, &nev) < 0) break;
    }
  }
  if (allocs) *allocs = g_allocs.load();
  delete fs;
  pose_builder_destroy(pb);
  fusion_destroy(fu);
  sim_destroy(sm);
  return st->frames == frames;
}

static double Pct(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(p * (v.size() - 1))];
}

static int WriteTakes(const char *dir, int frames) {
  for (const char *s : kScenarios) {
    std::string path = std::string(dir) + "/" + s + ".lcmlog";
    lcm_eventlog_t *log = lcm_eventlog_create(path.c_str(), "w");
    if (!log) {
      std::fprintf(stderr, "%s: cannot create\n", path.c_str());
      return 1;
    }
    Stats st;
    bool ok = Run(s, 20, frames, &st, log);
    lcm_eventlog_destroy(log);
    if (!ok) return 1;
    std::printf("%s %d framesets, %d posed\n", path.c_str(), st.frames, st.posed);
  }
  return 0;
}

// A hand-made skeleton: truth-like, for the gap and sign-detector checks.
static void Tpose(unified_skeleton *u, float yaw) {
  const skeleton_layout *l = skeleton_layout_get(20);
  std::memset(u, 0, sizeof(*u));
  u->layout = 20;
  float len[SKELETON_MAX_BONES];
  skeleton_ideal_bone_lengths(l, 1.75f, len);
  // rest directions as docs/lcm.md states them
  const float dirs[20][3] = {{0, 0, 0},      {0, 1, 0},      {0, 1, 0},      {0, 1, 0},
                             {.966f, -.259f, 0}, {1, 0, 0}, {1, 0, 0},     {1, 0, 0},
                             {-.966f, -.259f, 0}, {-1, 0, 0}, {-1, 0, 0},  {-1, 0, 0},
                             {.94f, -.342f, 0}, {0, -1, 0},  {0, -1, 0},    {0, 0, 1},
                             {-.94f, -.342f, 0}, {0, -1, 0}, {0, -1, 0},    {0, 0, 1}};
  u->joint[0].pos[1] = 1.0f;
  const float c = std::cos(yaw), s = std::sin(yaw);
  for (int k = 0; k < l->nbones; k++) {
    int p = l->bones[k].parent, ch = l->bones[k].child;
    float d[3] = {dirs[ch][0] * c + dirs[ch][2] * s, dirs[ch][1], -dirs[ch][0] * s + dirs[ch][2] * c};
    for (int i = 0; i < 3; i++) u->joint[ch].pos[i] = u->joint[p].pos[i] + len[k] * d[i];
  }
  for (int j = 0; j < 20; j++) u->joint[j].state = JOINT_TRACKED;
}

int main(int argc, char **argv) {
  if (argc >= 3 && !std::strcmp(argv[1], "--write-takes"))
    return WriteTakes(argv[2], argc >= 4 ? std::atoi(argv[3]) : 600);
  const int frames = 600;
  std::printf("# %d framesets per scenario, 4 cameras, fused\n", frames);
  for (const char *s : kScenarios) {
    Stats st;
    bool ok = Run(s, 20, frames, &st);
    CHECK(ok && st.fused > 0 && st.posed == st.fused, "%s: every fused frameset posed (%d of %d framesets fused)", s,
          st.posed, st.frames);
    CHECK(st.fk_max < 0.01, "%s: forward kinematics within 1 cm of every tracked unified joint (max %.2e m)", s, st.fk_max);
    CHECK(st.aim_max_deg < 0.5, "%s: the rotations aim each chain's bone along its rest direction (max %.3f deg off)", s, st.aim_max_deg);
    CHECK(st.flips == 0 && st.nonunit == 0 && st.nans == 0,
          "%s: no quaternion sign flip between frames (%d), all unit (%d off), no NaN (%d)", s, st.flips, st.nonunit, st.nans);
    double p50 = Pct(st.rigid, 0.5), p95 = Pct(st.rigid, 0.95);
    // (the rigid rig's error is the fused skeleton's bone-length noise and
    // the spread of the three bones off the pelvis and chest: reported)
    CHECK(p95 < 0.12, "%s: rigid rig (rest offsets, learned lengths) vs unified: median %.1f cm, p95 %.1f cm (bound 12 cm)",
          s, p50 * 100, p95 * 100);
    double f50 = Pct(st.facing_deg, 0.5);
    CHECK(!st.facing_deg.empty() && f50 < 15, "%s: the pelvis faces as the truth's hip line says: median %.1f deg off", s,
          f50);
  }
  {
    Stats st;
    bool ok = Run("walk", 25, 200, &st);
    CHECK(ok && st.posed > 100 && st.fk_max < 0.01 && st.flips == 0 && st.nans == 0 && st.aim_max_deg < 0.5,
          "layout 25 (walk): %d posed, FK max %.2e m, %d flips, aim %.3f deg", st.posed, st.fk_max, st.flips,
          st.aim_max_deg);
  }
  // Gaps: a joint lost, then NaN positions, then nobody: the last good pose
  // held, never NaN; a turn on the spot keeps the sign continuous.
  {
    char err[128];
    pose_builder *pb = pose_builder_create(20, err, sizeof(err));
    unified_skeleton u;
    body_pose a, b;
    Tpose(&u, 0.3f);
    int rc0 = pose_builder_step(pb, &u, &a);
    float fk[SKELETON_MAX_JOINTS][3];
    pose_forward(&a, 1, fk);
    double rest_err = 0;
    for (int j = 0; j < 20; j++) rest_err = std::max(rest_err, Dist(fk[j], u.joint[j].pos));
    CHECK(rc0 == 0 && rest_err < 1e-4, "a T-pose turned 0.3 rad: the rigid rig reproduces it (%.1e m)", rest_err);
    unified_skeleton g = u;
    g.joint[V1_ELBOW_LEFT].state = JOINT_NOT_TRACKED;
    g.joint[V1_ELBOW_LEFT].pos[0] = NAN;
    g.joint[V1_WRIST_LEFT].pos[1] = INFINITY;
    int rc1 = pose_builder_step(pb, &g, &b);
    const body_pose held = b;
    pose_forward(&b, 0, fk);
    bool finite = true;
    for (int j = 0; j < 20; j++)
      for (int k = 0; k < 3; k++) finite &= std::isfinite(fk[j][k]) != 0;
    CHECK(rc1 == 0 && finite && b.state[V1_ELBOW_LEFT] == 0 && b.state[V1_WRIST_LEFT] == 0 &&
              Dist(fk[V1_ELBOW_LEFT], u.joint[V1_ELBOW_LEFT].pos) < 1e-3,
          "a lost elbow and a non-finite wrist: held where they were, state 0, no NaN");
    unified_skeleton none;
    std::memset(&none, 0, sizeof(none));
    none.layout = 20;
    int rc2 = pose_builder_step(pb, &none, &b);
    CHECK(rc2 == -ENODATA && std::memcmp(b.rotation, held.rotation, sizeof(b.rotation)) == 0 &&
              std::isfinite(b.root[0]) && b.state[0] == 0,
          "nobody tracked: -ENODATA and the last pose held (rc %d)", rc2);
    // A full turn in 36 steps: the root's quaternion goes through w = 0;
    // without the sign rule it would flip.
    pose_builder_reset(pb);
    int flips = 0, raw_flips = 0;
    body_pose last;
    for (int i = 0; i <= 72; i++) {
      Tpose(&u, float(i) * float(M_PI) / 18.0f);
      pose_builder_step(pb, &u, &b);
      if (i > 0) {
        double d = 0;
        for (int k = 0; k < 4; k++) d += double(b.rotation[0][k]) * last.rotation[0][k];
        flips += d <= 0;
        // the detector itself: the canonical (w >= 0) form must flip
        float c1[4], c0[4];
        for (int k = 0; k < 4; k++) {
          c1[k] = b.rotation[0][0] < 0 ? -b.rotation[0][k] : b.rotation[0][k];
          c0[k] = last.rotation[0][0] < 0 ? -last.rotation[0][k] : last.rotation[0][k];
        }
        double dc = 0;
        for (int k = 0; k < 4; k++) dc += double(c1[k]) * c0[k];
        raw_flips += dc <= 0;
      }
      last = b;
    }
    CHECK(flips == 0 && raw_flips > 0,
          "two turns on the spot: no sign flip (%d), where w >= 0 alone would flip %d times", flips, raw_flips);
    // encode / decode
    uint8_t buf[POSE_MSG_SIZE];
    int n = pose_msg_encode(&a, buf, sizeof(buf));
    body_pose d;
    char why[160];
    int rc3 = n == POSE_MSG_SIZE ? pose_msg_decode(buf, n, &d, why, sizeof(why)) : -1;
    CHECK(rc3 == 0 && std::memcmp(d.rotation, a.rotation, sizeof(a.rotation)) == 0 &&
              std::memcmp(d.offset, a.offset, sizeof(a.offset)) == 0,
          "pose_t encodes to %d bytes (%d expected) and decodes to the same pose", n, POSE_MSG_SIZE);
    const uint8_t nan_be[4] = {0x7f, 0xc0, 0, 0};  // LCM is big-endian
    std::memcpy(buf + 8 + 8 + 8 + 1 + 25 + 600 + 12 + 16 * 3, nan_be, 4);
    int rc4 = pose_msg_decode(buf, n, &d, why, sizeof(why));
    CHECK(rc4 == -EBADMSG && std::strstr(why, "rotation[3]"), "a NaN in rotation[3] is refused by name: %s", why);
    int rc5 = pose_msg_decode(buf, n - 1, &d, why, sizeof(why));
    CHECK(rc5 == -EBADMSG && std::strstr(why, "bytes"), "a short pose_t is refused: %s", why);
    pose_builder_destroy(pb);
  }
  {
    Stats st;
    long allocs = -1;
    g_allocs = 0;
#if defined(__SANITIZE_ADDRESS__)
    std::printf("# ASan build: allocations cannot be counted, the zero-allocation check is not made\n");
    return test_done();
#endif
    bool ok = Run("dance", 20, 150, &st, nullptr, true, &allocs);
    {
      // what the loop adds per frameset (informational): one step on a
      // fixed skeleton, many times
      char e2[64];
      pose_builder *pb = pose_builder_create(20, e2, sizeof(e2));
      unified_skeleton u;
      body_pose bp;
      Tpose(&u, 0.4f);
      timespec t0, t1;
      clock_gettime(CLOCK_MONOTONIC, &t0);
      for (int i = 0; i < 20000; i++) {
        u.joint[V1_HAND_LEFT].pos[1] += 1e-5f;
        pose_builder_step(pb, &u, &bp);
      }
      clock_gettime(CLOCK_MONOTONIC, &t1);
      std::printf("# pose_builder_step: %.2f us per skeleton\n",
                  ((t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec)) / 20000 / 1e3);
      pose_builder_destroy(pb);
    }
    CHECK(ok && st.posed > 50 && allocs == 0,
          "pose_builder_step + pose_forward: %ld heap allocations over %d frames (want 0)", allocs, st.posed);
  }
  return test_done();
}
