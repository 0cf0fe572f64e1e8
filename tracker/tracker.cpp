// tracker.cpp - the tracker's pipeline behind tracker.h: scene, the actor's
// region, acquisition from the silhouette, the per-frame fit, loss and
// re-acquisition, the skeleton it reports.
#include "tracker.h"

#include "debug.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <new>

#include "body.h"
#include "extremity.h"
#include "fit.h"
#include "scene.h"

using mocap::track::Body;
using mocap::track::FitParams;
using mocap::track::FitStats;
using mocap::track::Fitter;
using mocap::track::Kinematics;
using mocap::track::Mat3;
using mocap::track::Pose;
using mocap::track::Prim;
using mocap::track::Scene;
using mocap::track::Shape;
using mocap::track::Vec3;
namespace tk = mocap::track;

namespace {

constexpr int kMaxPts = 4096;
constexpr int kLostFrames = 4;        // frames without the region: lost
constexpr float kMinInlierFrac = 0.6f;  // of the region's points explained
constexpr float kEdgeLoss = 0.965f;     // seen over true width of a limb
constexpr float kSuspectEnergy = 2.0e-4f;  // a fit this poor gets more challengers

int64_t ThreadCpuUs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}

Mat3 YawFrame(const Vec3 &up, const Vec3 &forward) {
  Vec3 z = forward - forward.dot(up) * up;
  z.normalize();
  const Vec3 x = up.cross(z);
  Mat3 R;
  R.col(0) = x;
  R.col(1) = up;
  R.col(2) = z;
  return R;
}

}  // namespace

struct tracker {
  tracker_config cfg;
  const skeleton_layout *lay = nullptr;
  Scene scene;
  Body body;
  Fitter fitter;
  Shape shape;
  Pose pose, prev;
  bool have_prev = false;
  int state = TRACKER_SEARCHING;
  int lost = 0;
  int seen_candidate = 0;
  int acquisitions = 0, losses = 0;
  int64_t frames_tracked = 0;
  int64_t frames_learned = 0;  // frames the shape was learned from
  float girth = 1.0f;          // body radii over the generic ones
  float torso_girth = 1.0f;    // the torso's, from its depth seen side-on
  int torso_seen = 0;          // side-on measurements of it so far
  bool stature_final = false;  // measured with the whole body in view
  int ch_next = 0;           // the challengers' rota
  int challenges_won = 0;
  int bad_fit = 0;           // frames in a row the model explained too little
  FitParams base;            // the fit's weights
  tk::Extremities ends;
  tk::Extremity ext[tk::kMaxExtremities];
  int next = 0;
  tk::TipTarget tips[tk::kMaxTips];
  int ntips = 0;
  float top_ratio = 1.0f;    // head top over stature in the model's own rest
  Vec3 *pts = nullptr;       // the actor's points (kMaxPts)
  int npts = 0;
  FitStats st;
  Kinematics kin;            // scratch for forward kinematics
  float colour_cue = 0;      // +1 face seen, -1 back of the head seen
  bool have_colour_cue = false;
  int region_px = 0, others = 0;
  // The actor's appearance: the chromaticity (r, g of r+g+b) of their
  // clothes at the torso, learned while they are tracked alone in view;
  // used only when another person is in view (AppearanceGate).
  float app[2] = {};
  int app_n = 0;
  int app_mismatch = 0;  // frames in a row the tracked body looked other
  float flip_evidence = 0;  // Challengers(): for the mirror hypothesis
  // acquisition under way (AcquireStage): its stage, the two best poses so
  // far with their energies, and the hip centre they were fitted at
  int acq_stage = 0, acq_n = 0;
  Pose acq_pose[2];
  float acq_e[2] = {};
  Vec3 acq_hip = Vec3::Zero();
};

namespace {

// The model's own head top over stature in its rest pose (so that a
// measured top of head gives the model's stature).
float TopRatio(tracker *t) {
  Shape s;
  tk::DefaultShape(t->lay, 1.0f, &s);
  Pose p;
  Kinematics *k = &t->kin;
  t->body.Forward(p, s, k);
  float lo = 1e9f;
  for (int sd = 0; sd < 2; sd++) {
    lo = std::min(lo, k->p[t->body.leg(sd, 2)].y() - 0.045f);
    lo = std::min(lo, k->p[t->body.leg(sd, 3)].y() - 0.02f);
  }
  const float top = k->p[tk::kHeadCentre].y() + s.head_r;
  return top - lo;
}

void NotTracked(const tracker *t, skeleton *out) {
  std::memset(out, 0, sizeof(*out));
  out->layout = t->lay->njoints;
  out->convention = SKELETON_BODY;
  out->confidence = 0;
}

// fn(R, G, B) for the colour pixels on a grid of `step` in the disc of
// radius r px around (u, v) whose depth (where there is depth) is within
// tol_m of z_m.
template <typename Fn>
void ForDisc(const camera_frame &f, float u, float v, int r, int step,
             float z_m, float tol_m, Fn fn) {
  for (int dy = -r; dy <= r; dy += step)
    for (int dx = -r; dx <= r; dx += step) {
      if (dx * dx + dy * dy > r * r) continue;
      const int x = static_cast<int>(u) + dx, y = static_cast<int>(v) + dy;
      if (x < 0 || y < 0 || x >= f.k.width || y >= f.k.height) continue;
      const size_t i = static_cast<size_t>(y) * f.k.width + x;
      if (f.depth) {
        const float z = f.depth[i] * 0.001f;
        if (z <= 0 || std::fabs(z - z_m) > tol_m) continue;
      }
      fn(f.colour[3 * i], f.colour[3 * i + 1], f.colour[3 * i + 2]);
    }
}

// Face (skin) against the back of the head (hair) in the colour image, in
// a disc around the head's projection: +1 all skin, -1 all hair.
bool ColourCue(tracker *t, const camera_frame &f, const Vec3 &head,
               float head_r, float *cue) {
  if (!f.colour || !t->cfg.use_colour) return false;
  float p[3] = {head.x(), head.y(), head.z()}, u, v;
  if (camera_project(&f.k, p, &u, &v) < 0) return false;
  const float rpx = 0.6f * head_r * f.k.fx / head.z();
  const int r = std::max(2, static_cast<int>(rpx));
  int skin = 0, hair = 0;
  ForDisc(f, u, v, r, std::max(1, r / 5), head.z(), 0.25f,
          [&](int R, int G, int B) {
            const int mx = std::max(R, std::max(G, B)),
                      mn = std::min(R, std::min(G, B));
            // Kovac et al.'s skin rule; dark and unsaturated is hair.
            if (R > 95 && G > 40 && B > 20 && mx - mn > 15 && R > G &&
                R > B && R - G > 15)
              skin++;
            else if (R + G + B < 220)
              hair++;
          });
  if (skin + hair < 6) return false;
  *cue = static_cast<float>(skin - hair) / static_cast<float>(skin + hair);
  return true;
}

// Angle between the body's forward and the direction to the camera.
float FacingDeg(const Pose &p, const Vec3 &up) {
  Vec3 fw = p.R.col(2);
  fw -= fw.dot(up) * up;
  Vec3 to = -p.t;
  to -= to.dot(up) * up;
  if (fw.norm() < 1e-6f || to.norm() < 1e-6f) return -1;
  const float c = fw.normalized().dot(to.normalized());
  return std::acos(std::max(-1.0f, std::min(1.0f, c))) * 57.2957795f;
}

// The colour cue as an energy: a face seen makes a pose that turns its back
// to the camera cost more, and the back of a head the other way round.
float CueEnergy(const tracker *t, const Pose &p) {
  if (!t->have_colour_cue) return 0;
  const float f = FacingDeg(p, t->scene.up());
  if (f < 0) return 0;
  const float c = std::cos(f / 57.2957795f);
  return t->base.w_cue * std::max(0.0f, -t->colour_cue * c);
}

void CollectPoints(tracker *t) {
  const Scene &sc = t->scene;
  const int n = sc.w() * sc.h();
  int cnt = 0;
  for (int i = 0; i < n; i++) cnt += sc.actor(i);
  t->region_px = cnt;
  const int want = std::min(t->cfg.max_points, kMaxPts);
  const int step = std::max(1, (cnt + want - 1) / want);
  int k = 0, m = 0;
  for (int i = 0; i < n && m < want; i++) {
    if (!sc.actor(i)) continue;
    if (k++ % step == 0) t->pts[m++] = sc.xyz(i);
  }
  t->npts = m;
}

// Mean chromaticity of the colour image in a disc of radius_m around the
// camera-frame point `at`, over pixels whose depth is within 0.2 m of it.
bool TorsoChroma(const tracker *t, const camera_frame &f, const Vec3 &at,
                 float radius_m, float out[2]) {
  if (!f.colour || !t->cfg.use_colour || at.z() < 0.3f) return false;
  float p[3] = {at.x(), at.y(), at.z()}, u, v;
  if (camera_project(&f.k, p, &u, &v) < 0) return false;
  const int r = std::max(2, static_cast<int>(radius_m * f.k.fx / at.z()));
  double sr = 0, sg = 0;
  int n = 0;
  ForDisc(f, u, v, r, std::max(1, r / 4), at.z(), 0.2f,
          [&](int R, int G, int B) {
            const int sum = R + G + B;
            if (sum < 30) return;  // too dark for a colour
            sr += static_cast<double>(R) / sum;
            sg += static_cast<double>(G) / sum;
            n++;
          });
  if (n < 8) return false;
  out[0] = static_cast<float>(sr / n);
  out[1] = static_cast<float>(sg / n);
  return true;
}

// How far a chromaticity is from the actor's (0 when nothing is known).
float AppearanceDistance(const tracker *t, const float c[2]) {
  if (t->app_n < 30) return 0;
  return std::hypot(c[0] - t->app[0], c[1] - t->app[1]);
}

// Clothes of another colour than the actor's (chromaticity distance): a
// bystander, not them.
constexpr float kOtherClothes = 0.06f;

// Is region g's torso of another colour than the actor's?
bool LooksOther(const tracker *t, const camera_frame &f, const tk::Region &g) {
  float c[2];
  return t->app_n >= 30 && TorsoChroma(t, f, g.centroid, 0.1f, c) &&
         AppearanceDistance(t, c) > kOtherClothes;
}

// The actor's appearance, learned from their torso while they are alone in
// view and well fitted; with someone else in view, true when the tracked
// body's torso has looked of another colour for 4 frames running (a fit
// that went over to a bystander crossing in front of the actor).
bool AppearanceGate(tracker *t, const camera_frame &f) {
  t->body.Forward(t->pose, t->shape, &t->kin);
  float c[2];
  if (!TorsoChroma(t, f, t->kin.p[t->lay->spine], 0.08f, c)) return false;
  if (t->others == 0) {
    t->app_mismatch = 0;
    if (t->st.inliers < 0.8f * t->npts) return false;
    const float rate = t->app_n < 30 ? 1.0f / (t->app_n + 1) : 0.02f;
    t->app[0] += rate * (c[0] - t->app[0]);
    t->app[1] += rate * (c[1] - t->app[1]);
    t->app_n++;
    return false;
  }
  if (AppearanceDistance(t, c) > kOtherClothes)
    t->app_mismatch++;
  else
    t->app_mismatch = 0;
  return t->app_mismatch >= 4;
}

// Choose the actor's region: the one nearest the predicted root while
// tracking; when searching, the person nearest the optical axis. With
// more than one person in view, a region whose clothes are of another
// colour than the actor's is passed over.
int ChooseRegion(tracker *t, const camera_frame &f) {
  const Scene &sc = t->scene;
  int best = -1;
  float bd = 1e9f;
  t->others = 0;
  int persons = 0;
  for (int r = 0; r < sc.nregions(); r++) persons += sc.region(r).person;
  const bool crowd = persons >= 2;
  if (t->state != TRACKER_SEARCHING) {
    const Vec3 root = t->pose.t;
    for (int r = 0; r < sc.nregions(); r++) {
      const tk::Region &g = sc.region(r);
      if (g.npix < t->cfg.min_region_px / 2) continue;
      if (crowd && LooksOther(t, f, g)) continue;
      const Vec3 d = g.centroid - root;
      const float dh = (d - d.dot(sc.up()) * sc.up()).norm();
      if (dh < 0.8f && dh < bd) {
        bd = dh;
        best = r;
      }
    }
  } else {
    for (int r = 0; r < sc.nregions(); r++) {
      const tk::Region &g = sc.region(r);
      // A person within the sensor's working range; one cut by the image's
      // edge is taken only if nobody is wholly in view.
      if (!g.person || g.plan[1] > t->cfg.max_body_range_m) continue;
      if (crowd && LooksOther(t, f, g)) continue;
      const float lateral = std::fabs(g.plan[0]) + 0.1f * g.plan[1] +
                            (g.border ? 10.0f : 0.0f);
      if (lateral < bd) {
        bd = lateral;
        best = r;
      }
    }
  }
  for (int r = 0; r < sc.nregions(); r++)
    if (r != best && sc.region(r).person) t->others++;
  return best;
}

// Match the model's ends (head, hands, feet) at `pose` to the depth's
// geodesic ends: nearest pairs first, each within its gate.
void MatchEnds(tracker *t, const Pose &pose) {
  t->body.Forward(pose, t->shape, &t->kin);
  int pt[5];
  float gate[5], rad[5];
  // The head is left out: it is always where the torso says, and a hand
  // raised to the face (a boxer's guard) would be matched to it.
  pt[0] = tk::kHeadCentre;
  gate[0] = 0.0f;
  rad[0] = t->shape.head_r;
  for (int sd = 0; sd < 2; sd++) {
    pt[1 + sd] = t->body.arm(sd, 3);
    gate[1 + sd] = 0.45f;
    rad[1 + sd] = t->shape.rad[t->body.bone_of(t->body.arm(sd, 2),
                                                t->body.arm(sd, 3))];
    pt[3 + sd] = t->body.leg(sd, 3);
    gate[3 + sd] = 0.35f;
    rad[3 + sd] = t->shape.rad[t->body.bone_of(t->body.leg(sd, 2),
                                                t->body.leg(sd, 3))];
  }
  bool used_e[tk::kMaxExtremities] = {}, used_p[5] = {};
  t->ntips = 0;
  // An end the model already explains (on some capsule's surface) says
  // nothing new: a hand resting on the thigh makes an "end" mid-thigh.
  Prim prims[tk::kMaxPrims];
  const int np = t->body.Prims(t->shape, prims);
  for (int e = 0; e < t->next; e++) {
    const Vec3 &x = t->ext[e].p;
    for (int k = 0; k < np && !used_e[e]; k++) {
      const Vec3 &a = t->kin.p[prims[k].a], &b = t->kin.p[prims[k].b];
      const Vec3 ab = b - a;
      const float l2 = ab.squaredNorm();
      float u = l2 > 1e-12f ? (x - a).dot(ab) / l2 : 0.0f;
      u = u < 0 ? 0 : u > 1 ? 1 : u;
      if ((x - (a + u * ab)).norm() - prims[k].r < 0.06f) used_e[e] = true;
    }
  }
  for (int round = 0; round < 5; round++) {
    int be = -1, bp = -1;
    float bd = 1e9f;
    for (int e = 0; e < t->next; e++) {
      if (used_e[e]) continue;
      for (int k = 0; k < 5; k++) {
        if (used_p[k]) continue;
        const float d = (t->kin.p[pt[k]] - t->ext[e].p).norm();
        if (d < gate[k] && d < bd) {
          bd = d;
          be = e;
          bp = k;
        }
      }
    }
    if (be < 0) break;
    used_e[be] = used_p[bp] = true;
    tk::TipTarget &tt = t->tips[t->ntips++];
    tt.point = pt[bp];
    tt.target = t->ext[be].p;
    tt.r = rad[bp] + 0.02f;
  }
}

Pose Predict(const tracker *t) {
  if (!t->have_prev) return t->pose;
  Pose p = t->pose;
  const float k = 0.7f;
  p.t = t->pose.t + k * (t->pose.t - t->prev.t);
  for (int i = tk::kLumbarFlex; i < tk::kNumDof; i++)
    p.q[i] = t->pose.q[i] + k * (t->pose.q[i] - t->prev.q[i]);
  const Mat3 dR = t->pose.R * t->prev.R.transpose();
  Eigen::AngleAxisf aa(dR);
  p.R = Eigen::AngleAxisf(k * aa.angle(), aa.axis()).toRotationMatrix() *
        t->pose.R;
  tk::ClampPose(&p);
  return p;
}

// Acquisition: the body model placed on the region's silhouette under
// kHypotheses hypotheses of facing (8 yaws) and arm pose (3), coarse fits
// of kPerStage of them per frame while the two best so far are followed
// (2 iterations each on every new frame), then a fine fit of those two; the
// better wins. Spread over frames so that no frame costs more than about a
// tracking frame (issue 11: 5 ms p99 per camera frame); the person is
// acquired kStages + 1 frames after the search found them (0.43 s).
constexpr int kHypotheses = 24, kPerStage = 2,
              kStages = kHypotheses / kPerStage;

// The hip centre: the points at hip height, pushed back from the surface
// the camera sees toward the body's axis, at the rest pose's hip height.
Vec3 AcquireHip(tracker *t, const tk::Region &g) {
  const Scene &sc = t->scene;
  const Vec3 up = sc.up();
  const float top = g.top_m > 0.5f ? g.top_m : 1.7f;
  Vec3 hip = Vec3::Zero();
  int n = 0;
  const float h0 = 0.45f * top, h1 = 0.62f * top;
  for (int i = 0; i < t->npts; i++) {
    const float hgt = sc.Height(t->pts[i]);
    if (hgt > h0 && hgt < h1) {
      hip += t->pts[i];
      n++;
    }
  }
  hip = n ? Vec3(hip / static_cast<float>(n)) : g.centroid;
  Vec3 away = hip;
  away -= away.dot(up) * up;
  away.normalize();
  hip += 0.08f * away;
  Pose rest;
  t->body.Forward(rest, t->shape, &t->kin);
  float lo = 1e9f;
  for (int sd = 0; sd < 2; sd++)
    lo = std::min(lo, t->kin.p[t->body.leg(sd, 2)].y() - 0.045f);
  return hip + (-lo - sc.Height(hip)) * up;
}

// Hypothesis h: arms h / 8 (down, guard, out), facing h % 8 eighths of a
// turn from the camera.
Pose AcquireHypothesis(const tracker *t, int h, const Vec3 &hip) {
  const Vec3 up = t->scene.up();
  const int arms = h / 8;
  const float a = (h % 8) * static_cast<float>(M_PI) / 4;
  const Vec3 fw = Eigen::AngleAxisf(a, up) * Vec3(-hip);
  Pose p;
  p.t = hip;
  p.R = YawFrame(up, fw);
  for (int sd = 0; sd < 2; sd++) {
    const int a0 = tk::kArmL + 8 * sd;
    if (arms == 0) {
      p.q[a0 + tk::kShAbd] = 0.15f;
      p.q[a0 + tk::kElbow] = 0.2f;
    } else if (arms == 1) {
      p.q[a0 + tk::kShFlex] = 0.7f;
      p.q[a0 + tk::kShAbd] = 0.25f;
      p.q[a0 + tk::kElbow] = 1.9f;
    } else {
      p.q[a0 + tk::kShAbd] = 1.2f;
      p.q[a0 + tk::kElbow] = 0.3f;
    }
  }
  return p;
}

void AcquireBegin(tracker *t, const tk::Region &g, bool new_person) {
  if (new_person) {
    // A stature from the top of the head, generic proportions for it; the
    // lengths and radii are then learned from the depth. A person cut by
    // the image's edge may not show their head: a provisional stature,
    // measured again once they are wholly in view (Stature()).
    const float top = g.top_m > 0.5f ? g.top_m : 1.7f;
    const float st = g.border ? std::max(1.70f, top / t->top_ratio)
                              : top / t->top_ratio;
    tk::DefaultShape(t->lay, std::min(2.3f, std::max(1.0f, st)), &t->shape);
    t->frames_learned = 0;
    t->girth = 1.0f;
    t->torso_girth = 1.0f;
    t->torso_seen = 0;
    t->stature_final = !g.border;
  }
  t->acq_stage = 0;
  t->flip_evidence = 0;
  t->acq_n = 0;
  t->state = TRACKER_ACQUIRING;
}

// One frame of acquisition; true when it is done (t->pose then holds the
// winner and the state is TRACKING).
bool AcquireStage(tracker *t, const tk::Region &g) {
  const Scene &sc = t->scene;
  const Vec3 hip = AcquireHip(t, g);
  FitParams coarse = t->base;
  coarse.iterations = 4;
  coarse.w_temporal = 0;
  coarse.gate0 = 0.4f;
  coarse.gate1 = 0.2f;
  coarse.scale0 = coarse.scale1 = 0.06f;
  auto energy = [&](const Pose &p, const FitParams &fp) {
    return t->fitter.Energy(sc, t->pts, t->npts, p, t->shape, fp, nullptr) +
           CueEnergy(t, p);
  };
  if (t->acq_stage < kStages) {
    // the two best so far follow the person onto this frame
    FitParams follow = coarse;
    follow.iterations = 2;
    for (int k = 0; k < t->acq_n; k++) {
      Pose p = t->acq_pose[k];
      p.t += hip - t->acq_hip;
      t->fitter.Fit(sc, t->pts, t->npts, p, follow, &p, &t->shape, nullptr);
      t->acq_pose[k] = p;
      t->acq_e[k] = energy(p, coarse);
    }
    t->acq_hip = hip;
    t->pose.t = hip;  // where ChooseRegion looks for the person next frame
    for (int h = t->acq_stage * kPerStage;
         h < (t->acq_stage + 1) * kPerStage; h++) {
      Pose p = AcquireHypothesis(t, h, hip);
      t->fitter.Fit(sc, t->pts, t->npts, p, coarse, &p, &t->shape, nullptr);
      const float e = energy(p, coarse);
      // keep the two lowest energies, in order
      int at = t->acq_n;
      while (at > 0 && t->acq_e[at - 1] > e) at--;
      if (at >= 2) continue;
      if (t->acq_n < 2) t->acq_n++;
      for (int k = t->acq_n - 1; k > at; k--) {
        t->acq_pose[k] = t->acq_pose[k - 1];
        t->acq_e[k] = t->acq_e[k - 1];
      }
      t->acq_pose[at] = p;
      t->acq_e[at] = e;
    }
    t->acq_stage++;
    return false;
  }
  // The fine fit of the two, on this frame.
  FitParams fine = t->base;
  fine.iterations = 5;
  fine.w_temporal = 0;
  int bi = 0;
  float be = 1e9f;
  for (int k = 0; k < t->acq_n; k++) {
    Pose p = t->acq_pose[k];
    p.t += hip - t->acq_hip;
    t->fitter.Fit(sc, t->pts, t->npts, p, fine, &p, &t->shape, nullptr);
    t->acq_pose[k] = p;
    const float e = energy(p, fine);
    if (e < be) {
      be = e;
      bi = k;
    }
  }
  t->pose = t->acq_pose[bi];
  t->have_prev = false;
  t->state = TRACKER_TRACKING;
  t->acquisitions++;
  t->frames_tracked = 0;
  return true;
}

// Half the width of a limb in the full-resolution depth at pixel (u, v)
// along image direction (du, dv): marched both ways while the depth stays on
// the same surface. Only a clean measurement counts: on both sides the march
// must end on the room (far behind, or where the working image says room),
// not on another part of the body, so a limb touching the torso or the other
// leg gives none. The smaller side in pixels, or -1.
float HalfWidthFull(const Scene &sc, const camera_frame &f, float u, float v,
                    float du, float dv, float zsurf) {
  const int W = f.k.width, H = f.k.height;
  const int x0 = static_cast<int>(u + 0.5f), y0 = static_cast<int>(v + 0.5f);
  if (x0 < 0 || y0 < 0 || x0 >= W || y0 >= H) return -1;
  const float z0 = f.depth[static_cast<size_t>(y0) * W + x0] * 0.001f;
  if (z0 <= 0 || std::fabs(z0 - zsurf) > 0.08f) return -1;
  float side[2];
  for (int s = 0; s < 2; s++) {
    const float sg = s ? -1.0f : 1.0f;
    float zl = z0;
    int last = 0, holes = 0;
    bool clean = false;
    for (int k = 1; k < 200; k++) {
      const int x = static_cast<int>(u + sg * du * k + 0.5f);
      const int y = static_cast<int>(v + sg * dv * k + 0.5f);
      if (x < 0 || y < 0 || x >= W || y >= H) return -1;
      const float z = f.depth[static_cast<size_t>(y) * W + x] * 0.001f;
      if (z <= 0) {  // no reading: a speckle hole, or a grazing edge
        if (++holes > 3) break;
        continue;
      }
      holes = 0;
      if (std::fabs(z - zl) > 0.04f + 0.01f * (k - last)) {
        // the surface ends: on the room, or on another part of the body?
        const int wx = x / sc.stride(), wy = y / sc.stride();
        const int wi = std::min(wy, sc.h() - 1) * sc.w() + std::min(wx, sc.w() - 1);
        clean = z > zl + 0.3f || sc.label(wi) == tk::kPxBackground ||
                sc.label(wi) == tk::kPxFloor;
        break;
      }
      zl = z;
      last = k;
    }
    if (!clean) return -1;
    side[s] = last + 0.5f;
  }
  return std::min(side[0], side[1]);
}

// Radii from the girth factors: the limbs' and the head's follow the limbs,
// the torso's its own once it has been seen side-on (the limbs' until then).
void ApplyGirth(tracker *t, const Shape &ref) {
  if (!t->torso_seen) t->torso_girth = t->girth;
  for (int b = 0; b < t->lay->nbones; b++) t->shape.rad[b] = ref.rad[b] * t->girth;
  t->shape.torso_r = ref.torso_r * t->torso_girth;
  t->shape.torso_half_w = ref.torso_half_w * t->torso_girth;
  t->shape.head_r = ref.head_r * (0.5f + 0.5f * t->girth);
}

// The torso's depth (front to back) is its own: people differ more in it
// than in their limbs, and a torso modelled too thin puts the hips, spine
// and shoulders nearer the camera by the difference (2-3 cm on a broad
// body, with the limbs' girth applied to it), the same way on every
// camera, where calibration cannot see it. Seen side-on (the body turned
// 65-115 degrees from the camera), the torso's width in the image is its
// depth: measured across the lower torso, where the arms hang beside it
// rather than in front (the narrowest of four heights: an arm or a hand
// can only widen the silhouette).
void LearnTorsoGirth(tracker *t, const Shape &ref, float rate) {
  const Scene &sc = t->scene;
  const float facing = FacingDeg(t->pose, sc.up());
  if (facing < 0) return;
  const float c = std::fabs(std::cos(facing / 57.2957795f));
  if (c > std::cos(65.0f / 57.2957795f)) return;
  const Kinematics &k = t->kin;
  const Vec3 A = 0.5f * (k.p[tk::kTorsoBottomL] + k.p[tk::kTorsoBottomR]);
  const Vec3 B = 0.5f * (k.p[tk::kTorsoTopL] + k.p[tk::kTorsoTopR]);
  float ua, va, ub, vb;
  if (!sc.Project(A, &ua, &va) || !sc.Project(B, &ub, &vb)) return;
  float du = ub - ua, dv = vb - va;
  const float len = std::sqrt(du * du + dv * dv);
  if (len < 6.0f) return;
  du /= len;
  dv /= len;
  // The silhouette's width across the torso (working pixels), walking out
  // from the axis both ways until the person ends (the near arm, side-on,
  // lies inside the torso's outline and does not count).
  float hw[4];
  int n = 0;
  for (float fr = 0.15f; fr < 0.6f && n < 4; fr += 0.14f) {
    const float u0 = ua + fr * (ub - ua), v0 = va + fr * (vb - va);
    float side[2];
    bool ok = true;
    for (int sd = 0; sd < 2 && ok; sd++) {
      const float sg = sd ? -1.0f : 1.0f;
      int last = -1;
      for (int st = 0; st < 60; st++) {
        const int x = static_cast<int>(u0 - sg * dv * st + 0.5f);
        const int y = static_cast<int>(v0 + sg * du * st + 0.5f);
        if (x < 1 || y < 1 || x >= sc.w() - 1 || y >= sc.h() - 1) {
          ok = false;  // cut by the image's edge: no width
          break;
        }
        const int i = y * sc.w() + x;
        if (sc.actor(i)) {
          last = st;
        } else if (st - last > 1) {
          break;  // two pixels off the person: its edge
        }
      }
      if (last < 0) ok = false;
      side[sd] = last + 0.5f;
    }
    if (!ok) continue;
    const Vec3 X = A + fr * (B - A);
    hw[n++] = 0.5f * (side[0] + side[1]) * X.z() / sc.fx();
  }
  if (n < 2) return;
  const float best = *std::min_element(hw, hw + n);
  // half-width seen = r + half_w |cos|, half_w = ratio r (the model's)
  const float ratio = ref.torso_half_w / ref.torso_r;
  const float r = best / (1.0f + ratio * c);
  const float meas = std::max(0.6f, std::min(1.8f, r / ref.torso_r));
  // the first measurements are averaged, then a running mean
  t->torso_seen++;
  t->torso_girth += std::max(rate, 1.0f / t->torso_seen) *
                    (meas - t->torso_girth);
}

// The body's girth from its silhouette. A capsule of radius r is 2r wide in
// the image whatever its depth; the depth points alone cannot tell it from
// a thinner one nearer the camera, and a wrong girth puts every joint off by
// the difference. Limbs seen clear against the room give their width across
// the projected axis; their ratio to the generic radii is one girth factor
// (a running mean) that scales every radius and the torso's width.
void LearnGirth(tracker *t, const camera_frame &f, float rate) {
  const Scene &sc = t->scene;
  Prim prims[tk::kMaxPrims];
  const int np = t->body.Prims(t->shape, prims);
  Shape ref;
  tk::DefaultShape(t->lay, t->shape.stature, &ref);
  t->body.Forward(t->pose, t->shape, &t->kin);
  double sum = 0;
  int cnt = 0;
  for (int k = 0; k < np; k++) {
    const Prim &pr = prims[k];
    if (pr.part != tk::kPartArm && pr.part != tk::kPartLeg) continue;
    if (pr.bone == 255 || ref.rad[pr.bone] <= 0) continue;
    const Vec3 &A = t->kin.p[pr.a], &B = t->kin.p[pr.b];
    float pa[3] = {A.x(), A.y(), A.z()}, pb[3] = {B.x(), B.y(), B.z()};
    float ua, va, ub, vb;
    if (camera_project(&f.k, pa, &ua, &va) < 0 ||
        camera_project(&f.k, pb, &ub, &vb) < 0)
      continue;
    float du = ub - ua, dv = vb - va;
    const float len = std::sqrt(du * du + dv * dv);
    if (len < 24.0f) continue;  // seen end-on: no width to measure
    du /= len;
    dv /= len;
    for (float fr = 0.35f; fr < 0.7f; fr += 0.15f) {
      const Vec3 X = A + fr * (B - A);
      const float hw = HalfWidthFull(sc, f, ua + fr * (ub - ua),
                                     va + fr * (vb - va), -dv, du,
                                     X.z() - pr.r);
      if (hw <= 0) continue;
      // A structured-light sensor loses the limb's grazing edges (no
      // reading where the surface turns away by more than about 75 deg:
      // the outer 3-4 % of the radius): the seen width is that much short.
      sum += (hw * X.z() / f.k.fy) / (kEdgeLoss * ref.rad[pr.bone]);
      cnt++;
    }
  }
  if (cnt >= 3) {
    const float meas =
        std::max(0.6f, std::min(1.6f, static_cast<float>(sum / cnt)));
    t->girth += rate * (meas - t->girth);
  }
  LearnTorsoGirth(t, ref, rate);
  ApplyGirth(t, ref);
}

// A stature measured while the head was out of view is replaced by one
// from the top of the head once the whole body is in view and upright
// (knees and back nearly straight), and the shape is learned again.
void Stature(tracker *t, const tk::Region &g) {
  if (t->stature_final || g.border) return;
  const float *q = t->pose.q;
  const bool upright = std::fabs(q[tk::kLumbarFlex]) < 0.25f &&
                       q[tk::kLegL + tk::kKnee] < 0.3f &&
                       q[tk::kLegR + tk::kKnee] < 0.3f;
  if (!upright) return;
  const float st = std::min(2.3f, std::max(1.0f, g.top_m / t->top_ratio));
  t->stature_final = true;
  if (std::fabs(st - t->shape.stature) < 0.03f) return;
  tk::DefaultShape(t->lay, st, &t->shape);
  const Shape ref = t->shape;
  ApplyGirth(t, ref);
  t->frames_learned = 0;
}

// Challengers: the fit can settle in a wrong minimum (turned by a few tens
// of degrees with the legs crossed, an arm lost to the torso, front for
// back, drawn toward the camera). Each frame two alternatives to the
// tracked pose (four when it fits badly) are fitted to the same frame, from
// a rota of 20 (the mirror hypothesis, the body turned 15/30/60 degrees
// either way, moved 6 cm back along the line of sight, limbs back to
// neutral, turned square side-on and set back), and the best replaces the
// tracked pose if it explains the frame clearly better (0.85 x the
// energy). The mirror hypothesis explains the silhouette about as well:
// the joints' limits (knees and elbows bend one way, feet point forward)
// and the colour cue tell front from back, and it wins only on evidence
// gathered over its trials (below log(kFlipWin)).
// Measured (test_tracker, reach): an actor seen 45 degrees from the side
// held a pose 20 degrees turned and 5 cm toward the camera with twice the
// truth's energy until the 15-degree and line-of-sight challengers were
// added (10.0 -> 1.7 cm); one flip win either way swapped left and right
// for 4-8 frames at a time until the evidence was summed.
constexpr float kFlipWin = 0.6f;
void Challengers(tracker *t, int n, const FitParams &base) {
  const Scene &sc = t->scene;
  FitParams p = base;
  p.iterations = 4;
  p.w_temporal = 0;
  const float em = t->fitter.Energy(sc, t->pts, t->npts, t->pose, t->shape,
                                    p, nullptr) + CueEnergy(t, t->pose);
  Pose best;
  float be = 1e9f, need = 0.85f;
  for (int k = 0; k < n; k++) {
    Pose h = t->pose;
    const int which = t->ch_next++ % 20;
    const Vec3 up = sc.up();
    auto yaw = [&](float deg) {
      h.R = Eigen::AngleAxisf(deg / 57.2957795f, up).toRotationMatrix() *
            t->pose.R;
    };
    auto arm = [&](int sd, float flex, float abd, float elbow) {
      const int a0 = tk::kArmL + 8 * sd;
      for (int d = 0; d < 8; d++) h.q[a0 + d] = 0;
      h.q[a0 + tk::kShFlex] = flex;
      h.q[a0 + tk::kShAbd] = abd;
      h.q[a0 + tk::kElbow] = elbow;
    };
    switch (which) {
      case 0: case 4: case 8: case 12: case 16:
        tk::FlipPose(t->pose, up, &h);
        break;
      case 17: case 18: case 19: {
        // Side-on: the body turned square to the line of sight and set
        // back along it. A side view sees one arm and one leg; the fit
        // can turn the body 20 degrees and bring it 10-15 cm nearer, the
        // far leg beside the near one, at an energy the truth's beats by
        // 5-30 % only after several iterations combining both moves (idle,
        // a side camera: 12-20 cm per joint).
        const float f = FacingDeg(t->pose, up);
        if (f < 35.0f || f > 145.0f) break;
        Vec3 fw = t->pose.R.col(2), to = -t->pose.t;
        fw -= fw.dot(up) * up;
        to -= to.dot(up) * up;
        const float s = fw.cross(to).dot(up) >= 0 ? 1.0f : -1.0f;
        yaw(-s * (90.0f - f));
        h.t += (which == 17 ? 0.0f : which == 18 ? 0.06f : 0.12f) *
               t->pose.t.normalized();
        break;
      }
      case 1: yaw(30); break;
      case 2: yaw(-30); break;
      case 5: yaw(60); break;
      case 6: yaw(-60); break;
      case 9: yaw(15); break;
      case 10: yaw(-15); break;
      case 3: case 11: arm(which == 11, 0.1f, 0.15f, 0.3f); break;  // down
      case 7: case 15: arm(which == 15, 0.7f, 0.25f, 1.9f); break;  // guard
      case 13:  // farther along the line of sight (a fit drawn toward it)
        h.t += 0.06f * t->pose.t.normalized();
        break;
      case 14:  // legs straight
        for (int sd = 0; sd < 2; sd++)
          for (int d = 0; d < 6; d++) h.q[tk::kLegL + 6 * sd + d] = 0;
        break;
      default: break;
    }
    MatchEnds(t, h);
    FitParams q = p;
    q.tips = t->tips;
    q.ntips = t->ntips;
    t->fitter.Fit(sc, t->pts, t->npts, h, q, &h, &t->shape, nullptr);
    const float e = t->fitter.Energy(sc, t->pts, t->npts, h, t->shape, p,
                                     nullptr) + CueEnergy(t, h);
    if (which % 4 == 0) {
      // A flip (front for back) must win clearly and over several of its
      // trials (every 4th frame): where the depth cannot tell front from
      // back, single wins either way would swap left and right now and
      // then. The evidence is the decaying sum of log energy ratios.
      t->flip_evidence = 0.7f * t->flip_evidence +
                         std::log(std::max(1e-6f, e) / std::max(1e-6f, em));
      if (t->flip_evidence < std::log(kFlipWin)) {
        be = 0;  // wins whatever else was tried
        best = h;
        need = 1;
      }
      continue;
    }
    if (e / 0.85f < be / need) {
      be = e;
      best = h;
      need = 0.85f;
    }
  }
  if (be == 0) t->flip_evidence = 0;
  if (be < need * em) {
    t->pose = best;
    t->have_prev = false;
    t->challenges_won++;
  }
}

// Squared distance between the segment 0-Q (a line of sight) and A-B, and
// the parameter s in [0, 1] of its closest point on 0-Q (Ericson 5.1.9).
float SightSegment(const Vec3 &q, const Vec3 &a, const Vec3 &b, float *s) {
  const Vec3 d2 = b - a, r = -a;
  const float aa = q.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  const float c = q.dot(r), bb = q.dot(d2), den = aa * e - bb * bb;
  float sc = 0, tc;
  if (e <= 1e-12f) {
    sc = aa > 1e-12f ? std::max(0.0f, std::min(1.0f, -c / aa)) : 0.0f;
    tc = 0;
  } else {
    if (den > 1e-12f) sc = std::max(0.0f, std::min(1.0f, (bb * f - c * e) / den));
    tc = (bb * sc + f) / e;
    if (tc < 0) {
      tc = 0;
      sc = aa > 1e-12f ? std::max(0.0f, std::min(1.0f, -c / aa)) : 0.0f;
    } else if (tc > 1) {
      tc = 1;
      sc = aa > 1e-12f ? std::max(0.0f, std::min(1.0f, (bb - c) / aa)) : 0.0f;
    }
  }
  *s = sc;
  return (sc * q - (a + tc * d2)).squaredNorm();
}

// Whether the model's own body hides the surface point X (camera frame) of
// joint j: a capsule not attached to j, nor holding the joint, crosses the
// line of sight at least 4 cm in front of X. Side-on, the fit can set the
// far leg just behind the near one, at the depth the camera sees there,
// where the depth test alone passes it as seen (idle, a side camera: the
// far leg 20-24 cm off, TRACKED); the model knows it is behind the near leg.
bool HiddenByModel(const tracker *t, const Prim *prims, int np, int j,
                   const Vec3 &X) {
  const Vec3 &J = t->kin.p[j];
  const float len = X.norm();
  if (len < 1e-3f) return false;
  for (int k = 0; k < np; k++) {
    const Prim &pr = prims[k];
    if (pr.a == j || pr.b == j) continue;
    const Vec3 &A = t->kin.p[pr.a], &B = t->kin.p[pr.b];
    float s;
    const float r2 = pr.r * pr.r;
    if (SightSegment(X, A, B, &s) >= 0.8f * r2) continue;
    // the joint itself inside this capsule (a hip in the pelvis): the same
    // volume, not in front of it
    const Vec3 ab = B - A;
    const float l2 = ab.squaredNorm();
    const float tt =
        l2 > 1e-12f ? std::max(0.0f, std::min(1.0f, (J - A).dot(ab) / l2)) : 0.0f;
    if ((J - (A + tt * ab)).squaredNorm() < r2) continue;
    if (s * len < len - 0.04f) return true;
  }
  return false;
}

// Joint states from what the camera sees at each joint, and the joints'
// positions from the fitted model.
void Report(tracker *t, skeleton *out) {
  const Scene &sc = t->scene;
  NotTracked(t, out);
  float rj[SKELETON_MAX_JOINTS];
  for (int j = 0; j < SKELETON_MAX_JOINTS; j++) rj[j] = 0.05f;
  for (int b = 0; b < t->lay->nbones; b++) {
    const int c = t->lay->bones[b].child;
    if (t->shape.rad[b] > 0) rj[c] = t->shape.rad[b];
  }
  rj[t->lay->root] = t->shape.torso_r;
  Kinematics &kin = t->kin;
  t->body.Forward(t->pose, t->shape, &kin);
  Prim prims[tk::kMaxPrims];
  const int np = t->body.Prims(t->shape, prims);
  const float quality = std::max(0.0f, std::min(1.0f,
      1.0f - (t->st.residual_m - 0.01f) / 0.04f));
  out->confidence = quality * std::min(1.0f, t->st.inliers /
                                                 std::max(1.0f, 0.6f * t->npts));
  for (int j = 0; j < t->lay->njoints; j++) {
    const Vec3 &X = kin.p[j];
    joint_sample &js = out->joint[j];
    js.pos[0] = X.x();
    js.pos[1] = X.y();
    js.pos[2] = X.z();
    float u, v;
    if (!sc.Project(X, &u, &v)) continue;
    const int xi = static_cast<int>(u + 0.5f), yi = static_cast<int>(v + 0.5f);
    if (xi < 0 || yi < 0 || xi >= sc.w() || yi >= sc.h()) continue;
    // Seen if the camera's depth there is the joint's surface; hidden
    // (INFERRED) if something nearer covers it or nothing is there.
    const int i = yi * sc.w() + xi;
    const float zs = sc.z(i);
    const float ze = X.z() - rj[j];
    const float tol = 0.06f + 0.004f * X.z() * X.z();
    if (zs > 0 && sc.actor(i) && std::fabs(zs - ze) < tol + rj[j] &&
        !HiddenByModel(t, prims, np, j, X * (1.0f - rj[j] / X.norm()))) {
      js.state = JOINT_TRACKED;
      js.conf = 0.5f + 0.5f * quality;
    } else {
      js.state = JOINT_INFERRED;
      js.conf = 0.3f * quality;
    }
  }
}

}  // namespace

extern "C" {

TRACKER_API void tracker_config_default(struct tracker_config *c, int layout) {
  std::memset(c, 0, sizeof(*c));
  c->layout = layout == SKELETON_LAYOUT_V2 ? SKELETON_LAYOUT_V2
                                           : SKELETON_LAYOUT_V1;
  c->work_width = 160;
  c->max_points = 400;
  c->iterations = 7;
  c->max_range_m = 5.5f;
  c->learn_s = 2.0f;
  c->use_colour = 1;
  c->min_region_px = 120;
  c->max_body_range_m = 4.5f;
}

namespace {

int ParseLong(const char *v, long lo, long hi, long *out) {
  char *end;
  errno = 0;
  const long x = std::strtol(v, &end, 10);
  if (errno || end == v || *end || x < lo || x > hi) return -EINVAL;
  *out = x;
  return 0;
}

int ParseFloat(const char *v, double lo, double hi, double *out) {
  char *end;
  errno = 0;
  const double x = std::strtod(v, &end);
  if (errno || end == v || *end || !std::isfinite(x) || x < lo || x > hi)
    return -EINVAL;
  *out = x;
  return 0;
}

}  // namespace

TRACKER_API int tracker_config_set(struct tracker_config *c, const char *key,
                                   const char *value, char *why,
                                   size_t whylen) {
  long l;
  double d;
  if (!std::strcmp(key, "work_width")) {
    if (ParseLong(value, 80, 320, &l) < 0) {
      std::snprintf(why, whylen, "an integer between 80 and 320 (pixels)");
      return -EINVAL;
    }
    c->work_width = static_cast<int>(l);
  } else if (!std::strcmp(key, "max_points")) {
    if (ParseLong(value, 100, kMaxPts, &l) < 0) {
      std::snprintf(why, whylen, "an integer between 100 and %d", kMaxPts);
      return -EINVAL;
    }
    c->max_points = static_cast<int>(l);
  } else if (!std::strcmp(key, "iterations")) {
    if (ParseLong(value, 1, 50, &l) < 0) {
      std::snprintf(why, whylen, "an integer between 1 and 50");
      return -EINVAL;
    }
    c->iterations = static_cast<int>(l);
  } else if (!std::strcmp(key, "max_range")) {
    if (ParseFloat(value, 1.0, 8.0, &d) < 0) {
      std::snprintf(why, whylen, "a distance between 1 and 8 (metres)");
      return -EINVAL;
    }
    c->max_range_m = static_cast<float>(d);
  } else if (!std::strcmp(key, "max_body_range")) {
    if (ParseFloat(value, 1.0, 8.0, &d) < 0) {
      std::snprintf(why, whylen, "a distance between 1 and 8 (metres)");
      return -EINVAL;
    }
    c->max_body_range_m = static_cast<float>(d);
  } else if (!std::strcmp(key, "learn_s")) {
    if (ParseFloat(value, 0.0, 60.0, &d) < 0) {
      std::snprintf(why, whylen, "seconds between 0 and 60");
      return -EINVAL;
    }
    c->learn_s = static_cast<float>(d);
  } else if (!std::strcmp(key, "use_colour")) {
    if (!std::strcmp(value, "yes") || !std::strcmp(value, "1"))
      c->use_colour = 1;
    else if (!std::strcmp(value, "no") || !std::strcmp(value, "0"))
      c->use_colour = 0;
    else {
      std::snprintf(why, whylen, "yes or no");
      return -EINVAL;
    }
  } else if (!std::strcmp(key, "min_region_px")) {
    if (ParseLong(value, 10, 100000, &l) < 0) {
      std::snprintf(why, whylen, "an integer between 10 and 100000");
      return -EINVAL;
    }
    c->min_region_px = static_cast<int>(l);
  } else {
    return -ENOENT;
  }
  return 0;
}

TRACKER_API int tracker_config_check(const struct tracker_config *c, char *why,
                                     size_t whylen) {
  if (!skeleton_layout_get(c->layout)) {
    std::snprintf(why, whylen, "layout %d: expected 20 or 25", c->layout);
    return -EINVAL;
  }
  if (c->work_width < 80 || c->work_width > 320 || c->max_points < 100 ||
      c->max_points > kMaxPts || c->iterations < 1 || c->iterations > 50 ||
      !(c->max_range_m >= 1 && c->max_range_m <= 8)) {
    std::snprintf(why, whylen, "work_width 80..320, max_points 100..%d, "
                  "iterations 1..50, max_range 1..8 m", kMaxPts);
    return -EINVAL;
  }
  return 0;
}

TRACKER_API struct tracker *tracker_create(const struct tracker_config *c,
                                           char *err, size_t errlen) {
  char why[160];
  if (tracker_config_check(c, why, sizeof(why)) < 0) {
    std::snprintf(err, errlen, "tracker: %s", why);
    return nullptr;
  }
  tracker *t = new (std::nothrow) tracker();
  if (!t) {
    std::snprintf(err, errlen, "tracker: out of memory");
    return nullptr;
  }
  t->cfg = *c;
  t->lay = skeleton_layout_get(c->layout);
  t->body.Init(t->lay);
  t->fitter.Init(&t->body);
  t->pts = new (std::nothrow) Vec3[kMaxPts];
  bool ok = t->pts != nullptr;
  try {
    t->ends.Init(4 * c->work_width * c->work_width);
    ok = ok && t->scene.Init(TRACKER_MAX_WIDTH, TRACKER_MAX_HEIGHT,
                             c->work_width, c->max_range_m, c->min_region_px);
  } catch (...) {
    ok = false;
  }
  if (!ok) {
    std::snprintf(err, errlen, "tracker: out of memory");
    tracker_destroy(t);
    return nullptr;
  }
  t->top_ratio = TopRatio(t);
  tk::DefaultShape(t->lay, 1.75f, &t->shape);
  return t;
}

TRACKER_API void tracker_destroy(struct tracker *t) {
  if (!t) return;
  delete[] t->pts;
  delete t;
}

TRACKER_API int tracker_debug_ends(const struct tracker *t, float (*pos)[3],
                                   int *matched, int max) {
  int n = std::min(max, t->next);
  for (int e = 0; e < n; e++) {
    pos[e][0] = t->ext[e].p.x();
    pos[e][1] = t->ext[e].p.y();
    pos[e][2] = t->ext[e].p.z();
    matched[e] = -1;
    for (int k = 0; k < t->ntips; k++)
      if ((t->tips[k].target - t->ext[e].p).norm() < 1e-6f)
        matched[e] = t->tips[k].point;
  }
  return n;
}

TRACKER_API int tracker_debug_energy(struct tracker *t,
                                     const struct skeleton *truth,
                                     float *mine, float *theirs) {
  if (t->state != TRACKER_TRACKING) return -EINVAL;
  FitParams p = t->base;
  p.w_rest = 0;  // the posed truth's wrists and ankles are not ours
  *mine = t->fitter.Energy(t->scene, t->pts, t->npts, t->pose, t->shape, p,
                           nullptr);
  // Pose the model on the truth: every joint a target, no depth points.
  tk::TipTarget tt[SKELETON_MAX_JOINTS];
  const int nj = std::min(t->lay->njoints, tk::kMaxTips * 5);
  for (int j = 0; j < nj; j++) {
    tt[j].point = j;
    tt[j].target = Vec3(truth->joint[j].pos[0], truth->joint[j].pos[1],
                        truth->joint[j].pos[2]);
    tt[j].r = 0;
  }
  FitParams q = t->base;
  q.tips = tt;
  q.ntips = nj;
  q.w_tip = 1e4f;
  q.iterations = 60;
  q.w_temporal = 0;
  q.w_sil = q.w_depth = q.w_far = 0;
  Pose p2;
  p2.t = tt[t->lay->root].target;
  {
    Vec3 x = tt[t->lay->hip_left].target - tt[t->lay->hip_right].target;
    Vec3 y = tt[t->lay->spine].target - tt[t->lay->root].target;
    x.normalize();
    y = (y - y.dot(x) * x).normalized();
    p2.R.col(0) = x;
    p2.R.col(1) = y;
    p2.R.col(2) = x.cross(y);
  }
  t->fitter.Fit(t->scene, t->pts, 0, p2, q, &p2, &t->shape, nullptr);
  *theirs = t->fitter.Energy(t->scene, t->pts, t->npts, p2, t->shape, p,
                             nullptr);
  return 0;
}

TRACKER_API void tracker_reset(struct tracker *t) {
  t->scene.Reset();
  t->state = TRACKER_SEARCHING;
  t->have_prev = false;
  t->lost = 0;
  t->app_n = 0;
  t->app_mismatch = 0;
}

namespace {

// Focal lengths and centre a sensor could have: finite, the focal lengths
// positive and under 10^5 px (a NaN or an infinity would reach the plan
// view's cells as an integer, undefined).
bool IntrinsicsOk(const intrinsics &k) {
  const float v[4] = {k.fx, k.fy, k.cx, k.cy};
  for (float x : v)
    if (!std::isfinite(x) || std::fabs(x) > 1e5f) return false;
  return k.fx > 0.0f && k.fy > 0.0f;
}

// The depth input, everything before the fit: the frame checked, brought
// to the working image, the room and its people found, the actor's region
// chosen (or none: -1) and committed, its points collected. -EINVAL for a
// frame the tracker cannot use. (tracker_debug_input runs it alone.)
int TakeInput(tracker *t, const camera_frame *in) {
  if (!in || !in->depth || in->k.width <= 0 || in->k.height <= 0 ||
      in->k.width > TRACKER_MAX_WIDTH || in->k.height > TRACKER_MAX_HEIGHT ||
      !IntrinsicsOk(in->k) || !t->scene.Prepare(*in))
    return -EINVAL;
  int r = ChooseRegion(t, *in);
  // Beyond the working range the depth is too coarse to fit a body
  // (Kinect v1: 4 cm noise at 5 m): the track ends there.
  if (r >= 0 && t->state != TRACKER_SEARCHING &&
      t->scene.region(r).plan[1] > t->cfg.max_body_range_m + 0.3f)
    r = -1;
  t->scene.Commit(r, nullptr, 0);
  CollectPoints(t);
  return r;
}

}  // namespace

TRACKER_API int tracker_debug_input(struct tracker *t,
                                    const struct camera_frame *in,
                                    int *points, float *max_abs) {
  try {
    const int r = TakeInput(t, in);
    float m = 0;
    for (int i = 0; i < t->npts; i++)
      m = t->pts[i].allFinite()
              ? std::max(m, t->pts[i].cwiseAbs().maxCoeff())
              : INFINITY;
    *points = r == -EINVAL ? 0 : t->npts;
    *max_abs = r == -EINVAL ? 0 : m;
    return r;
  } catch (...) {
    return -ENOMEM;
  }
}

TRACKER_API int tracker_step(struct tracker *t, const struct camera_frame *in,
                             struct skeleton *out,
                             struct tracker_report *rep) {
  const int64_t c0 = ThreadCpuUs();
  int rc = 0;
  try {
    const int r = TakeInput(t, in);
    if (r == -EINVAL) {
      NotTracked(t, out);
      rc = -EINVAL;
    } else {
      if (r < 0 || t->npts < 30) {
        if (t->state != TRACKER_SEARCHING && ++t->lost >= kLostFrames) {
          t->losses += t->state == TRACKER_TRACKING;
          t->state = TRACKER_SEARCHING;
        }
        t->seen_candidate = 0;
        NotTracked(t, out);
      } else if (t->state == TRACKER_SEARCHING) {
        // A person must be there two frames running before we fit one.
        // (one cut by the image's edge a third of a second: walking in, it
        // will be wholly in view by then, and the first fit is better)
        if (++t->seen_candidate >= (t->scene.region(r).border ? 10 : 2)) {
          t->have_colour_cue = false;
          AcquireBegin(t, t->scene.region(r), true);
          AcquireStage(t, t->scene.region(r));
          t->lost = 0;
        }
        NotTracked(t, out);
      } else if (t->state == TRACKER_ACQUIRING) {
        t->lost = 0;
        if (AcquireStage(t, t->scene.region(r))) {
          t->fitter.Energy(t->scene, t->pts, t->npts, t->pose, t->shape,
                           FitParams(), &t->st);
          Report(t, out);
        } else {
          NotTracked(t, out);
        }
      } else {
        t->lost = 0;
        FitParams p = t->base;
        p.iterations = t->cfg.iterations;
        // The shape: learned every frame for learn_s, then refined now and
        // then (every 10th frame, held more firmly).
        const int64_t learn_frames =
            static_cast<int64_t>(t->cfg.learn_s * 30.0f);
        const bool learning = t->frames_learned < learn_frames;
        if (learning || t->frames_tracked % 10 == 0) {
          p.learn_lengths = true;
          if (!learning) p.w_length *= 4.0f;
        }
        const Pose pred = Predict(t);
        Pose cur = pred;
        t->body.Forward(pred, t->shape, &t->kin);
        t->next = t->ends.Find(t->scene, t->kin.p[t->lay->spine], t->ext);
        MatchEnds(t, pred);
        p.tips = t->tips;
        p.ntips = t->ntips;
        t->fitter.Fit(t->scene, t->pts, t->npts, pred, p, &cur, &t->shape,
                      &t->st);
        t->prev = t->pose;
        t->have_prev = true;
        t->pose = cur;
        t->frames_tracked++;
        if (p.learn_lengths)
          LearnGirth(t, *in, learning ? 0.05f : 0.01f);
        if (learning && t->st.inliers > kMinInlierFrac * t->npts)
          t->frames_learned++;
        Stature(t, t->scene.region(r));
        // the colour cue at the head
        t->body.Forward(t->pose, t->shape, &t->kin);
        float cue;
        t->have_colour_cue = ColourCue(t, *in, t->kin.p[tk::kHeadCentre],
                                       t->shape.head_r, &cue);
        if (t->have_colour_cue) t->colour_cue = cue;
        if (AppearanceGate(t, *in)) {
          // the body tracked is someone else's: start over (the search
          // then passes over them)
          t->state = TRACKER_SEARCHING;
          t->losses++;
          t->seen_candidate = 0;
          t->app_mismatch = 0;
          NotTracked(t, out);
        } else {
          {
            FitParams q = t->base;
            q.tips = nullptr;
            q.ntips = 0;
            Challengers(t, t->st.energy > kSuspectEnergy ? 4 : 2, q);
          }
          // Lost the body inside its region (a fit gone astray): start over
          // from the silhouette.
          if (t->st.inliers < kMinInlierFrac * t->npts) {
            if (++t->bad_fit >= 3) {
              AcquireBegin(t, t->scene.region(r), false);
              AcquireStage(t, t->scene.region(r));
              t->bad_fit = 0;
            }
          } else {
            t->bad_fit = 0;
          }
          if (t->state == TRACKER_TRACKING)
            Report(t, out);
          else
            NotTracked(t, out);
        }
      }
    }
  } catch (...) {
    NotTracked(t, out);
    rc = -ENOMEM;
  }
  if (rep) {
    std::memset(rep, 0, sizeof(*rep));
    rep->state = t->state;
    rep->acquisitions = t->acquisitions;
    rep->losses = t->losses;
    rep->residual_m = t->st.residual_m;
    rep->points = t->npts;
    rep->inliers = t->st.inliers;
    rep->colour_cue = t->have_colour_cue ? t->colour_cue : -9;
    rep->silhouette_misses = t->st.sil_violations;
    rep->region_px = t->region_px;
    rep->others = t->others;
    rep->height_m = t->shape.stature;
    rep->facing_deg = t->state == TRACKER_TRACKING
                          ? FacingDeg(t->pose, t->scene.up())
                          : -1.0f;
    rep->floor_known = t->scene.floor_known();
    const Vec3 &u = t->scene.up();
    rep->floor[0] = u.x();
    rep->floor[1] = u.y();
    rep->floor[2] = u.z();
    rep->floor[3] = t->scene.floor_d();
    rep->cost_us = ThreadCpuUs() - c0;
  }
  return rc;
}

}  // extern "C"
