// normals.cpp - per-joint normals by plane fitting (see normals.h).
#include "normals.h"

#include <Eigen/Eigenvalues>
#include <cmath>

namespace mocap {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using Eigen::Vector3f;

// Accumulates points relative to an origin near them (the joint), so the
// covariance is well conditioned in float and double alike.
struct CovAccum {
  int n = 0;
  Vector3d s = Vector3d::Zero();
  Matrix3d ss = Matrix3d::Zero();
  void Add(const Vector3d &d) {
    n++;
    s += d;
    ss += d * d.transpose();
  }
  // Smallest-eigenvalue eigenvector of the covariance, and planarity.
  bool Solve(Vector3d *normal, Vector3d *mean, double *planarity) const {
    if (n < 3) return false;
    *mean = s / n;
    Matrix3d c = ss / n - *mean * mean->transpose();
    Eigen::SelfAdjointEigenSolver<Matrix3d> es(c);
    if (es.info() != Eigen::Success) return false;
    const Vector3d &ev = es.eigenvalues();  // ascending
    *normal = es.eigenvectors().col(0);
    *planarity = ev(1) > 0.0 ? 1.0 - ev(0) / ev(1) : 0.0;
    return true;
  }
};

bool FitNormal(const DepthView *views, int nviews, const Vector3f &x,
               const NormalParams &p, NormalFit *fit) {
  CovAccum acc;
  Vector3d toward = Vector3d::Zero();
  const float r2 = p.radius_m * p.radius_m;
  const int g = p.grid < 2 ? 2 : p.grid;
  for (int v = 0; v < nviews; v++) {
    const DepthView &dv = views[v];
    const camera_frame &f = *dv.f;
    if (!f.depth) continue;
    Vector3f xc = dv.rt * (x - dv.t);
    if (!(xc.z() > 0.3f)) continue;
    // Window half-size in pixels for the ball at the joint's depth.
    float half_u = f.k.fx * p.radius_m / xc.z();
    float half_v = f.k.fy * p.radius_m / xc.z();
    float uc = f.k.cx - f.k.fx * xc.x() / xc.z();
    float vc = f.k.cy - f.k.fy * xc.y() / xc.z();
    int before = acc.n;
    for (int iy = 0; iy < g; iy++) {
      float vv = vc - half_v + 2.0f * half_v * iy / (g - 1);
      int pv = static_cast<int>(vv + 0.5f);
      if (pv < 0 || pv >= f.k.height) continue;
      const uint16_t *row = f.depth + static_cast<size_t>(pv) * f.k.width;
      for (int ix = 0; ix < g; ix++) {
        float uu = uc - half_u + 2.0f * half_u * ix / (g - 1);
        int pu = static_cast<int>(uu + 0.5f);
        if (pu < 0 || pu >= f.k.width) continue;
        uint16_t d = row[pu];
        if (!d) continue;
        float z = d * 0.001f;
        float pc[3];
        camera_unproject(&f.k, static_cast<float>(pu), static_cast<float>(pv),
                         z, pc);
        Vector3f pw = dv.r * Vector3f(pc[0], pc[1], pc[2]) + dv.t;
        Vector3f dx = pw - x;
        if (dx.squaredNorm() > r2) continue;
        acc.Add(dx.cast<double>());
      }
    }
    int got = acc.n - before;
    if (got > 0) {
      Vector3f to_cam = (dv.t - x).normalized();
      toward += got * to_cam.cast<double>();
    }
  }
  fit->points = acc.n;
  if (acc.n < p.min_points) return false;
  Vector3d n, mean;
  double planarity;
  if (!acc.Solve(&n, &mean, &planarity)) return false;
  if (n.dot(toward) < 0.0) n = -n;
  fit->n = n.cast<float>();
  fit->centroid = x + mean.cast<float>();
  fit->planarity = static_cast<float>(planarity);
  return true;
}

bool FitPlane(const float *xyz, int n, const Vector3f &viewer,
              Vector3f *normal) {
  if (n < 3) return false;
  Vector3d o(xyz[0], xyz[1], xyz[2]);
  CovAccum acc;
  for (int i = 0; i < n; i++)
    acc.Add(Vector3d(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]) - o);
  Vector3d nd, mean;
  double planarity;
  if (!acc.Solve(&nd, &mean, &planarity)) return false;
  Vector3d c = o + mean;
  if (nd.dot(viewer.cast<double>() - c) < 0.0) nd = -nd;
  *normal = nd.cast<float>();
  return true;
}

}  // namespace mocap
