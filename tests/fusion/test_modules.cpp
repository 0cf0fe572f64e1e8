// test_modules.cpp - each fusion module on synthetic data with known
// answers: Eq. 1 terms, Kabsch/Umeyama on known rigid transforms with
// noise, plane-fit normals on known planes, Eq. 2's orientation term and
// the selection, the front decision's sanity checks, cross-view consistency.
#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wcast-qual"
#pragma GCC diagnostic ignored "-Wshadow"
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#pragma GCC diagnostic pop

#include "fusion/calib.h"
#include "fusion/front.h"
#include "fusion/normals.h"
#include "fusion/score.h"
#include "fusion/select.h"
#include "fusion/smooth.h"
#include "tests/harness.h"

using namespace mocap;
using Eigen::Matrix3d;
using Eigen::Vector3d;
using Eigen::Vector3f;

static std::mt19937_64 rng;

static double Gauss(double s) {
  std::normal_distribution<double> d(0.0, s);
  return d(rng);
}

static Matrix3d RandomRotation() {
  Eigen::Quaterniond q(Gauss(1), Gauss(1), Gauss(1), Gauss(1));
  return q.normalized().toRotationMatrix();
}

static double AngleDeg(const Matrix3d &a, const Matrix3d &b) {
  double c = ((a.transpose() * b).trace() - 1.0) / 2.0;
  c = c > 1 ? 1 : c < -1 ? -1 : c;
  return std::acos(c) * 180.0 / M_PI;
}

static void TestScore() {
  CHECK(ScoreR(JOINT_TRACKED) == 1.0f && ScoreR(JOINT_INFERRED) == 0.5f &&
            ScoreR(JOINT_NOT_TRACKED) == 0.0f,
        "R: tracked 1, inferred 0.5, not tracked 0");
  ScoreParams p;  // sigma 1.2, rho 2.0, still 5 mm
  CHECK(ScoreD(0.004f, 0.02f, p) == 1.0f, "D: not moving (4 mm) -> 1");
  CHECK(ScoreD(0.023f, 0.02f, p) == 1.0f, "D: d_t <= sigma d_{t-1} -> 1");
  CHECK(ScoreD(0.030f, 0.02f, p) == 0.5f, "D: sigma < ratio <= rho -> 0.5");
  CHECK(ScoreD(0.050f, 0.02f, p) == 0.0f, "D: ratio > rho -> 0");
  CHECK(ScoreD(0.050f, -1.0f, p) == 1.0f, "D: no history -> 1");
  CHECK(std::fabs(ScoreB(0.4f, 0.5f) - 0.8f) < 1e-6f &&
            std::fabs(ScoreB(0.625f, 0.5f) - 0.8f) < 1e-6f &&
            ScoreB(0.5f, 0.5f) == 1.0f,
        "B: L/Lideal below, Lideal/L above, 1 at the ideal");

  // O against a depth image: a wall at 2.0 m, joints at 2.05 m (just
  // behind the surface, as Kinect joints are) and at 2.5 m (behind the wall).
  const int w = 64, h = 48;
  std::vector<uint16_t> depth(w * h, 2000);
  camera_frame f{};
  f.k = kinect_v1_intrinsics(w, h);
  f.depth = depth.data();
  float visible[3] = {0.0f, 0.0f, 2.05f}, hidden[3] = {0.1f, 0.0f, 2.5f};
  CHECK(ScoreO(f, visible, 0.10f) == 1.0f, "O: joint at the surface is visible");
  CHECK(ScoreO(f, hidden, 0.10f) == 0.0f, "O: joint 0.5 m behind depth is occluded");
  f.depth = nullptr;
  CHECK(ScoreO(f, hidden, 0.10f) == 1.0f, "O: no depth image -> 1 (cannot tell)");

  // Eq. 1 over a skeleton, with a jump of one joint on frame 3.
  const skeleton_layout *lay = skeleton_layout_get(20);
  float ideal[SKELETON_MAX_BONES];
  skeleton_ideal_bone_lengths(lay, 1.75f, ideal);
  camera_frame cf{};
  cf.k = kinect_v1_intrinsics(w, h);
  cf.skel.layout = 20;
  // A straight chain along x with ideal lengths: B = 1 everywhere.
  for (int j = 0; j < 20; j++) {
    cf.skel.joint[j].state = JOINT_TRACKED;
    cf.skel.joint[j].pos[2] = 2.5f;
  }
  // Place joints so every bone has its ideal length: walk the bone table.
  for (int b = 0; b < lay->nbones; b++) {
    const bone &bn = lay->bones[b];
    float *pp = cf.skel.joint[bn.parent].pos, *pc = cf.skel.joint[bn.child].pos;
    pc[0] = pp[0];
    pc[1] = pp[1] - ideal[b];
    pc[2] = pp[2];
  }
  ScoreHistory hist;
  hist.Reset();
  JointTerms t[SKELETON_MAX_JOINTS];
  float base_x = cf.skel.joint[V1_HAND_LEFT].pos[0];
  for (int fr = 0; fr < 4; fr++) {
    for (int j = 0; j < 20; j++) cf.skel.joint[j].pos[0] += 0.02f;  // steady motion
    if (fr == 3) cf.skel.joint[V1_HAND_LEFT].pos[0] += 0.3f;       // a jump
    ScoreFrame(p, lay, cf, fr, ideal, &hist, t);
  }
  (void)base_x;
  CHECK(std::fabs(t[V1_HEAD].s1 - 4.0f) < 1e-4f, "Eq. 1: steady, visible, ideal head scores 4 (got %g)",
        t[V1_HEAD].s1);
  CHECK(t[V1_HAND_LEFT].d == 0.0f && t[V1_HAND_LEFT].b < 1.0f &&
            t[V1_HAND_LEFT].s1 < 3.0f,
        "Eq. 1: a jumping hand loses D (%g) and B (%g)", t[V1_HAND_LEFT].d,
        t[V1_HAND_LEFT].b);
}

// One frameset of the calibrator tests: 20 random points of a body-sized
// cloud, seen by nc cameras (world from camera wr, wt) with 5 mm noise,
// every joint TRACKED with a good Eq. 1 score.
static void ObserveBody(const Matrix3d *wr, const Vector3d *wt, int nc,
                        skeleton *sk,
                        JointTerms (*terms)[SKELETON_MAX_JOINTS]) {
  Vector3d world[20];
  for (int j = 0; j < 20; j++)
    world[j] = Vector3d(Gauss(0.3), 0.2 + 1.6 * j / 20.0, Gauss(0.3));
  for (int c = 0; c < nc; c++) {
    sk[c].layout = 20;
    for (int j = 0; j < 20; j++) {
      Vector3d pc = wr[c].transpose() * (world[j] - wt[c]) +
                    Vector3d(Gauss(0.005), Gauss(0.005), Gauss(0.005));
      for (int k = 0; k < 3; k++) sk[c].joint[j].pos[k] = static_cast<float>(pc(k));
      sk[c].joint[j].state = JOINT_TRACKED;
      terms[c][j] = JointTerms{1, 1, 1, 1, 4};
    }
  }
}

static void TestCalib() {
  // Known rigid transforms with 1 cm noise on 20 joints: recovered within
  // 2 cm and 1 degree, for 50 random cases.
  int ok = 0, ok_rms = 0;
  for (int trial = 0; trial < 50; trial++) {
    Matrix3d r = RandomRotation();
    Vector3d t(Gauss(2), Gauss(2), Gauss(2));
    PairAccum a;
    a.Reset();
    for (int i = 0; i < 20; i++) {
      Vector3d p(Gauss(0.5), Gauss(0.8), 2.5 + Gauss(0.3));
      Vector3d q = r * p + t + Vector3d(Gauss(0.01), Gauss(0.01), Gauss(0.01));
      a.Add(p, q, 1.0);
    }
    Matrix3d rs;
    Vector3d ts;
    // Judge translation where the points are (the centroid), not at the
    // origin 2.5 m away, where any rotation error is magnified.
    Vector3d pm = a.sp / a.w;
    if (SolveRigid(a, &rs, &ts) && ((rs * pm + ts) - (r * pm + t)).norm() < 0.01 &&
        AngleDeg(rs, r) < 1.5)
      ok++;
    double rms = RigidRms(a, rs, ts);
    if (rms > 0.01 && rms < 0.025) ok_rms++;  // ~ sqrt(3) * 1 cm
  }
  CHECK(ok == 50, "Kabsch recovers 50/50 random transforms within 1 cm / 1.5 deg (got %d)", ok);
  CHECK(ok_rms == 50, "RMS residual matches the 1 cm noise (%d/50)", ok_rms);
  CHECK(std::fabs(RigidRms(PairAccum{}, Matrix3d::Identity(), Vector3d::Zero())) == 0.0,
        "RMS of nothing is 0");
  // Collinear points are degenerate.
  PairAccum line;
  line.Reset();
  for (int i = 0; i < 10; i++) line.Add(Vector3d(i, 0, 0), Vector3d(i, 0, 0), 1);
  Matrix3d rs;
  Vector3d ts;
  CHECK(!SolveRigid(line, &rs, &ts), "collinear correspondences are refused");

  // The calibrator: three cameras, the reference with a given pose; camera
  // 2 never shares a frameset with 0 and is chained through 1.
  const int nc = 3;
  Matrix3d wr[nc];
  Vector3d wt[nc];
  for (int c = 0; c < nc; c++) {
    wr[c] = Eigen::AngleAxisd(c * M_PI / 2, Vector3d::UnitY()).toRotationMatrix();
    wt[c] = Eigen::AngleAxisd(c * M_PI / 2, Vector3d::UnitY()) * Vector3d(0, 1, -2.5);
  }
  Calibrator cal;
  CalibParams cp;
  cal.Init(cp, nc);
  cal.SetGiven(0, wr[0], wt[0]);
  skeleton sk[nc];
  const skeleton *skp[nc] = {&sk[0], &sk[1], &sk[2]};
  JointTerms terms[nc][SKELETON_MAX_JOINTS];
  for (int fr = 0; fr < 60; fr++) {
    uint8_t ok_cam[nc];
    ObserveBody(wr, wt, nc, sk, terms);
    // Pairs (0,1) on even frames, (1,2) on odd frames.
    ok_cam[0] = fr % 2 == 0;
    ok_cam[1] = 1;
    ok_cam[2] = fr % 2 == 1;
    // One outlier joint in camera 1 on some frames (a tracking failure).
    if (fr % 5 == 0) sk[1].joint[7].pos[0] += 0.4f;
    cal.Update(ok_cam, skp, terms, 20);
  }
  bool all = true;
  for (int c = 1; c < nc; c++) {
    double dt = (cal.T(c) - wt[c]).norm(), da = AngleDeg(cal.R(c), wr[c]);
    CHECK(cal.Known(c) && dt < 0.01 && da < 0.5,
          "static calibration: camera %d within 1 cm / 0.5 deg (%.4f m, %.3f deg, "
          "residual %.4f m)", c, dt, da, cal.Residual(c));
    all = all && cal.Known(c);
  }
  CHECK(all && cal.JointsUsed(2) > 100, "camera 2 chained through camera 1 (%d joints)",
        cal.JointsUsed(2));
}

// A camera bumped during a take (issue 12): calibrated, then knocked 5 cm
// and 4 degrees; it is reported drifted within 3 s, and calibrated again at
// its new pose within 1 cm / 0.5 deg by the end.
// kBumped: camera 1 knocked 5 cm / 4 deg at frameset 300, for good.
// kYoung: the pair's first 12 framesets off (a tracker still learning the
// body's shape), then right. kFlipped: for 90 framesets from 300 camera 1
// reads the body front for back (as if seen from 175 deg round it: a
// tracker's back view gone wrong), then right again. kReaimed: camera 1
// turned 90 deg round the body at frameset 300, for good (someone moved the
// tripod).
enum CalibTrouble { kBumped, kYoung, kFlipped, kReaimed };

static void TestCalibBumped(CalibTrouble trouble) {
  const bool young = trouble == kYoung;
  // three cameras: camera 1 is the one in trouble, camera 2 a bystander
  // whose pair with camera 1 disagrees as well, yet it is not to blame
  const int nc = 3;
  Matrix3d wr[nc];
  Vector3d wt[nc];
  for (int c = 0; c < nc; c++) {
    wr[c] = Eigen::AngleAxisd(c * M_PI / 2, Vector3d::UnitY()).toRotationMatrix();
    wt[c] = Eigen::AngleAxisd(c * M_PI / 2, Vector3d::UnitY()) * Vector3d(0, 1, -2.5);
  }
  const Matrix3d r_before = wr[1];
  const Vector3d t_before = wt[1];
  Calibrator cal;
  CalibParams cp;
  cal.Init(cp, nc);
  cal.SetGiven(0, wr[0], wt[0]);
  skeleton sk[nc];
  const skeleton *skp[nc] = {&sk[0], &sk[1], &sk[2]};
  JointTerms terms[nc][SKELETON_MAX_JOINTS];
  // young: the pair's first framesets disagree with the rest (a tracker
  // still learning the body's shape), and the camera is not knocked: the
  // first consensus must not hold the pair unlinked.
  const int bump = young ? 12 : 300, frames = 900;
  int calibrated_before = 0, drifted_at = -1, calibrated_again_at = -1;
  int calibrated_wrong = 0;  // framesets said calibrated at a pose > 1 deg off
  int bystander_out = 0;     // framesets camera 2 was not calibrated after
  double dt_before = 9, da_before = 999, worst_da_after = 0;
  for (int fr = 0; fr < frames; fr++) {
    if (fr == 0 && young) {
      wr[1] = Eigen::AngleAxisd(4.0 * M_PI / 180, Vector3d::UnitY()) * wr[1];
      wt[1] += Vector3d(0.04, 0.0, 0.03);
    }
    if ((trouble == kFlipped && (fr == bump || fr == bump + 90)) ||
        (trouble == kReaimed && fr == bump)) {
      const double deg = trouble == kReaimed ? 90.0 : fr == bump ? 175.0 : 0.0;
      const Matrix3d turn =
          Eigen::AngleAxisd(deg * M_PI / 180, Vector3d::UnitY()).toRotationMatrix();
      wr[1] = turn * r_before;
      wt[1] = turn * t_before;
    } else if (fr == bump) {
      if (young) {
        wr[1] = r_before;
        wt[1] = t_before;
      } else {
        wr[1] = Eigen::AngleAxisd(4.0 * M_PI / 180, Vector3d::UnitY()) * wr[1];
        wt[1] += Vector3d(0.04, 0.0, 0.03);
      }
    }
    ObserveBody(wr, wt, nc, sk, terms);
    const uint8_t ok_cam[nc] = {1, 1, 1};
    cal.Update(ok_cam, skp, terms, 20);
    if (fr == bump - 1) {
      calibrated_before = cal.State(1) == kCalCalibrated;
      dt_before = (cal.T(1) - t_before).norm();
      da_before = AngleDeg(cal.R(1), r_before);
    }
    if (fr >= bump && drifted_at < 0 && cal.State(1) == kCalDrifted)
      drifted_at = fr;
    if (fr >= bump && drifted_at >= 0 && cal.State(1) == kCalCalibrated &&
        calibrated_again_at < 0)
      calibrated_again_at = fr;
    if (fr >= bump && cal.State(2) != kCalCalibrated) bystander_out++;
    if (fr >= bump && cal.State(1) == kCalCalibrated &&
        AngleDeg(cal.R(1), wr[1]) > 1.0)
      calibrated_wrong++;
    if (fr >= bump && (trouble != kReaimed || fr < bump + 200))
      worst_da_after = std::max(worst_da_after, AngleDeg(cal.R(1), r_before));
  }
  const double dt = (cal.T(1) - wt[1]).norm(), da = AngleDeg(cal.R(1), wr[1]);
  if (!young)
    CHECK(bystander_out == 0 && (cal.T(2) - wt[2]).norm() < 0.01,
          "camera %d in trouble: camera 2, whose pair with it disagrees too, "
          "is not blamed (not calibrated on %d framesets, %.4f m off at "
          "the end)", 1, bystander_out, (cal.T(2) - wt[2]).norm());
  if (young) {
    CHECK(cal.State(1) == kCalCalibrated && dt < 0.01 && da < 0.5,
          "a pair's first framesets off (a tracker learning the shape): "
          "calibrated at the true pose all the same (state %d, %.4f m, "
          "%.3f deg)", cal.State(1), dt, da);
    return;
  }
  if (trouble == kFlipped) {
    CHECK(calibrated_before && worst_da_after < 1.0 &&
              cal.State(1) == kCalCalibrated && dt < 0.01 && da < 0.5,
          "a camera reading the body front for back for 3 s is not taken "
          "for a camera turned 175 deg: its pose held (worst %.2f deg from "
          "the truth meanwhile; at the end state %d, %.4f m, %.3f deg)",
          worst_da_after, cal.State(1), dt, da);
    // and while it disagrees it is kept out, not fused as calibrated
    CHECK(drifted_at >= bump && drifted_at < bump + 60 &&
              calibrated_again_at > bump + 90 && calibrated_wrong < 60,
          "a camera reading the body front for back: drifted (kept out) "
          "%d framesets into it, calibrated again %d framesets after it "
          "ended, said calibrated while disagreeing on %d framesets",
          drifted_at < 0 ? -1 : drifted_at - bump,
          calibrated_again_at < 0 ? -1 : calibrated_again_at - bump - 90,
          calibrated_wrong);
    return;
  }
  if (trouble == kReaimed) {
    CHECK(drifted_at >= bump && drifted_at < bump + 60 && worst_da_after < 1.0,
          "a camera turned 90 deg: drifted %d framesets after, its old pose "
          "held for the first 200 framesets (worst %.2f deg from it)",
          drifted_at < 0 ? -1 : drifted_at - bump, worst_da_after);
    CHECK(cal.State(1) == kCalCalibrated && dt < 0.01 && da < 0.5 &&
              calibrated_wrong < 60,
          "a camera turned 90 deg for good: calibrated again at its new pose "
          "(state %d, %.4f m, %.3f deg, after %d framesets), never said "
          "calibrated at the old one for long (%d framesets)",
          cal.State(1), dt, da,
          calibrated_again_at < 0 ? -1 : calibrated_again_at - bump,
          calibrated_wrong);
    return;
  }
  CHECK(calibrated_before && dt_before < 0.01 && da_before < 0.5,
        "bumped camera: calibrated before the bump (calibrated %d, %.4f m, %.3f deg)",
        calibrated_before, dt_before, da_before);
  CHECK(drifted_at >= bump && drifted_at < bump + 90,
        "bumped camera: reported drifted within 3 s of the bump (after %d "
        "framesets)", drifted_at < 0 ? -1 : drifted_at - bump);
  CHECK(cal.State(1) == kCalCalibrated && dt < 0.01 && da < 0.5,
        "bumped camera: calibrated again at its new pose (state %d, %.4f m, "
        "%.3f deg)", cal.State(1), dt, da);
}

// A depth image of a plane n . x = d seen by a camera at the origin.
static void RenderPlane(const intrinsics &k, const Vector3f &n, float d,
                        std::vector<uint16_t> *depth) {
  depth->assign(k.width * k.height, 0);
  for (int v = 0; v < k.height; v++)
    for (int u = 0; u < k.width; u++) {
      float ray[3];
      camera_unproject(&k, static_cast<float>(u), static_cast<float>(v), 1.0f, ray);
      Vector3f r(ray[0], ray[1], ray[2]);
      float den = n.dot(r);
      if (std::fabs(den) < 1e-6f) continue;
      float z = d / den;
      if (z > 0.4f && z < 8.0f) (*depth)[v * k.width + u] = static_cast<uint16_t>(z * 1000.0f + 0.5f);
    }
}

static void TestNormals() {
  intrinsics k = kinect_v1_intrinsics(320, 240);
  // A plane through (0, 0, 2.5) tilted 30 degrees about y, facing the camera.
  Vector3f n_true = Eigen::AngleAxisf(static_cast<float>(M_PI / 6), Vector3f::UnitY()) *
                    Vector3f(0, 0, -1);
  Vector3f x(0.0f, 0.0f, 2.5f);
  std::vector<uint16_t> depth;
  RenderPlane(k, n_true, n_true.dot(x), &depth);
  camera_frame f{};
  f.k = k;
  f.depth = depth.data();
  DepthView v;
  v.f = &f;
  v.r.setIdentity();
  v.t.setZero();
  v.rt.setIdentity();
  NormalParams p;
  NormalFit fit;
  bool ok = FitNormal(&v, 1, x, p, &fit);
  float ang = std::acos(std::min(1.0f, fit.n.dot(n_true))) * 180.0f / static_cast<float>(M_PI);
  CHECK(ok && ang < 2.0f, "plane fit: normal within 2 deg of the true one (%.2f deg, %d points)",
        ang, fit.points);
  CHECK(ok && fit.n.dot(-x.normalized()) > 0.0f, "normal oriented toward the viewer");
  // The joint 8 cm behind the surface (inside the body) still finds it.
  Vector3f behind = x + 0.08f * x.normalized();
  ok = FitNormal(&v, 1, behind, p, &fit);
  ang = std::acos(std::min(1.0f, fit.n.dot(n_true))) * 180.0f / static_cast<float>(M_PI);
  CHECK(ok && ang < 3.0f, "joint 8 cm behind the surface: normal within 3 deg (%.2f)", ang);
  // Nothing within the radius: no fit.
  ok = FitNormal(&v, 1, Vector3f(0, 0, 4.0f), p, &fit);
  CHECK(!ok, "no points in the ball: no normal");
  // FitPlane on explicit points of the plane z = 1 (normal toward +z viewer).
  std::vector<float> pts;
  for (int i = 0; i < 50; i++) {
    pts.push_back(static_cast<float>(Gauss(0.1)));
    pts.push_back(static_cast<float>(Gauss(0.1)));
    pts.push_back(1.0f);
  }
  Vector3f np;
  ok = FitPlane(pts.data(), 50, Vector3f(0, 0, 5), &np);
  CHECK(ok && np.z() > 0.999f, "FitPlane: z = 1 plane, normal +z toward the viewer");
}

static void TestSelect() {
  Vector3f n(0, 0, 1);
  CHECK(OrientationTerm(n, Vector3f(0, 0, 1)) == 1.0f,
        "Eq. 2 orientation term: 1 when n points at the camera");
  CHECK(std::fabs(OrientationTerm(n, Vector3f(0, std::sin(1.0472f), std::cos(1.0472f))) - 0.5f) < 1e-3f,
        "Eq. 2 orientation term: 0.5 at 60 deg");
  CHECK(OrientationTerm(n, Vector3f(0, 0, -1)) == 0.0f,
        "Eq. 2 orientation term: 0 facing away");
  JointTerms t{1, 1, 1, 1, 4};
  CHECK(Eq2(t, 0.7f) == 4.7f, "Eq. 2 = R + O + D + B + orientation");

  SelectParams p;
  SelectState st;
  st.Reset();
  Candidate c[2] = {{0, JOINT_TRACKED, 4.5f, Vector3f(0, 0, 0)},
                    {1, JOINT_TRACKED, 4.6f, Vector3f(0.01f, 0, 0)}};
  unified_joint out;
  SelectJoint(p, 3, c, 2, nullptr, 0, -1, &st, &out);
  CHECK(out.camera == 1 && out.score == 4.6f && out.pos[0] == 0.01f,
        "selection takes the best Eq. 2 score, carries camera and score");
  p.hysteresis = 0.2f;
  c[0].score = 4.7f;
  SelectJoint(p, 3, c, 2, nullptr, 0, -1, &st, &out);
  CHECK(out.camera == 1, "hysteresis keeps the previous camera within the margin");
  c[0].score = 5.0f;
  SelectJoint(p, 3, c, 2, nullptr, 0, -1, &st, &out);
  CHECK(out.camera == 0, "hysteresis lets a clearly better camera win");
  SelectJoint(p, 3, c, 0, nullptr, 0, -1, &st, &out);
  CHECK(out.camera == -1 && out.state == JOINT_NOT_TRACKED && out.score == 0.0f,
        "no candidate: not tracked, camera -1");
  p.hysteresis = 0;
  p.blend = 1;
  c[0] = {0, JOINT_TRACKED, 4.5f, Vector3f(0, 0, 0)};
  c[1] = {1, JOINT_TRACKED, 4.5f, Vector3f(0.02f, 0, 0)};
  SelectJoint(p, 4, c, 2, nullptr, 0, -1, &st, &out);
  CHECK(std::fabs(out.pos[0] - 0.01f) < 1e-6f, "blend: equal scores average (%g)", out.pos[0]);

  // Limb coherence: joint 5 (parent 4) takes the parent's camera while it
  // is within the margin of the best, else the best.
  for (int coh = 0; coh < 2; coh++) {
    SelectParams q;
    q.coherence = coh ? 0.5f : 0.0f;
    SelectState s2;
    s2.Reset();
    Candidate par[2] = {{0, JOINT_TRACKED, 4.8f, Vector3f(0, 1, 0)},
                        {1, JOINT_TRACKED, 4.5f, Vector3f(0, 1, 0)}};
    Candidate kid[2] = {{0, JOINT_TRACKED, 4.3f, Vector3f(0, 0.7f, 0)},
                        {1, JOINT_TRACKED, 4.6f, Vector3f(0, 0.7f, 0)}};
    unified_joint po, ko;
    SelectJoint(q, 4, par, 2, nullptr, 0, -1, &s2, &po);
    SelectJoint(q, 5, kid, 2, nullptr, 0, 4, &s2, &ko);
    CHECK(po.camera == 0 && ko.camera == (coh ? 0 : 1),
          "coherence %.1f: the child from camera %d (parent's camera 0, best 1)",
          q.coherence, ko.camera);
    kid[0].score = 3.9f;  // now beyond the margin
    SelectJoint(q, 4, par, 2, nullptr, 0, -1, &s2, &po);
    SelectJoint(q, 5, kid, 2, nullptr, 0, 4, &s2, &ko);
    CHECK(ko.camera == 1, "coherence %.1f: a parent camera 0.7 below the best "
          "loses (camera %d)", q.coherence, ko.camera);
  }

  // The relative filter: the body moves along the bone at 1 m/s (a
  // crouch); the child joint (0.4 m below its parent) comes into view at
  // frame 10, so its own filter starts
  // from rest while its parent's is up to speed. Filtering the absolute
  // position lags the new joint and stretches the bone for frames;
  // filtering its offset from the parent keeps the bone as measured. (For
  // joints with the same history a linear filter gives the same bone
  // either way: the difference is in starts, resets and camera changes.)
  for (int rel = 0; rel < 2; rel++) {
    SelectParams q;
    q.smoothing = 0.6f;
    q.relative = rel;
    SelectState s2;
    s2.Reset();
    float worst = 0.0f;
    for (int fr = 0; fr < 30; fr++) {
      float y = 1.5f - 0.0333f * fr;
      Candidate par[1] = {{0, JOINT_TRACKED, 4.0f, Vector3f(0, y, 0)}};
      Candidate kid[1] = {{0, JOINT_TRACKED, 4.0f, Vector3f(0, y - 0.4f, 0)}};
      unified_joint po, ko;
      SelectJoint(q, 4, par, 1, nullptr, 0, -1, &s2, &po);
      SelectJoint(q, 5, kid, fr < 10 ? 0 : 1, nullptr, 0, 4, &s2, &ko);
      if (fr < 10) continue;
      Vector3f d(ko.pos[0] - po.pos[0], ko.pos[1] - po.pos[1], ko.pos[2] - po.pos[2]);
      worst = std::max(worst, std::fabs(d.norm() - 0.4f));
    }
    if (rel)
      CHECK(worst < 0.001f, "relative filter: a joint coming into view keeps "
            "its bone within 1 mm of the measured 0.4 m (worst %.4f m)", worst);
    else
      CHECK(worst > 0.005f, "absolute filter (the control): the same joint "
            "lags and stretches the bone (worst %.4f m)", worst);
  }
}

// Side and back views (all_views) in the selection: blended, taken when
// the front camera's sample jumps away from the joint's path (a tracking
// failure) while the other view stays on it, and when no front camera has
// the joint.
static void TestOtherViews() {
  SelectParams p;
  p.blend = 1;
  p.blend_margin = 1.0f;
  unified_joint out;
  {
    SelectState st;
    st.Reset();
    Candidate f[1] = {{0, JOINT_TRACKED, 4.5f, Vector3f(0, 1, 0)}};
    Candidate o[2] = {{2, JOINT_TRACKED, 3.0f, Vector3f(0.04f, 1, 0)},
                      {3, JOINT_TRACKED, 3.0f, Vector3f(0.5f, 1, 0)}};
    SelectJoint(p, 3, f, 1, o, 2, -1, &st, &out);
    CHECK(out.camera == 0 && std::fabs(out.pos[0] - 0.02f) < 1e-5f,
          "other views: one within the gate is averaged in at the best's "
          "weight, one 50 cm off is not (x = %.4f, camera %d)", out.pos[0],
          out.camera);
    SelectJoint(p, 3, f, 1, nullptr, 0, -1, &st, &out);
    CHECK(out.pos[0] == 0.0f, "control: without other views the front sample");
  }
  for (int with_other = 0; with_other < 2; with_other++) {
    SelectState st;
    st.Reset();
    float err = 0.0f;
    for (int fr = 0; fr < 20; fr++) {
      const float x = 0.01f * fr;  // the joint's true path, 30 cm/s
      const bool fail = fr >= 10 && fr < 15;
      Candidate f[1] = {{0, JOINT_TRACKED, 4.5f, Vector3f(x + (fail ? 0.3f : 0.0f), 1, 0)}};
      Candidate o[1] = {{2, JOINT_TRACKED, 3.0f, Vector3f(x, 1, 0)}};
      SelectJoint(p, 3, f, 1, o, with_other, -1, &st, &out);
      if (fail) err = std::max(err, std::fabs(out.pos[0] - x));
    }
    if (with_other)
      CHECK(err < 0.001f, "other views: a front sample thrown 30 cm for 5 "
            "framesets loses to the view that stays on the path (worst %.3f m)", err);
    else
      CHECK(err > 0.25f, "control: the front camera alone follows its failure "
            "(worst %.3f m)", err);
  }
  // Below the root the bone decides too: a child thrown 30 cm off its
  // path with its bone stretched loses to the other view; one that moved
  // as far around its parent, the bone kept (a fast kick, not a failure),
  // stays, though the other view sits on the prediction.
  for (int kept_bone = 0; kept_bone < 2; kept_bone++) {
    SelectState st;
    st.Reset();
    unified_joint po, ko;
    Candidate par[1] = {{0, JOINT_TRACKED, 4.5f, Vector3f(0, 1, 0)}};
    Candidate kid[1] = {{0, JOINT_TRACKED, 4.5f, Vector3f(0, 0.6f, 0)}};
    for (int fr = 0; fr < 3; fr++) {  // history: bone 0.4 m, at rest
      SelectJoint(p, 4, par, 1, nullptr, 0, -1, &st, &po);
      SelectJoint(p, 5, kid, 1, nullptr, 0, 4, &st, &ko);
    }
    // Thrown: 30 cm sideways (bone 0.5 m); kicked: 30 cm along the circle
    // of radius 0.4 round the parent.
    kid[0].pos = kept_bone ? Vector3f(0.2646f, 0.7f, 0) : Vector3f(0.3f, 0.6f, 0);
    Candidate o[1] = {{2, JOINT_TRACKED, 3.0f, Vector3f(0, 0.55f, 0)}};
    SelectJoint(p, 4, par, 1, nullptr, 0, -1, &st, &po);
    SelectJoint(p, 5, kid, 1, o, 1, 4, &st, &ko);
    if (kept_bone)
      CHECK(ko.camera == 0, "other views: a child that moved far but kept "
            "its bone stays with its camera (camera %d)", ko.camera);
    else
      CHECK(ko.camera == 2, "other views: a child thrown off with its bone "
            "stretched goes to the other view (camera %d)", ko.camera);
  }
  {
    SelectState st;
    st.Reset();
    Candidate o[2] = {{2, JOINT_INFERRED, 3.5f, Vector3f(1, 1, 0)},
                      {3, JOINT_TRACKED, 3.0f, Vector3f(0, 1, 0)}};
    SelectJoint(p, 3, nullptr, 0, o, 2, -1, &st, &out);
    CHECK(out.camera == 3 && out.state == JOINT_TRACKED,
          "other views: no front sample, the TRACKED other view (camera %d)",
          out.camera);
    // With nothing else, an INFERRED one (a back view whose surface depth
    // is not learned yet) is passed on, INFERRED: the joint is not
    // claimed tracked, and the frameset is not lost.
    SelectJoint(p, 3, nullptr, 0, o, 1, -1, &st, &out);
    CHECK(out.camera == 2 && out.state == JOINT_INFERRED,
          "other views: an INFERRED other view alone is passed on INFERRED "
          "(camera %d, state %d)", out.camera, out.state);
    Candidate none[1] = {{2, JOINT_NOT_TRACKED, 3.5f, Vector3f(1, 1, 0)}};
    SelectJoint(p, 3, nullptr, 0, none, 1, -1, &st, &out);
    CHECK(out.camera == -1 && out.state == JOINT_NOT_TRACKED,
          "other views: a NOT_TRACKED other view is not used");
  }
}

// The fixed-lag smoother: L framesets late, exact on a quadratic path,
// averages jitter, leaves out a short failure and a missing sample.
static void TestSmoother() {
  FixedLagSmoother sm;
  CHECK(sm.Init(9, 20) == -EINVAL && sm.Init(-1, 20) == -EINVAL,
        "smoother: lag outside 0..8 is refused");
  CHECK(sm.Init(4, 20) == 0, "smoother: lag 4");
  auto path = [](long t, int j) {  // a joint's path, a parabola per axis
    const double x = t / 30.0;
    return Vector3f(static_cast<float>(0.3 + 0.8 * x - 0.6 * x * x + 0.01 * j),
                    static_cast<float>(1.0 + 0.2 * x),
                    static_cast<float>(2.0 - 0.5 * x * x));
  };
  unified_skeleton in, out;
  std::memset(&in, 0, sizeof(in));
  in.layout = 20;
  int early = 0, wrong_frame = 0;
  double exact = 0.0;
  for (long t = 0; t < 40; t++) {
    in.frame = t;
    for (int j = 0; j < 20; j++) {
      Vector3f p = path(t, j);
      for (int k = 0; k < 3; k++) in.joint[j].pos[k] = p[k];
      in.joint[j].camera = 0;
      in.joint[j].state = JOINT_TRACKED;
    }
    int r = sm.Push(in, &out);
    if (t < 4) {
      early += r != 0;
      continue;
    }
    wrong_frame += r != 1 || out.frame != t - 4;
    for (int j = 0; j < 20; j++) {
      Vector3f q(out.joint[j].pos[0], out.joint[j].pos[1], out.joint[j].pos[2]);
      exact = std::max(exact, static_cast<double>((q - path(t - 4, j)).norm()));
    }
  }
  CHECK(early == 0 && wrong_frame == 0,
        "smoother: nothing for the first 4 framesets, then frameset t - 4 "
        "(%d early, %d wrong)", early, wrong_frame);
  CHECK(exact < 1e-4, "smoother: a quadratic path comes out as it went in "
        "(worst %.2g m)", exact);
  // At the end of the input the last 4 come out too, in order, on the path.
  {
    long next = 36, flushed = 0;
    double worst = 0.0;
    bool order = true;
    while (sm.Flush(&out)) {
      order &= out.frame == next++;
      flushed++;
      for (int j = 0; j < 20; j++) {
        Vector3f q(out.joint[j].pos[0], out.joint[j].pos[1], out.joint[j].pos[2]);
        worst = std::max(worst, static_cast<double>((q - path(out.frame, j)).norm()));
      }
    }
    CHECK(flushed == 4 && order && worst < 1e-4 && !sm.Flush(&out),
          "smoother: Flush gives framesets 36-39 after the last Push, on the "
          "path (%ld, worst %.2g m), then nothing", flushed, worst);
  }

  // Jitter: 1 cm per axis; a 5-frameset failure of 30 cm on joint 7; joint
  // 9 missing every third frameset.
  sm.Init(4, 20);
  uint64_t lcg = 12345;
  auto gauss = [&lcg]() {
    double s = 0;
    for (int i = 0; i < 12; i++) {
      lcg = lcg * 6364136223846793005ull + 1442695040888963407ull;
      s += static_cast<double>(lcg >> 11) / 9007199254740992.0;
    }
    return static_cast<float>(s - 6.0);
  };
  double raw2 = 0, sm2 = 0, fail_worst = 0;
  long n = 0;
  int missing_kept = 1;
  std::vector<unified_skeleton> sent;
  for (long t = 0; t < 300; t++) {
    in.frame = t;
    for (int j = 0; j < 20; j++) {
      Vector3f p = path(t % 60, j);
      for (int k = 0; k < 3; k++) in.joint[j].pos[k] = p[k] + 0.01f * gauss();
      if (j == 7 && t >= 100 && t < 102) in.joint[j].pos[0] += 0.3f;
      in.joint[j].camera = j == 9 && t % 3 == 0 ? -1 : 0;
    }
    sent.push_back(in);
    if (!sm.Push(in, &out)) continue;
    const long c = t - 4;
    for (int j = 0; j < 20; j++) {
      Vector3f truth = path(c % 60, j);
      Vector3f q(out.joint[j].pos[0], out.joint[j].pos[1], out.joint[j].pos[2]);
      Vector3f r(sent[c].joint[j].pos[0], sent[c].joint[j].pos[1], sent[c].joint[j].pos[2]);
      if (j == 9 && sent[c].joint[j].camera < 0) {
        missing_kept &= out.joint[j].camera == -1 && q == r;
        continue;
      }
      if (j == 7 && c >= 96 && c < 106) {
        fail_worst = std::max(fail_worst, static_cast<double>((q - truth).norm()));
        continue;
      }
      // Skip the path's wrap-around (t % 60) where it is not smooth.
      if (c % 60 < 4 || c % 60 > 55) continue;
      raw2 += (r - truth).squaredNorm();
      sm2 += (q - truth).squaredNorm();
      n++;
    }
  }
  const double raw_rms = std::sqrt(raw2 / n), sm_rms = std::sqrt(sm2 / n);
  CHECK(sm_rms < 0.6 * raw_rms, "smoother: jitter rms %.2f mm -> %.2f mm (below 0.6 x)",
        raw_rms * 1000, sm_rms * 1000);
  CHECK(fail_worst < 0.03, "smoother: a 2-frameset 30 cm failure is left out "
        "(worst %.3f m in its window)", fail_worst);
  CHECK(missing_kept, "smoother: a frameset without the joint keeps it "
        "missing, untouched");
  // The control: one fit, no outlier test; the failure pulls the curve.
  for (int robust = 0; robust < 2; robust++) {
    sm.Init(4, 20, 1.0f, robust ? 0.05f : 0.0f);  // no reset: the outlier test alone
    double worst = 0.0;
    for (long t = 0; t < 60; t++) {
      in.frame = t;
      for (int j = 0; j < 20; j++) {
        Vector3f q = path(t, j);
        for (int k = 0; k < 3; k++) in.joint[j].pos[k] = q[k];
        if (t >= 30 && t < 32) in.joint[j].pos[0] += 0.3f;
        in.joint[j].camera = 0;
      }
      if (!sm.Push(in, &out)) continue;
      for (int j = 0; j < 20; j++) {
        Vector3f q(out.joint[j].pos[0], out.joint[j].pos[1], out.joint[j].pos[2]);
        worst = std::max(worst, static_cast<double>((q - path(t - 4, j)).norm()));
      }
    }
    if (robust)
      CHECK(worst < 0.005, "smoother: the outlier test alone keeps the "
            "curve within 5 mm through the failure (worst %.4f m)", worst);
    else
      CHECK(worst > 0.05, "control: one plain fit is dragged by the failure "
            "(worst %.3f m)", worst);
  }
  sm.Init(0, 20);
  in.frame = 7;
  CHECK(sm.Push(in, &out) == 1 && out.frame == 7 &&
            std::memcmp(&in, &out, sizeof(in)) == 0,
        "smoother: lag 0 passes each skeleton through");
}

static void TestFront() {
  FrontParams p;  // gap 8, keep 70 deg, away 100 deg
  FrontTrack t;
  t.Reset();
  CHECK(FrontDecide(&t, 1, false, 0, -1, 0, p) == 1, "face found: front");
  int kept = 0;
  for (int i = 1; i <= 10; i++) kept += FrontDecide(&t, 0, true, 0.9f, -1, i, p);
  CHECK(kept == 8, "a gap is bridged for gap_max (8) frames then dropped (%d)", kept);
  t.Reset();
  FrontDecide(&t, 1, true, 0.9f, -1, 0, p);
  CHECK(FrontDecide(&t, 0, true, 0.1f, -1, 1, p) == 0,
        "no face and the root normal 84 deg away: not bridged");
  t.Reset();
  FrontDecide(&t, 1, true, 0.9f, -1, 0, p);
  CHECK(FrontDecide(&t, 0, true, 0.9f, 0, 1, p) == 0,
        "look-ahead: a gap with no face coming back is not bridged");
  t.Reset();
  FrontDecide(&t, 1, true, 0.9f, -1, 0, p);
  CHECK(FrontDecide(&t, 0, true, 0.9f, 1, 1, p) == 1,
        "look-ahead: a gap with the face coming back is bridged");
  t.Reset();
  CHECK(FrontDecide(&t, 1, true, -0.8f, -1, 0, p) == 0,
        "a 'face' on a camera the body turned away from is a false positive");

  // Not searched this frame (-2, the cascade budget went elsewhere).
  t.Reset();
  FrontDecide(&t, 1, true, 0.9f, -1, 0, p);
  int kept2 = 0;
  for (int i = 1; i <= 20; i++) kept2 += FrontDecide(&t, -2, true, 0.5f, -1, i, p);
  CHECK(kept2 == 20 && t.gap == 0,
        "not searched, root normal 60 deg: kept, and not counted as a miss "
        "(%d kept, gap %d)", kept2, t.gap);
  CHECK(FrontDecide(&t, -2, true, 0.2f, -1, 21, p) == 0,
        "not searched, root normal 78 deg away: dropped");
  t.Reset();
  CHECK(FrontDecide(&t, -2, true, 0.5f, -1, 22, p) == 0,
        "not searched, not front, root normal 60 deg: not taken");
  CHECK(FrontDecide(&t, -2, true, 0.9f, -1, 23, p) == 1,
        "not searched, root normal 26 deg: taken until the next search");
  CHECK(FrontDecide(&t, 0, true, 0.9f, -1, 24, p) == 0,
        "... and a search that finds no face ends it (no face seen before)");

  // Cross-view consistency: actor faces +z (between cameras at +-45 deg);
  // cameras at 135/225 deg report reflections of that forward.
  Vector3f F(0, 0, 1);
  Vector3f fwd[4];
  uint8_t has[4] = {1, 1, 1, 1}, front[4] = {};
  const float az[4] = {45, -45, 135, -135};
  for (int c = 0; c < 4; c++) {
    float a = az[c] * static_cast<float>(M_PI) / 180.0f;
    Vector3f d(std::sin(a), 0, std::cos(a));
    float cs = F.dot(d);
    fwd[c] = cs >= 0 ? F : (F - 2 * cs * d).normalized();  // mirrored: reflected
  }
  Vector3f agreed;
  CrossViewFront(fwd, has, 4, nullptr, nullptr, front, &agreed);
  CHECK(front[0] && front[1] && !front[2] && !front[3] && agreed.dot(F) > 0.99f,
        "cross-view: the two faced cameras agree, the mirrored ones are back");
}

// The real detector on a real photograph (opencv-doc's messi5.jpg, whose
// face box is about 45 px wide at (223, 87)), placed in a 640x480 frame:
// found with the head joint on it at the depth where 13 cm is 45 px; not
// found with the ROI on the background; rejected when the head's depth says
// the face should be three times larger (the size sanity check).
static void TestFaceDetector() {
  cv::Mat img = cv::imread("/usr/share/doc/opencv-doc/examples/data/messi5.jpg");
  mocap::FaceDetector det;
  mocap::FaceParams fp;
  char err[256];
  if (img.empty() || !det.Load("/usr/share/opencv4/haarcascades", fp, err, sizeof(err))) {
    printf("# face detector test skipped: opencv-doc / opencv-data missing\n");
    return;
  }
  cv::Mat rgb(480, 640, CV_8UC3, cv::Scalar(90, 90, 90));
  cv::cvtColor(img, img, cv::COLOR_BGR2RGB);
  img.copyTo(rgb(cv::Rect(0, 0, img.cols, img.rows)));
  camera_frame f;
  std::memset(&f, 0, sizeof(f));
  f.k = kinect_v1_intrinsics(640, 480);
  f.colour = rgb.data;
  auto head_at = [&](float u, float v, float z, float out[3]) {
    camera_unproject(&f.k, u, v, z, out);
  };
  float head[3];
  const float z = fp.face_m * f.k.fx / 45.0f;
  head_at(223 + 22, 87 + 24, z, head);
  mocap::FaceHit hit;
  int kind = det.DetectRoi(f, head, &hit);
  CHECK(kind == FACE_FRONTAL && std::fabs(hit.x + hit.w / 2 - 245) < 15 &&
            std::fabs(hit.y + hit.h / 2 - 111) < 15,
        "ROI face test finds the photograph's face (kind %d at %.0f,%.0f %.0fx%.0f, "
        "%d cascade runs)", kind, hit.x, hit.y, hit.w, hit.h, hit.cascades);
  CHECK(hit.cascades == 1, "frontal found: the profile cascades are not run (%d)",
        hit.cascades);
  head_at(500, 400, z, head);
  kind = det.DetectRoi(f, head, &hit);
  CHECK(kind == FACE_NONE && hit.cascades == 3,
        "ROI on the background: no face after frontal and both profiles (%d, %d runs)",
        kind, hit.cascades);
  head_at(223 + 22, 87 + 24, z / 3.0f, head);
  kind = det.DetectRoi(f, head, &hit);
  CHECK(kind == FACE_NONE, "a face a third of the size the head's depth implies is "
        "not accepted (%d)", kind);
}

int main() {
  rng.seed(test_seed());
  TestScore();
  TestCalib();
  TestCalibBumped(kBumped);
  TestCalibBumped(kYoung);
  TestCalibBumped(kFlipped);
  TestCalibBumped(kReaimed);
  TestNormals();
  TestSelect();
  TestOtherViews();
  TestSmoother();
  TestFront();
  TestFaceDetector();
  return test_done();
}
