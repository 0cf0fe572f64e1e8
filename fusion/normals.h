// normals.h - the normal n(j_t^c) of each joint, by plane fitting on the
// joint's neighbourhood in the unified point cloud of the front cameras.
//
// "The normal orientation is estimated using SVD-based plane fitting on the
// neighboring 3D points of j_t^c in the unified point cloud." The
// neighbourhood is the set of world points of every front camera's depth
// within `radius` of the joint. It is found by a projective window lookup:
// the joint is projected into each front camera, a window sized from its
// depth is sampled, and the samples are kept if within the radius in 3D.
// That is the same ball as a radius search in a kd-tree over the unified
// cloud (up to the window's sampling stride), without building the cloud:
// docs/fusion.md has both measured. The fit is the 3x3 covariance and its
// smallest eigenvector (SelfAdjointEigenSolver on fixed-size matrices, the
// same plane the SVD of the centred points gives). The normal is oriented
// toward the cameras that saw the points (a surface seen by a camera faces
// it), weighted by how many points each contributed.
//
// Nothing here allocates. Internal C++ header.
#ifndef MOCAP_FUSION_NORMALS_H
#define MOCAP_FUSION_NORMALS_H

#include <Eigen/Core>

#include "../model/frame.h"

namespace mocap {

// One camera's depth, placed in the world.
struct DepthView {
  const camera_frame *f;
  Eigen::Matrix3f r;       // world from camera
  Eigen::Vector3f t;
  Eigen::Matrix3f rt;      // camera from world (r transposed)
};

struct NormalParams {
  float radius_m = 0.15f;  // neighbourhood ball
  int grid = 9;            // window samples per side, per camera
  int min_points = 8;
};

struct NormalFit {
  Eigen::Vector3f n;       // unit, oriented toward the viewers
  Eigen::Vector3f centroid;
  int points;
  float planarity;         // 1 - smallest/middle eigenvalue (0 = no plane)
};

// Fit the normal at world point x from the views. Returns false (fit->points
// says how many were found) when there are too few points.
bool FitNormal(const DepthView *views, int nviews, const Eigen::Vector3f &x,
               const NormalParams &p, NormalFit *fit);

// Plane fit of given points (tests and the kd-tree baseline): covariance +
// SelfAdjointEigenSolver. `viewer` orients the normal. Returns false for
// fewer than 3 points.
bool FitPlane(const float *xyz, int n, const Eigen::Vector3f &viewer,
              Eigen::Vector3f *normal);

}  // namespace mocap

#endif  // MOCAP_FUSION_NORMALS_H
