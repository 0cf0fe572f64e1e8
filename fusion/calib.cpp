// calib.cpp - dynamic extrinsic calibration from skeletons (see calib.h).
#include "calib.h"

#include <Eigen/LU>
#include <Eigen/SVD>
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
  for (int c = 0; c < MOCAP_MAX_CAMERAS; c++) {
    known_[c] = given_[c] = false;
    r_[c].setIdentity();
    t_[c].setZero();
    given_r_[c].setIdentity();
    given_t_[c].setZero();
    residual_[c] = 0.0f;
    used_[c] = 0;
    for (int k = 0; k < MOCAP_MAX_CAMERAS; k++) {
      acc_[c][k].Reset();
      frame_[c][k].Reset();
    }
  }
  // Without a given pose the reference camera's frame is the world frame.
  if (p_.mode != kCalibFixed && p_.reference >= 0 && p_.reference < n_)
    known_[p_.reference] = true;
}

void Calibrator::SetGiven(int cam, const Matrix3d &r, const Vector3d &t) {
  given_[cam] = known_[cam] = true;
  given_r_[cam] = r_[cam] = r;
  given_t_[cam] = t_[cam] = t;
  residual_[cam] = 0.0f;
  used_[cam] = 0;
}

// A pair's trusted solution, against which a static rig checks each new
// correspondence.
struct Prior {
  Matrix3d r;
  Vector3d t;
  double gate;  // metres: correspondences further off are not used
};

// Solve one frameset's correspondences between cameras a and b, with one
// round of outlier rejection (a joint jumping in one view). With a prior,
// joints that disagree with it by more than its gate are dropped first: a
// Kinect tracking failure moves a limb 20-50 cm for several frames, TRACKED
// and with a good Eq. 1 score after its first frame, and a per-frame fit
// over some 10 joints cannot tell which ones moved.
static bool SolveFramePair(const skeleton &sa, const skeleton &sb,
                           const JointTerms *ta, const JointTerms *tb,
                           int njoints, const CalibParams &p,
                           const Prior *prior, PairAccum *out, double *rms) {
  Vector3d pa[SKELETON_MAX_JOINTS], pb[SKELETON_MAX_JOINTS];
  int n = 0;
  for (int j = 0; j < njoints; j++) {
    if (!(ta[j].s1 > p.min_score) || !(tb[j].s1 > p.min_score)) continue;
    if (sa.joint[j].state != JOINT_TRACKED || sb.joint[j].state != JOINT_TRACKED)
      continue;
    pa[n] = Vector3d(sa.joint[j].pos[0], sa.joint[j].pos[1], sa.joint[j].pos[2]);
    pb[n] = Vector3d(sb.joint[j].pos[0], sb.joint[j].pos[1], sb.joint[j].pos[2]);
    if (prior && (pb[n] - (prior->r * pa[n] + prior->t)).norm() > prior->gate)
      continue;
    n++;
  }
  if (n < p.min_joints) return false;
  out->Reset();
  for (int i = 0; i < n; i++) out->Add(pa[i], pb[i], 1.0);
  Matrix3d r;
  Vector3d t;
  if (!SolveRigid(*out, &r, &t)) return false;
  double e = RigidRms(*out, r, t);
  double lim = 2.5 * e > 0.03 ? 2.5 * e : 0.03;
  PairAccum kept;
  kept.Reset();
  for (int i = 0; i < n; i++)
    if ((pb[i] - (r * pa[i] + t)).norm() <= lim) kept.Add(pa[i], pb[i], 1.0);
  if (kept.w < p.min_joints || !SolveRigid(kept, &r, &t)) return false;
  *rms = RigidRms(kept, r, t);
  *out = kept;
  out->frames = 1;
  return *rms <= p.frame_gate_m;
}

void Calibrator::Update(const uint8_t *cam_ok, const skeleton *const *skel,
                        const JointTerms (*s1)[SKELETON_MAX_JOINTS],
                        int njoints) {
  if (p_.mode == kCalibFixed) return;
  for (int a = 0; a < n_; a++) {
    for (int b = a + 1; b < n_; b++) {
      PairAccum &f = frame_[a][b];
      f.Reset();
      if (!cam_ok[a] || !cam_ok[b]) continue;
      double rms;
      PairAccum &acc = acc_[a][b];
      Prior prior;
      bool have_prior = false;
      if (p_.mode == kCalibStatic && p_.prior_gate > 0.0f &&
          acc.frames >= p_.min_frames && SolveRigid(acc, &prior.r, &prior.t)) {
        double g = p_.prior_gate * RigidRms(acc, prior.r, prior.t);
        prior.gate = g > 0.05 ? g : 0.05;
        have_prior = true;
      }
      if (!SolveFramePair(*skel[a], *skel[b], s1[a], s1[b], njoints, p_,
                          have_prior ? &prior : nullptr, &f, &rms)) {
        f.Reset();
        continue;
      }
      solves_++;
      if (p_.mode != kCalibStatic) continue;
      // Once a pair is trusted, a frameset that disagrees with it (a
      // mirrored skeleton slipping through the face test) is not merged.
      if (acc.frames >= p_.min_frames) {
        Matrix3d r;
        Vector3d t;
        if (SolveRigid(acc, &r, &t) && RigidRms(f, r, t) > p_.frame_gate_m)
          continue;
      }
      acc.Merge(f);
    }
  }
  if (p_.mode == kCalibStatic)
    Chain(acc_, p_.min_frames, true);
  else
    Chain(frame_, 1, false);
}

// Poses from pair statistics: a maximum-weight spanning tree grown from the
// reference (and, for a static rig, from the stored poses), Prim-style.
void Calibrator::Chain(const PairAccum (*acc)[MOCAP_MAX_CAMERAS],
                       int min_frames, bool keep_given) {
  bool in[MOCAP_MAX_CAMERAS] = {};
  const int ref = p_.reference;
  in[ref] = true;
  if (keep_given)
    for (int c = 0; c < n_; c++)
      if (given_[c]) in[c] = true;
  for (;;) {
    int best_a = -1, best_b = -1;
    double best_w = 0.0;
    for (int a = 0; a < n_; a++) {
      for (int b = a + 1; b < n_; b++) {
        if (in[a] == in[b]) continue;
        const PairAccum &pa = acc[a][b];
        if (pa.frames < min_frames || pa.w <= best_w) continue;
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
    int c;
    if (in[best_b]) {  // W_a = W_b o T_ab
      c = best_a;
      r_[c] = r_[best_b] * r;
      t_[c] = r_[best_b] * t + t_[best_b];
    } else {           // W_b = W_a o T_ab^-1
      c = best_b;
      r_[c] = r_[best_a] * r.transpose();
      t_[c] = t_[best_a] - r_[c] * t;
    }
    in[c] = true;
    known_[c] = true;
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
