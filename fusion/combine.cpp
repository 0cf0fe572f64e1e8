// combine.cpp - see combine.h.
#include "combine.h"

#include <algorithm>
#include <cmath>

namespace mocap {

void NoiseModel::Reset(const NoiseParams &p) {
  for (auto &row : var_)
    for (float &v : row) v = p.prior_m * p.prior_m;
}

float NoiseModel::NoiseM(int c, int j) const { return std::sqrt(var_[c][j]); }

void NoiseModel::Weigh(const NoiseParams &p, int j, Candidate *cand, int n,
                       Candidate *other, int no) {
  Candidate *all[2 * MOCAP_MAX_CAMERAS];
  int m = 0;
  for (int i = 0; i < n; i++)
    if (cand[i].state == JOINT_TRACKED) all[m++] = &cand[i];
  for (int i = 0; i < no; i++)
    if (other[i].state == JOINT_TRACKED) all[m++] = &other[i];
  if (m >= 2) {
    Eigen::Vector3f sum = Eigen::Vector3f::Zero();
    for (int i = 0; i < m; i++) sum += all[i]->pos;
    const float a = 1.0f / p.window, gate2 = p.gate_m * p.gate_m;
    for (int i = 0; i < m; i++) {
      const Eigen::Vector3f loo = (sum - all[i]->pos) / static_cast<float>(m - 1);
      const float d2 = (all[i]->pos - loo).squaredNorm();
      if (d2 > gate2) continue;
      // per axis, as the prior: a sample's 3-D distance spreads over 3
      float &v = var_[all[i]->camera][j];
      v += a * (d2 / 3.0f - v);
    }
  }
  const float lo = p.floor_m * p.floor_m;
  for (int i = 0; i < n; i++)
    cand[i].noise_w = 1.0f / std::max(var_[cand[i].camera][j], lo);
  for (int i = 0; i < no; i++)
    other[i].noise_w = 1.0f / std::max(var_[other[i].camera][j], lo);
}

}  // namespace mocap
