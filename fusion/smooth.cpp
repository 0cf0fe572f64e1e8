// smooth.cpp - the fixed-lag smoother (see smooth.h).
#include "smooth.h"

#include <algorithm>
#include <cerrno>

#include <Eigen/Core>
#include <Eigen/LU>

namespace mocap {

int FixedLagSmoother::Init(int lag, int njoints, float reset_m, float outlier_m) {
  if (lag < 0 || lag > kMaxLag || njoints < 0 || njoints > SKELETON_MAX_JOINTS)
    return -EINVAL;
  lag_ = lag;
  njoints_ = njoints;
  reset_m_ = reset_m;
  outlier_m_ = outlier_m;
  n_ = next_ = 0;
  return 0;
}

int FixedLagSmoother::Push(const unified_skeleton &in, unified_skeleton *out) {
  if (lag_ == 0) {
    *out = in;
    return 1;
  }
  const int size = 2 * lag_ + 1;
  ring_[n_ % size] = in;
  n_++;
  if (n_ <= lag_) return 0;
  // The centre is lag_ back from the newest.
  next_ = n_ - lag_;
  return Emit(n_ - 1 - lag_, n_ - 1, out);
}

int FixedLagSmoother::Flush(unified_skeleton *out) {
  if (lag_ == 0 || next_ >= n_) return 0;
  const long centre = next_++;
  return Emit(centre, n_ - 1, out);
}

// The window reaches lag_ on either side of the centre, the past clipped
// at the first skeleton, the future at the newest.
int FixedLagSmoother::Emit(long centre, long newest, unified_skeleton *out) {
  const int size = 2 * lag_ + 1;
  const long first = centre - lag_ < 0 ? 0 : centre - lag_;
  const unified_skeleton &c = ring_[centre % size];
  *out = c;
  for (int j = 0; j < njoints_; j++) {
    if (c.joint[j].camera < 0) continue;
    // The window's samples of the joint (at most 2 kMaxLag + 1).
    Eigen::Vector3d p[2 * kMaxLag + 1];
    double x[2 * kMaxLag + 1];
    int m = 0;
    for (long k = first; k <= newest; k++) {
      const unified_joint &q = ring_[k % size].joint[j];
      if (q.camera < 0) continue;
      p[m] = Eigen::Vector3d(q.pos[0], q.pos[1], q.pos[2]);
      x[m++] = static_cast<double>(k - centre);
    }
    // Anchor: the window's median per axis, so that a few wild samples
    // (the centre's own included) are the ones left out, not the rest.
    Eigen::Vector3d med;
    for (int d = 0; d < 3; d++) {
      double v[2 * kMaxLag + 1];
      for (int i = 0; i < m; i++) v[i] = p[i][d];
      std::nth_element(v, v + m / 2, v + m);
      med[d] = v[m / 2];
    }
    // Least squares for the quadratic a + b x + c x^2, x the offset in
    // framesets from the centre (normal equations, fixed-size: no
    // allocation) over the samples within reset_m of the anchor; then,
    // while the worst sample lies further than outlier_m from the curve,
    // without it (one at a time, worst first: a sample thrown far drags
    // the first curve toward it, so good ones near it look bad too).
    bool keep[2 * kMaxLag + 1];
    int used = 0;
    for (int i = 0; i < m; i++) {
      keep[i] = (p[i] - med).norm() <= reset_m_;
      used += keep[i];
    }
    Eigen::Matrix3d coef = Eigen::Matrix3d::Zero();
    bool have = false;
    while (used >= 4) {
      Eigen::Matrix3d mm = Eigen::Matrix3d::Zero();
      Eigen::Matrix3d rhs = Eigen::Matrix3d::Zero();  // a column per axis
      for (int i = 0; i < m; i++) {
        if (!keep[i]) continue;
        const Eigen::Vector3d pw(1.0, x[i], x[i] * x[i]);
        mm += pw * pw.transpose();
        rhs += pw * p[i].transpose();
      }
      Eigen::FullPivLU<Eigen::Matrix3d> lu(mm);
      if (!lu.isInvertible()) break;
      coef = lu.solve(rhs);
      have = true;
      int worst = -1;
      double wd = outlier_m_;
      for (int i = 0; outlier_m_ > 0.0f && i < m; i++) {
        if (!keep[i]) continue;
        const Eigen::Vector3d pw(1.0, x[i], x[i] * x[i]);
        const double d = (p[i] - coef.transpose() * pw).norm();
        if (d > wd) {
          wd = d;
          worst = i;
        }
      }
      if (worst < 0) break;
      keep[worst] = false;
      used--;
      have = false;  // refit without it (or keep the centre if too few)
    }
    if (!have) continue;
    for (int d = 0; d < 3; d++) out->joint[j].pos[d] = static_cast<float>(coef(0, d));
  }
  return 1;
}

}  // namespace mocap
