// align.cpp - see align.h.
#include "align.h"

#include <cmath>

namespace mocap {

namespace {

// One alpha-beta step of joint position z seen at utime; have: 0 nothing,
// 1 a position, 2 a velocity too.
void Track(const AlignParams &p, const Eigen::Vector3f &z, int64_t utime,
           Eigen::Vector3f *pos, Eigen::Vector3f *vel, int64_t *seen,
           uint8_t *have) {
  const int64_t gap = utime - *seen;
  if (!*have || gap <= 0 || gap > Aligner::kStaleUs) {
    // first sight, or seen too long ago to carry a velocity over
    *pos = z;
    vel->setZero();
    *have = 1;
    *seen = utime;
    return;
  }
  const float dt = static_cast<float>(gap) * 1e-6f;
  const Eigen::Vector3f pred = *pos + *vel * dt;
  const Eigen::Vector3f r = z - pred;
  if (r.norm() > p.reset_m) {
    *pos = z;
    vel->setZero();
    *have = 1;
  } else if (*have == 1) {
    *vel = (z - *pos) / dt;
    *pos = z;
    *have = 2;
  } else {
    *pos = pred + p.alpha * r;
    *vel += (p.beta / dt) * r;
  }
  *seen = utime;
}

}  // namespace

void Aligner::Reset() {
  for (int j = 0; j < SKELETON_MAX_JOINTS; j++) {
    pos_[j].setZero();
    vel_[j].setZero();
    seen_[j] = 0;
    have_[j] = 0;
    for (Own &o : own_) {
      o.pos[j].setZero();
      o.vel[j].setZero();
      o.seen[j] = 0;
      o.have[j] = 0;
    }
  }
  last_ = 0;
}

void Aligner::Observe(const AlignParams &p, const unified_skeleton &u,
                      int64_t utime) {
  for (int j = 0; j < u.layout && j < SKELETON_MAX_JOINTS; j++) {
    const unified_joint &uj = u.joint[j];
    if (uj.state == JOINT_NOT_TRACKED || uj.camera < 0) continue;
    Track(p, Eigen::Vector3f(uj.pos[0], uj.pos[1], uj.pos[2]), utime,
          &pos_[j], &vel_[j], &seen_[j], &have_[j]);
  }
  last_ = utime;
}

void Aligner::ObserveCamera(const AlignParams &p, int camera,
                            const skeleton &s, int64_t t_cam) {
  Own &o = own_[camera];
  for (int j = 0; j < s.layout && j < SKELETON_MAX_JOINTS; j++) {
    // INFERRED joints drift: no velocity from them
    if (s.joint[j].state != JOINT_TRACKED) continue;
    const float *q = s.joint[j].pos;
    Track(p, Eigen::Vector3f(q[0], q[1], q[2]), t_cam, &o.pos[j], &o.vel[j],
          &o.seen[j], &o.have[j]);
  }
}

int Aligner::Shift(const AlignParams &p, int camera,
                   const Eigen::Matrix3f *r_wc, const uint8_t *mirror,
                   int64_t t_cam, int64_t t_fs, skeleton *s) const {
  int64_t d = t_fs - t_cam;
  const int64_t lim = static_cast<int64_t>(p.max_s * 1e6f);
  if (d == 0) return 0;
  if (d > lim) d = lim;
  if (d < -lim) d = -lim;
  const float dt = static_cast<float>(d) * 1e-6f;
  const Eigen::Matrix3f r_cw =
      r_wc ? Eigen::Matrix3f(r_wc->transpose()) : Eigen::Matrix3f::Identity();
  const Own &o = own_[camera];
  int moved = 0;
  for (int j = 0; j < s->layout && j < SKELETON_MAX_JOINTS; j++) {
    if (s->joint[j].state == JOINT_NOT_TRACKED) continue;
    const int b = mirror ? mirror[j] : j;
    Eigen::Vector3f c;
    if (r_wc && last_ && have_[b] == 2 && t_fs - seen_[b] <= kStaleUs)
      c = r_cw * (vel_[b] * dt);  // the body's velocity, into the camera
    else if (o.have[j] == 2 && t_cam - o.seen[j] <= kStaleUs)
      c = o.vel[j] * dt;          // the camera's own
    else
      continue;
    const float n = c.norm();
    if (n > p.max_m) c *= p.max_m / n;
    for (int i = 0; i < 3; i++) s->joint[j].pos[i] += c[i];
    moved = 1;
  }
  return moved ? static_cast<int>(d) : 0;
}

}  // namespace mocap
