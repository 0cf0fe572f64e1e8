// align.cpp - see align.h.
#include "align.h"

#include <cmath>

namespace mocap {

void Aligner::Reset() {
  for (int j = 0; j < SKELETON_MAX_JOINTS; j++) {
    pos_[j].setZero();
    vel_[j].setZero();
    seen_[j] = 0;
    have_[j] = 0;
  }
  last_ = 0;
}

void Aligner::Observe(const AlignParams &p, const unified_skeleton &u,
                      int64_t utime) {
  for (int j = 0; j < u.layout && j < SKELETON_MAX_JOINTS; j++) {
    const unified_joint &uj = u.joint[j];
    if (uj.state == JOINT_NOT_TRACKED || uj.camera < 0) continue;
    const Eigen::Vector3f z(uj.pos[0], uj.pos[1], uj.pos[2]);
    const int64_t gap = utime - seen_[j];
    if (!have_[j] || gap <= 0 || gap > kStaleUs) {
      // first sight, or seen too long ago to carry a velocity over
      pos_[j] = z;
      vel_[j].setZero();
      have_[j] = 1;
      seen_[j] = utime;
      continue;
    }
    const float dt = static_cast<float>(gap) * 1e-6f;
    const Eigen::Vector3f pred = pos_[j] + vel_[j] * dt;
    const Eigen::Vector3f r = z - pred;
    if (r.norm() > p.reset_m) {
      pos_[j] = z;
      vel_[j].setZero();
      have_[j] = 1;
    } else if (have_[j] == 1) {
      vel_[j] = (z - pos_[j]) / dt;
      pos_[j] = z;
      have_[j] = 2;
    } else {
      pos_[j] = pred + p.alpha * r;
      vel_[j] += (p.beta / dt) * r;
    }
    seen_[j] = utime;
  }
  last_ = utime;
}

int Aligner::Shift(const AlignParams &p, const Eigen::Matrix3f &r_wc,
                   const uint8_t *mirror, int64_t t_cam, int64_t t_fs,
                   skeleton *s) const {
  int64_t d = t_fs - t_cam;
  const int64_t lim = static_cast<int64_t>(p.max_s * 1e6f);
  if (d == 0 || last_ == 0) return 0;
  if (d > lim) d = lim;
  if (d < -lim) d = -lim;
  const float dt = static_cast<float>(d) * 1e-6f;
  const Eigen::Matrix3f r_cw = r_wc.transpose();
  int moved = 0;
  for (int j = 0; j < s->layout && j < SKELETON_MAX_JOINTS; j++) {
    if (s->joint[j].state == JOINT_NOT_TRACKED) continue;
    const int b = mirror ? mirror[j] : j;
    if (have_[b] != 2 || t_fs - seen_[b] > kStaleUs) continue;
    Eigen::Vector3f w = vel_[b] * dt;
    const float n = w.norm();
    if (n > p.max_m) w *= p.max_m / n;
    const Eigen::Vector3f c = r_cw * w;
    for (int i = 0; i < 3; i++) s->joint[j].pos[i] += c[i];
    moved = 1;
  }
  return moved ? static_cast<int>(d) : 0;
}

}  // namespace mocap
