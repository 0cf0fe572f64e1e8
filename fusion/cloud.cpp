// cloud.cpp - depth images to one world-frame point cloud (see cloud.h).
#include "cloud.h"

#include <cstdlib>

namespace mocap {

Cloud::~Cloud() { std::free(xyz_); }

bool Cloud::Init(size_t max_points) {
  std::free(xyz_);
  xyz_ = static_cast<float *>(std::malloc(max_points * 3 * sizeof(float)));
  cap_ = xyz_ ? max_points : 0;
  n_ = 0;
  return xyz_ != nullptr;
}

size_t Cloud::Build(const DepthView *views, int nviews, int stride,
                    float floor_y, float cx, float cz, float crop_r) {
  n_ = 0;
  if (stride < 1) stride = 1;
  const float r2 = crop_r * crop_r;
  for (int v = 0; v < nviews; v++) {
    const camera_frame &f = *views[v].f;
    if (!f.depth) continue;
    const Eigen::Matrix3f &r = views[v].r;
    const Eigen::Vector3f &t = views[v].t;
    for (int y = 0; y < f.k.height; y += stride) {
      const uint16_t *row = f.depth + static_cast<size_t>(y) * f.k.width;
      // Per row, (cx - u)/fx steps linearly: unproject incrementally.
      const float ny = (f.k.cy - y) / f.k.fy;
      for (int x = 0; x < f.k.width; x += stride) {
        uint16_t d = row[x];
        if (!d) continue;
        if (n_ >= cap_) return n_;
        float z = d * 0.001f;
        Eigen::Vector3f pc((f.k.cx - x) / f.k.fx * z, ny * z, z);
        Eigen::Vector3f pw = r * pc + t;
        if (pw.y() < floor_y) continue;
        if (crop_r > 0.0f) {
          float dx = pw.x() - cx, dz = pw.z() - cz;
          if (dx * dx + dz * dz > r2) continue;
        }
        float *o = xyz_ + 3 * n_++;
        o[0] = pw.x();
        o[1] = pw.y();
        o[2] = pw.z();
      }
    }
  }
  return n_;
}

}  // namespace mocap
