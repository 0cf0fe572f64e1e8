// calib.cpp - dynamic extrinsic calibration from skeletons (see calib.h).
#include "calib.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace mocap {

using Eigen::Matrix3d;
using Eigen::Vector3d;

void PairAccum::Reset() {
  w = 0.0;
  sp.setZero();
  sq.setZero();
  spq.setZero();
  spp = sqq = 0.0;
  frames = 0;
}

void PairAccum::Add(const Vector3d &p, const Vector3d &q, double wt) {
  w += wt;
  sp += wt * p;
  sq += wt * q;
  spq += wt * p * q.transpose();
  spp += wt * p.squaredNorm();
  sqq += wt * q.squaredNorm();
}

void PairAccum::Merge(const PairAccum &o) {
  w += o.w;
  sp += o.sp;
  sq += o.sq;
  spq += o.spq;
  spp += o.spp;
  sqq += o.sqq;
  frames += o.frames;
}

bool SolveRigid(const PairAccum &a, Matrix3d *r, Vector3d *t) {
  if (!(a.w >= 3.0)) return false;
  Vector3d pm = a.sp / a.w, qm = a.sq / a.w;
  // Centred cross-covariance H = sum w (p - pm)(q - qm)^T.
  Matrix3d h = a.spq - a.w * pm * qm.transpose();
  Eigen::JacobiSVD<Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vector3d &sv = svd.singularValues();
  if (!(sv(1) > 1e-9 * (sv(0) + 1e-12))) return false;  // collinear points
  Matrix3d u = svd.matrixU(), v = svd.matrixV();
  // Kabsch: R = V diag(1, 1, det(V U^T)) U^T, so that R is a rotation.
  double d = (v * u.transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  Matrix3d dm = Matrix3d::Identity();
  dm(2, 2) = d;
  *r = v * dm * u.transpose();
  *t = qm - *r * pm;
  return true;
}

double RigidRms(const PairAccum &a, const Matrix3d &r, const Vector3d &t) {
  if (!(a.w > 0.0)) return 0.0;
  Vector3d pm = a.sp / a.w, qm = a.sq / a.w;
  Matrix3d h = a.spq - a.w * pm * qm.transpose();
  double cpp = a.spp - a.w * pm.squaredNorm();
  double cqq = a.sqq - a.w * qm.squaredNorm();
  // sum w |(q - qm) - R (p - pm)|^2 = Cqq + Cpp - 2 tr(R H), plus the
  // offset of the centroids under (R, t).
  double e = cqq + cpp - 2.0 * (r * h).trace() +
             a.w * (qm - r * pm - t).squaredNorm();
  return std::sqrt(e > 0.0 ? e / a.w : 0.0);
}

void Calibrator::Init(const CalibParams &p, int ncameras) {
  p_ = p;
  n_ = ncameras;
  solves_ = 0;
  mirrored_ = 0;
  updates_ = 0;
  hist_n_ = 0;
  ref_r_.setIdentity();
  ref_t_.setZero();
  for (int c = 0; c < MOCAP_MAX_CAMERAS; c++) {
    known_[c] = given_[c] = false;
    state_[c] = kCalUncalibrated;
    frames_[c] = 0;
    drifted_until_[c] = 0;
    parent_[c] = -1;
    r_[c].setIdentity();
    t_[c].setZero();
    given_r_[c].setIdentity();
    given_t_[c].setZero();
    residual_[c] = 0.0f;
    used_[c] = 0;
    for (int k = 0; k < MOCAP_MAX_CAMERAS; k++) {
      acc_[c][k].Reset();
      frame_[c][k].Reset();
      Ring &g = ring_[c][k];
      g.n = g.head = g.since = g.drift_votes = 0;
      g.drift_seen = -2;
      g.has = false;
      g.r.setIdentity();
      g.t.setZero();
    }
  }
  // Without a given pose the reference camera's frame is the rig's (placed
  // in the world by SetReferencePose).
  if (p_.mode != kCalibFixed && p_.reference >= 0 && p_.reference < n_) {
    known_[p_.reference] = true;
    state_[p_.reference] = kCalCalibrated;
  }
}

void Calibrator::SetGiven(int cam, const Matrix3d &r, const Vector3d &t) {
  given_[cam] = known_[cam] = true;
  given_r_[cam] = r_[cam] = r;
  given_t_[cam] = t_[cam] = t;
  residual_[cam] = 0.0f;
  used_[cam] = 0;
  state_[cam] = kCalCalibrated;
}

bool Calibrator::HasGiven() const {
  for (int c = 0; c < n_; c++)
    if (given_[c]) return true;
  return false;
}

void Calibrator::SetReferencePose(const Matrix3d &r, const Vector3d &t) {
  const int ref = p_.reference;
  if (given_[ref] || p_.mode == kCalibFixed) return;
  // Move every solved pose with the reference (they hang from it).
  const Matrix3d dr = r * r_[ref].transpose();
  const Vector3d dt = t - dr * t_[ref];
  for (int c = 0; c < n_; c++) {
    if (!known_[c] || given_[c]) continue;
    r_[c] = dr * r_[c];
    t_[c] = dr * t_[c] + dt;
  }
  ref_r_ = r;
  ref_t_ = t;
}

// A pair's trusted solution, against which a static rig checks each new
// correspondence.
struct Prior {
  Matrix3d r;
  Vector3d t;
  double gate;  // metres: correspondences further off are not used
};

// The correspondences of one frameset between cameras a and b, joint j of a
// with joint map[j] of b.
static int Correspond(const skeleton &sa, const skeleton &sb,
                      const JointTerms *ta, const JointTerms *tb, int njoints,
                      const uint8_t *map, const CalibParams &p,
                      const Prior *prior, Vector3d *pa, Vector3d *pb,
                      double *w) {
  int n = 0;
  for (int j = 0; j < njoints; j++) {
    const int k = map ? map[j] : j;
    if (!(ta[j].s1 > p.min_score) || !(tb[k].s1 > p.min_score)) continue;
    if (sa.joint[j].state != JOINT_TRACKED || sb.joint[k].state != JOINT_TRACKED)
      continue;
    pa[n] = Vector3d(sa.joint[j].pos[0], sa.joint[j].pos[1], sa.joint[j].pos[2]);
    pb[n] = Vector3d(sb.joint[k].pos[0], sb.joint[k].pos[1], sb.joint[k].pos[2]);
    if (prior && (pb[n] - (prior->r * pa[n] + prior->t)).norm() > prior->gate)
      continue;
    // A tracker's own confidence in a joint (0: it did not say).
    const float ca = sa.joint[j].conf, cb = sb.joint[k].conf;
    w[n] = (ca > 0.0f ? ca : 1.0f) * (cb > 0.0f ? cb : 1.0f);
    n++;
  }
  return n;
}

// Least squares with one round of outlier rejection (a joint jumping in one
// view); the RMS of what is kept, or -1.
static double SolveSet(const Vector3d *pa, const Vector3d *pb, const double *w,
                       int n, int min_joints, PairAccum *out) {
  out->Reset();
  for (int i = 0; i < n; i++) out->Add(pa[i], pb[i], w[i]);
  Matrix3d r;
  Vector3d t;
  if (n < min_joints || !SolveRigid(*out, &r, &t)) return -1;
  double e = RigidRms(*out, r, t);
  double lim = 2.5 * e > 0.03 ? 2.5 * e : 0.03;
  PairAccum kept;
  kept.Reset();
  int nk = 0;
  for (int i = 0; i < n; i++)
    if ((pb[i] - (r * pa[i] + t)).norm() <= lim) {
      kept.Add(pa[i], pb[i], w[i]);
      nk++;
    }
  if (nk < min_joints || !SolveRigid(kept, &r, &t)) return -1;
  *out = kept;
  out->frames = 1;
  return RigidRms(kept, r, t);
}

// Solve one frameset's correspondences between cameras a and b. With a
// prior, joints that disagree with it by more than its gate are dropped
// first: a Kinect tracking failure moves a limb 20-50 cm for several frames,
// TRACKED and with a good Eq. 1 score after its first frame, and a
// per-frame fit over some 10 joints cannot tell which ones moved. Returns
// 1 solved, 0 not (too few joints, or over the frame gate), -1 mirrored:
// the skeletons fit clearly better with left and right exchanged (a
// Kinect's skeleton from behind), so this frameset says nothing true.
static int SolveFramePair(const skeleton &sa, const skeleton &sb,
                          const JointTerms *ta, const JointTerms *tb,
                          int njoints, const CalibParams &p,
                          const Prior *prior, PairAccum *out, double *rms) {
  Vector3d pa[SKELETON_MAX_JOINTS], pb[SKELETON_MAX_JOINTS];
  double w[SKELETON_MAX_JOINTS];
  int n = Correspond(sa, sb, ta, tb, njoints, nullptr, p, prior, pa, pb, w);
  if (prior) {
    // The prior drops a failing limb or two; when it drops most of the
    // joints, the cameras' relation itself has changed (a camera knocked):
    // the frameset is solved as it is, to disagree with the consensus
    // (the drift test in Calibrator::Update) rather than go unseen.
    const int all = Correspond(sa, sb, ta, tb, njoints, nullptr, p, nullptr,
                               pa, pb, w);
    if (2 * n < all)
      n = all;
    else
      n = Correspond(sa, sb, ta, tb, njoints, nullptr, p, prior, pa, pb, w);
  }
  double e = SolveSet(pa, pb, w, n, p.min_joints, out);
  // Only a sensor's skeleton can be mirrored (the tracker's is the body's
  // own left and right): check the other hypothesis, without the prior
  // (it is of the true correspondence).
  const skeleton_layout *lay = skeleton_layout_get(njoints);
  if (lay && (sa.convention == SKELETON_SENSOR ||
              sb.convention == SKELETON_SENSOR)) {
    Vector3d ma[SKELETON_MAX_JOINTS], mb[SKELETON_MAX_JOINTS];
    double mw[SKELETON_MAX_JOINTS];
    PairAccum m;
    const int nm = Correspond(sa, sb, ta, tb, njoints, lay->mirror, p,
                              nullptr, ma, mb, mw);
    const double em = SolveSet(ma, mb, mw, nm, p.min_joints, &m);
    if (em >= 0.0 && (e < 0.0 || em < 0.7 * e)) return -1;
  }
  if (e < 0.0) return 0;
  *rms = e;
  return e <= p.frame_gate_m ? 1 : 0;
}

// RANSAC over a pair's recent framesets: each one's solution is a
// hypothesis, the framesets within consensus_gate_m of it its support; the
// best supported (at least half) becomes the pair's consensus. A consensus
// that contradicts the one before (the archive no longer fits it) on most
// framesets means a camera moved: the archive starts again from the
// supporters, and the camera to blame is marked drifted (kept out of the
// fusion until its framesets agree again).
// A drift re-solve turns a pair by at most this at once: a knocked camera
// turns by degrees; more is far likelier a skeleton read front for back for
// a while (reach, a tracker's back view: re-solved 175 deg off and reported
// calibrated). Such a camera is kept out with its pose kept, and re-solved
// only if the disagreement lasts kReaimedFramesets (a camera really re-aimed).
constexpr double kMaxDriftDeg = 45.0;
constexpr int kReaimedFramesets = 300;

void Calibrator::MarkDrifted(int a, int b) {
  // The camera to blame is the one that disagrees with more of its pairs
  // (camera 1 of four flipped: pairs 0-1, 1-2 and 1-3 disagree, so pair
  // 1-2 marks camera 1, not 2); both when that cannot tell.
  auto disagreeing = [&](int c) {
    int k = 0;
    for (int o = 0; o < n_; o++)
      if (o != c &&
          ring_[std::min(c, o)][std::max(c, o)].drift_seen >= updates_ - 1)
        k++;
    return k;
  };
  const int da = disagreeing(a), db = disagreeing(b);
  for (int c : {a, b})
    if (c != p_.reference && !given_[c] &&
        (state_[c] == kCalCalibrated || state_[c] == kCalDrifted) &&
        (c == a ? da >= db : db >= da))
      drifted_until_[c] = static_cast<int>(updates_) + 60;
}

void Calibrator::Consensus(int a, int b) {
  Ring &g = ring_[a][b];
  int best = -1, best_n = 0;
  double best_w = 0.0;
  for (int i = 0; i < g.n; i++) {
    Matrix3d r;
    Vector3d t;
    if (!SolveRigid(g.fs[i], &r, &t)) continue;
    int cnt = 0;
    double w = 0.0;
    for (int j = 0; j < g.n; j++)
      if (RigidRms(g.fs[j], r, t) <= g.rms[j] + p_.consensus_gate_m) {
        cnt++;
        w += g.fs[j].w;
      }
    if (cnt > best_n || (cnt == best_n && w > best_w)) {
      best = i;
      best_n = cnt;
      best_w = w;
    }
  }
  if (best < 0 || best_n < 6 || 2 * best_n < g.n) return;
  Matrix3d r;
  Vector3d t;
  SolveRigid(g.fs[best], &r, &t);
  PairAccum merged;
  merged.Reset();
  for (int j = 0; j < g.n; j++)
    if (RigidRms(g.fs[j], r, t) <= g.rms[j] + p_.consensus_gate_m)
      merged.Merge(g.fs[j]);
  if (!SolveRigid(merged, &r, &t)) return;
  PairAccum &acc = acc_[a][b];
  Matrix3d ra;
  Vector3d ta;
  if (!g.has || acc.frames < p_.min_frames) {
    // A first consensus, or one still too young to link the pair: taken
    // afresh from the recent framesets each time. Kept, a first consensus
    // formed while a tracker was still learning the body's shape held the
    // pair unlinked for good: Update merges only what agrees with it, and
    // the drift test below needs 20 disagreeing framesets in a row, which
    // a consensus every 10 never lets it count (turn, an average body, seed
    // 31: three of four cameras uncalibrated after 30 s).
    g.has = true;
    acc = merged;
  } else if (g.drift_votes >= 20 && g.n == kRing && 10 * best_n >= 7 * g.n &&
             SolveRigid(acc, &ra, &ta) &&
             RigidRms(acc, r, t) > RigidRms(acc, ra, ta) + p_.consensus_gate_m) {
    // the archive fits the new consensus clearly worse than its own
    // solution: the cameras' relation has changed
    const double cosang = ((ra.transpose() * r).trace() - 1.0) / 2.0;
    MarkDrifted(a, b);
    if (cosang >= std::cos(kMaxDriftDeg * M_PI / 180.0) ||
        g.drift_votes >= kReaimedFramesets) {
      acc = merged;
      g.drift_votes = 0;
    }
  }
  if (SolveRigid(acc, &r, &t)) {
    g.r = r;
    g.t = t;
  }
  // (The drift votes are not reset here: this runs every 10 framesets, and
  // a reset every 10 never let 20 disagreeing framesets in a row count, so
  // a bumped camera was never noticed. A merge that agrees resets them.)
}

void Calibrator::Update(const uint8_t *cam_ok, const skeleton *const *skel,
                        const JointTerms (*s1)[SKELETON_MAX_JOINTS],
                        int njoints, const uint8_t *anchor) {
  if (p_.mode == kCalibFixed) return;
  updates_++;
  for (int a = 0; a < n_; a++) {
    for (int b = a + 1; b < n_; b++) {
      PairAccum &f = frame_[a][b];
      f.Reset();
      if (!cam_ok[a] || !cam_ok[b] || (anchor && !anchor[a] && !anchor[b]))
        continue;
      double rms;
      PairAccum &acc = acc_[a][b];
      Ring &g = ring_[a][b];
      Prior prior;
      bool have_prior = false;
      if (p_.mode == kCalibStatic && p_.prior_gate > 0.0f &&
          acc.frames >= p_.min_frames && SolveRigid(acc, &prior.r, &prior.t)) {
        double gate = p_.prior_gate * RigidRms(acc, prior.r, prior.t);
        prior.gate = gate > 0.05 ? gate : 0.05;
        have_prior = true;
      }
      const int rc = SolveFramePair(*skel[a], *skel[b], s1[a], s1[b], njoints,
                                    p_, have_prior ? &prior : nullptr, &f,
                                    &rms);
      if (rc == -1) mirrored_++;
      if (rc != 1) {
        f.Reset();
        continue;
      }
      solves_++;
      if (p_.mode != kCalibStatic) continue;
      // The recent framesets, for the consensus.
      g.fs[g.head] = f;
      g.rms[g.head] = static_cast<float>(rms);
      g.head = (g.head + 1) % kRing;
      if (g.n < kRing) g.n++;
      if (g.has) {
        // Merged only when it agrees with the consensus (a tracking
        // failure, a mirrored skeleton slipping through, or a camera that
        // moved, does not).
        if (RigidRms(f, g.r, g.t) <= rms + p_.consensus_gate_m) {
          acc.Merge(f);
          g.drift_votes = 0;
        } else if (++g.drift_votes >= 20) {
          g.since = 1 << 20;  // look again now
          g.drift_seen = updates_;
        }
      }
      if (++g.since >= 10 && g.n >= 8) {
        Consensus(a, b);
        g.since = 0;
      }
    }
  }
  if (p_.mode == kCalibStatic)
    Chain(acc_, p_.min_frames, true);
  else
    Chain(frame_, 1, false);
  UpdateStates();
}

// Each camera's state from its link to the reference and how its pose has
// settled over the last kStableSpan framesets.
void Calibrator::UpdateStates() {
  const int ref = p_.reference;
  const int slot = hist_n_ % kStableSpan;
  const bool full = hist_n_ >= kStableSpan;
  for (int c = 0; c < n_; c++) {
    // the pose relative to the reference: world placement changes are not
    // a camera moving
    const Matrix3d rr = r_[ref].transpose() * r_[c];
    const Vector3d tr = r_[ref].transpose() * (t_[c] - t_[ref]);
    bool stable = false;
    if (full) {
      const Matrix3d d = hist_r_[c][slot].transpose() * rr;
      const double ang = std::acos(std::max(-1.0, std::min(1.0, (d.trace() - 1.0) / 2.0)));
      stable = (hist_t_[c][slot] - tr).norm() < p_.stable_m &&
               ang * 180.0 / M_PI < p_.stable_deg;
    }
    hist_r_[c][slot] = rr;
    hist_t_[c][slot] = tr;
    if (given_[c] || (c == ref && p_.mode != kCalibFixed)) {
      state_[c] = kCalCalibrated;
      continue;
    }
    if (!known_[c]) {
      state_[c] = kCalUncalibrated;
      continue;
    }
    if (updates_ < drifted_until_[c]) {
      state_[c] = kCalDrifted;
      continue;
    }
    if (state_[c] == kCalCalibrated) continue;  // until a drift
    if (p_.mode == kCalibMoving) {
      state_[c] = kCalCalibrated;
      continue;
    }
    state_[c] = frames_[c] >= p_.calibrated_frames && stable ? kCalCalibrated
                                                             : kCalConverging;
  }
  hist_n_++;
}

// Poses from pair statistics: a maximum-weight spanning tree grown from the
// reference (and, for a static rig, from the stored poses), Prim-style.
void Calibrator::Chain(const PairAccum (*acc)[MOCAP_MAX_CAMERAS],
                       int min_frames, bool keep_given) {
  bool in[MOCAP_MAX_CAMERAS] = {};
  const int ref = p_.reference;
  in[ref] = true;
  if (!given_[ref]) {
    r_[ref] = ref_r_;
    t_[ref] = ref_t_;
  }
  for (int c = 0; c < n_; c++) {
    parent_[c] = -1;
    if (!given_[c] && c != ref) known_[c] = false;
  }
  frames_[ref] = 1 << 20;
  if (keep_given)
    for (int c = 0; c < n_; c++)
      if (given_[c]) {
        in[c] = true;
        frames_[c] = 1 << 20;
      }
  for (;;) {
    int best_a = -1, best_b = -1;
    double best_w = 0.0;
    for (int a = 0; a < n_; a++) {
      for (int b = a + 1; b < n_; b++) {
        if (in[a] == in[b]) continue;
        const PairAccum &pa = acc[a][b];
        if (pa.frames < min_frames || pa.w <= best_w) continue;
        if (keep_given && !ring_[a][b].has) continue;  // no consensus yet
        best_w = pa.w;
        best_a = a;
        best_b = b;
      }
    }
    if (best_a < 0) break;
    const PairAccum &pa = acc[best_a][best_b];
    Matrix3d r;
    Vector3d t;  // q_b = r p_a + t
    if (!SolveRigid(pa, &r, &t)) break;
    int c, from;
    if (in[best_b]) {  // W_a = W_b o T_ab
      c = best_a;
      from = best_b;
      r_[c] = r_[best_b] * r;
      t_[c] = r_[best_b] * t + t_[best_b];
    } else {           // W_b = W_a o T_ab^-1
      c = best_b;
      from = best_a;
      r_[c] = r_[best_a] * r.transpose();
      t_[c] = t_[best_a] - r_[c] * t;
    }
    in[c] = true;
    known_[c] = true;
    parent_[c] = from;
    frames_[c] = std::min(frames_[from], pa.frames);
    residual_[c] = static_cast<float>(RigidRms(pa, r, t));
    used_[c] = static_cast<int>(pa.w + 0.5);
  }
  if (!keep_given) return;
  // A static rig keeps its stored poses, refined when the skeletons show a
  // given pose to be clearly worse (by 1 cm RMS) than the solved one
  // against the strongest trusted pair with another known camera.
  for (int c = 0; c < n_; c++) {
    if (!given_[c] || c == ref) continue;
    int best = -1;
    double best_w = 0.0;
    for (int k = 0; k < n_; k++) {
      if (k == c || !known_[k]) continue;
      const PairAccum &pa = c < k ? acc[c][k] : acc[k][c];
      if (pa.frames >= min_frames && pa.w > best_w) {
        best_w = pa.w;
        best = k;
      }
    }
    if (best < 0) continue;
    const PairAccum &pa = c < best ? acc[c][best] : acc[best][c];
    int a = c < best ? c : best, b = c < best ? best : c;
    Matrix3d r;
    Vector3d t;
    if (!SolveRigid(pa, &r, &t)) continue;
    Matrix3d rg = r_[b].transpose() * r_[a];   // current T_ab
    Vector3d tg = r_[b].transpose() * (t_[a] - t_[b]);
    double eg = RigidRms(pa, rg, tg), es = RigidRms(pa, r, t);
    residual_[c] = static_cast<float>(eg);
    used_[c] = static_cast<int>(pa.w + 0.5);
    if (eg <= es + 0.01) continue;
    if (c == a) {
      r_[c] = r_[b] * r;
      t_[c] = r_[b] * t + t_[b];
    } else {
      r_[c] = r_[a] * r.transpose();
      t_[c] = t_[a] - r_[c] * t;
    }
    residual_[c] = static_cast<float>(es);
  }
}

}  // namespace mocap
