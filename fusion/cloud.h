// cloud.h - the unified point cloud: front cameras' depth mapped to the
// world frame (the paper's step 4 and Fig. 4a).
//
// The live path does not need the whole cloud (normals.h finds each joint's
// neighbourhood by projection); the cloud is built for the evaluation
// (bounding-box overlap, eval.h) and for the paper's own pipeline, a kd-tree
// over the whole cloud, which the benchmark measures as the baseline.
//
// Cloud::Init allocates the point buffer once; Build never allocates.
// Internal C++ header.
#ifndef MOCAP_FUSION_CLOUD_H
#define MOCAP_FUSION_CLOUD_H

#include <cstddef>

#include "normals.h"

namespace mocap {

class Cloud {
 public:
  Cloud() = default;
  ~Cloud();
  Cloud(const Cloud &) = delete;
  Cloud &operator=(const Cloud &) = delete;
  // Room for `max_points` points. Returns false when out of memory.
  bool Init(size_t max_points);
  // Map every `stride`-th pixel (both axes) of each view's depth to the
  // world. Points whose world y is below floor_y or whose horizontal
  // distance to (cx, cz) exceeds crop_r are left out when crop_r > 0 (the
  // actor's region, as the evaluation wants). Returns the point count.
  size_t Build(const DepthView *views, int nviews, int stride,
               float floor_y = -1e9f, float cx = 0.0f, float cz = 0.0f,
               float crop_r = 0.0f);
  const float *xyz() const { return xyz_; }
  float *mutable_xyz() { return xyz_; }
  size_t size() const { return n_; }
  size_t capacity() const { return cap_; }

 private:
  float *xyz_ = nullptr;
  size_t n_ = 0, cap_ = 0;
};

}  // namespace mocap

#endif  // MOCAP_FUSION_CLOUD_H
