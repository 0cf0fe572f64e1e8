// world.cpp - see world.h.
#include "world.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>

namespace mocap {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

uint32_t Lcg(uint32_t *s) {
  *s = *s * 1664525u + 1013904223u;
  return *s >> 8;
}

// Least squares plane through the points within tol of (n, d).
bool Refine(const Vector3d *p, int np, double tol, Vector3d *n, double *d,
            int *support) {
  Vector3d m = Vector3d::Zero();
  int cnt = 0;
  for (int i = 0; i < np; i++)
    if (std::fabs(n->dot(p[i]) + *d) < tol) m += p[i], cnt++;
  if (cnt < 3) return false;
  m /= cnt;
  Matrix3d c = Matrix3d::Zero();
  for (int i = 0; i < np; i++)
    if (std::fabs(n->dot(p[i]) + *d) < tol) c += (p[i] - m) * (p[i] - m).transpose();
  Eigen::SelfAdjointEigenSolver<Matrix3d> es(c);
  Vector3d nn = es.eigenvectors().col(0);
  if (nn.dot(*n) < 0) nn = -nn;
  *n = nn;
  *d = -nn.dot(m);
  *support = cnt;
  return true;
}

}  // namespace

void WorldFrame::Reset() {
  depth_ok_ = false;
  depth_support_ = 0;
  nfeet_ = feet_head_ = 0;
  root_sum_.setZero();
  nroot_ = 0;
}

void WorldFrame::AddDepth(const camera_frame &f, const Matrix3d &rig_r,
                          const Vector3d &rig_t) {
  if (!f.depth) return;
  constexpr int kMax = 900;
  Vector3d p[kMax];
  int np = 0;
  const int W = f.k.width, H = f.k.height;
  // a grid over the lower two thirds with at most kMax points in it
  const int step = std::max(
      4, static_cast<int>(std::ceil(std::sqrt(W * (H - H / 3) / double(kMax)))) + 1);
  for (int v = H / 3; v < H && np < kMax; v += step)
    for (int u = 0; u < W && np < kMax; u += step) {
      const uint16_t mm = f.depth[static_cast<size_t>(v) * W + u];
      if (!mm || mm > 8000) continue;
      float q[3];
      camera_unproject(&f.k, static_cast<float>(u), static_cast<float>(v),
                       mm * 0.001f, q);
      const Vector3d x(q[0], q[1], q[2]);
      bool person = false;
      for (int j = 0; j < f.skel.layout && !person; j++) {
        const joint_sample &s = f.skel.joint[j];
        if (s.state == JOINT_NOT_TRACKED) continue;
        person = (x - Vector3d(s.pos[0], s.pos[1], s.pos[2])).norm() < 0.5;
      }
      if (!person) p[np++] = x;
    }
  if (np < 60) return;
  // RANSAC: a plane below the camera whose normal is within 45 degrees of
  // the camera's up (a Kinect stands roughly upright; +y is up).
  int best = 0;
  Vector3d bn(0, 1, 0);
  double bd = 0;
  for (int it = 0; it < 100; it++) {
    const Vector3d &a = p[Lcg(&rng_) % np], &b = p[Lcg(&rng_) % np],
                   &c = p[Lcg(&rng_) % np];
    Vector3d n = (b - a).cross(c - a);
    if (n.norm() < 1e-9) continue;
    n.normalize();
    if (n.y() < 0) n = -n;
    if (n.y() < 0.707) continue;
    const double d = -n.dot(a);
    if (d < 0.2) continue;
    int in = 0;
    for (int i = 0; i < np; i++)
      in += std::fabs(n.dot(p[i]) + d) < 0.02 + 0.002 * p[i].z() * p[i].z();
    if (in > best) {
      best = in;
      bn = n;
      bd = d;
    }
  }
  if (best < np / 6) return;
  int support = 0;
  if (!Refine(p, np, 0.03, &bn, &bd, &support)) return;
  // Into the rig frame.
  const Vector3d nr = rig_r * bn;
  const double dr = bd - nr.dot(rig_t);
  if (!depth_ok_) {
    depth_ok_ = true;
    depth_n_ = nr;
    depth_d_ = dr;
    depth_support_ = support;
    return;
  }
  // The same floor seen again: a weighted mean; a better-supported other
  // plane (a table, a first fit through the person) replaces it.
  const double ang = std::acos(std::min(1.0, std::max(-1.0, nr.dot(depth_n_))));
  if (ang < 0.05 && std::fabs(dr - depth_d_) < 0.05) {
    const double w = support / static_cast<double>(support + depth_support_);
    depth_n_ = ((1 - w) * depth_n_ + w * nr).normalized();
    depth_d_ = (1 - w) * depth_d_ + w * dr;
    depth_support_ = std::min(depth_support_ + support, 20000);
  } else if (support > 2 * depth_support_) {
    depth_n_ = nr;
    depth_d_ = dr;
    depth_support_ = support;
  }
}

void WorldFrame::AddBody(const Vector3d &foot, const Vector3d &root) {
  feet_[feet_head_] = foot;
  feet_head_ = (feet_head_ + 1) % kFeet;
  if (nfeet_ < kFeet) nfeet_++;
  root_sum_ += root;
  nroot_++;
}

bool WorldFrame::Estimate(const Matrix3d *rig_r, const Vector3d *rig_t,
                          const uint8_t *known, int ncameras, Matrix3d *r,
                          Vector3d *t, int *how) const {
  *how = 0;
  Vector3d n;
  double d;
  if (depth_ok_) {
    n = depth_n_;
    d = depth_d_;
    *how |= kFromDepth;
  } else {
    if (nfeet_ < 60) return false;
    // The feet must have covered some floor, or the plane is not fixed.
    Vector3d lo = feet_[0], hi = feet_[0];
    for (int i = 1; i < nfeet_; i++) {
      lo = lo.cwiseMin(feet_[i]);
      hi = hi.cwiseMax(feet_[i]);
    }
    Vector3d ext = hi - lo;
    std::sort(ext.data(), ext.data() + 3);
    if (ext(1) < 0.4) return false;  // the second-largest extent
    uint32_t rng = 12345;
    int best = 0;
    Vector3d bn(0, 1, 0);
    double bd = 0;
    for (int it = 0; it < 80; it++) {
      const Vector3d &a = feet_[Lcg(&rng) % nfeet_], &b = feet_[Lcg(&rng) % nfeet_],
                     &c = feet_[Lcg(&rng) % nfeet_];
      Vector3d m = (b - a).cross(c - a);
      if (m.norm() < 1e-6) continue;
      m.normalize();
      if (m.y() < 0) m = -m;
      if (m.y() < 0.707) continue;  // the reference camera stands upright
      const double dd = -m.dot(a);
      int in = 0;
      for (int i = 0; i < nfeet_; i++) in += std::fabs(m.dot(feet_[i]) + dd) < 0.03;
      if (in > best) {
        best = in;
        bn = m;
        bd = dd;
      }
    }
    int support = 0;
    if (best < nfeet_ / 2 || !Refine(feet_, nfeet_, 0.03, &bn, &bd, &support))
      return false;
    n = bn;
    // The lowest joint of a foot stands a little above the floor.
    d = bd + 0.03;
    *how |= kFromFeet;
  }
  // The capture centre: nearest every posed camera's optical axis.
  Matrix3d a = Matrix3d::Zero();
  Vector3d b = Vector3d::Zero();
  int ncam = 0;
  for (int c = 0; c < ncameras; c++) {
    if (!known[c]) continue;
    const Vector3d ax = rig_r[c].col(2);
    const Matrix3d m = Matrix3d::Identity() - ax * ax.transpose();
    a += m;
    b += m * rig_t[c];
    ncam++;
  }
  Vector3d centre;
  Eigen::SelfAdjointEigenSolver<Matrix3d> es(a);
  if (ncam >= 2 && es.eigenvalues()(0) > 0.05 * ncam) {
    centre = a.ldlt().solve(b);
    *how |= kCentreAxes;
  } else if (nroot_ > 0) {
    centre = root_sum_ / nroot_;
    *how |= kCentreTrack;
  } else {
    return false;
  }
  const Vector3d o = centre - (n.dot(centre) + d) * n;  // on the floor
  Vector3d z = -o;  // toward the reference camera (the rig frame's origin)
  z -= z.dot(n) * n;
  if (z.norm() < 1e-6) z = Vector3d(0, 0, -1) - n.z() * n;
  z.normalize();
  const Vector3d x = n.cross(z);
  Matrix3d rw;
  rw.row(0) = x;
  rw.row(1) = n;
  rw.row(2) = z;
  *r = rw;
  *t = -rw * o;
  return true;
}

}  // namespace mocap
