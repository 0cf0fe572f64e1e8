// select.cpp - Equation 2 and the per-joint camera choice (see select.h).
#include "select.h"

namespace mocap {

float OrientationTerm(const Eigen::Vector3f &n, const Eigen::Vector3f &v) {
  float d = n.dot(v);
  if (!(d > 0.0f)) return 0.0f;  // also NaN
  return d > 1.0f ? 1.0f : d;
}

// One step of the alpha-beta tracker (select.h): the estimate after
// measuring z, from the last estimate x and velocity *v (updated).
static Eigen::Vector3f AlphaBeta(float smoothing, const Eigen::Vector3f &x,
                                 const Eigen::Vector3f &z, Eigen::Vector3f *v) {
  const float a = 1.0f - smoothing, b = a * a / (2.0f - a);
  const Eigen::Vector3f pred = x + *v, r = z - pred;
  *v += b * r;
  return pred + a * r;
}

void SelectJoint(const SelectParams &p, int j, const Candidate *cand, int n,
                 int parent, SelectState *st, unified_joint *out) {
  const bool parent_fresh = parent >= 0 && st->fresh[parent];
  const int parent_camera = parent_fresh ? st->cam[parent] : -1;
  st->fresh[j] = 0;
  if (n <= 0) {
    out->state = JOINT_NOT_TRACKED;
    out->score = 0.0f;
    out->camera = -1;
    for (int k = 0; k < 3; k++) out->pos[k] = st->have[j] ? st->pos[j][k] : 0.0f;
    st->cam[j] = -1;
    return;
  }
  // The paper: the camera with the highest Eq. 2 score.
  int best = 0;
  for (int i = 1; i < n; i++)
    if (cand[i].score > cand[best].score) best = i;
  // Limb coherence first: the parent's camera while it is nearly as good;
  // else hysteresis: the previous camera while it is nearly as good.
  bool coherent = false;
  if (p.coherence > 0.0f && parent_camera >= 0) {
    for (int i = 0; i < n; i++) {
      if (cand[i].camera == parent_camera &&
          cand[i].score >= cand[best].score - p.coherence) {
        best = i;
        coherent = true;
        break;
      }
    }
  }
  if (!coherent && p.hysteresis > 0.0f && st->cam[j] >= 0) {
    for (int i = 0; i < n; i++) {
      if (cand[i].camera == st->cam[j] &&
          cand[i].score >= cand[best].score - p.hysteresis) {
        best = i;
        break;
      }
    }
  }
  const Candidate &b = cand[best];
  Eigen::Vector3f pos = b.pos;
  if (p.blend) {
    // Weighted mean of the cameras within blend_margin of the best, weights
    // falling linearly to 0 at the margin.
    Eigen::Vector3f acc = Eigen::Vector3f::Zero();
    float wsum = 0.0f;
    for (int i = 0; i < n; i++) {
      float w = p.blend_margin - (b.score - cand[i].score);
      if (i == best) w = p.blend_margin;
      if (!(w > 0.0f) || cand[i].state == JOINT_NOT_TRACKED) continue;
      // Never blend a sample far from the chosen one (a failure or a
      // mirror): it would pull the joint into the middle.
      if ((cand[i].pos - b.pos).norm() > 0.08f) continue;
      acc += w * cand[i].pos;
      wsum += w;
    }
    if (wsum > 0.0f) pos = acc / wsum;
  }
  const Eigen::Vector3f meas = pos;
  if (p.relative && p.smoothing > 0.0f && p.predict && parent_fresh) {
    // The offset from the parent's raw sample, filtered; the joint goes at
    // the filtered parent plus the filtered offset.
    Eigen::Vector3f off = meas - st->raw[parent];
    if (st->have_rel[j] && (off - st->rel[j]).norm() < p.reset_m) {
      off = AlphaBeta(p.smoothing, st->rel[j], off, &st->vel[j]);
    } else {
      st->vel[j].setZero();
    }
    st->rel[j] = off;
    st->have_rel[j] = 1;
    pos = st->pos[parent] + off;
  } else if (p.smoothing > 0.0f && st->have[j] && (pos - st->pos[j]).norm() < p.reset_m) {
    st->have_rel[j] = 0;
    if (p.predict) {
      pos = AlphaBeta(p.smoothing, st->pos[j], pos, &st->vel[j]);
    } else {
      pos = p.smoothing * st->pos[j] + (1.0f - p.smoothing) * pos;
    }
  } else {
    st->vel[j].setZero();
    st->have_rel[j] = 0;
  }
  for (int k = 0; k < 3; k++) out->pos[k] = pos[k];
  out->state = static_cast<int8_t>(b.state);
  out->score = b.score;
  out->camera = static_cast<int8_t>(b.camera);
  st->cam[j] = static_cast<int8_t>(b.camera);
  st->pos[j] = pos;
  st->raw[j] = meas;
  st->have[j] = 1;
  st->fresh[j] = 1;
}

}  // namespace mocap
