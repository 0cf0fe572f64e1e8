// select.cpp - Equation 2 and the per-joint camera choice (see select.h).
#include "select.h"

namespace mocap {

constexpr float kBlendGate = 0.08f;  // metres from the chosen sample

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
                 const Candidate *other, int nother, int parent, SelectState *st,
                 unified_joint *out) {
  const bool parent_fresh = parent >= 0 && st->fresh[parent];
  const int parent_camera = parent_fresh ? st->cam[parent] : -1;
  st->fresh[j] = 0;
  int first_other = -1;  // with no front sample: the best side/back view
  for (int i = 0; n <= 0 && i < nother; i++)
    if (other[i].state == JOINT_TRACKED &&
        (first_other < 0 || other[i].score > other[first_other].score))
      first_other = i;
  // ... or, with none TRACKED, the best INFERRED one (a back view whose
  // surface depth is not learned yet: views.h), passed on as INFERRED.
  for (int i = 0; n <= 0 && i < nother; i++)
    if (other[i].state == JOINT_INFERRED &&
        (first_other < 0 || (other[first_other].state == JOINT_INFERRED &&
                             other[i].score > other[first_other].score)))
      first_other = i;
  if (n <= 0 && first_other < 0) {
    out->state = JOINT_NOT_TRACKED;
    out->score = 0.0f;
    out->camera = -1;
    // A joint nobody tracks carries no position (zeros, as the Kinect SDK
    // does): a client that does not read the state sees no frozen body.
    for (int k = 0; k < 3; k++) out->pos[k] = 0.0f;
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
  // The side and back views against the chosen sample (select.h).
  const Candidate *pick = n > 0 ? &cand[best] : &other[first_other];
  if (p.fail_m > 0.0f && st->have[j]) {
    const Eigen::Vector3f pred =
        st->pos[j] + (p.predict ? st->vel[j] : Eigen::Vector3f::Zero());
    const float dp = (pick->pos - pred).norm();
    const Candidate *alt = nullptr;
    float da = 0.0f;
    for (int i = 0; i < nother; i++) {
      const Candidate &q = other[i];
      if (q.state != JOINT_TRACKED || (q.pos - pick->pos).norm() <= p.fail_m)
        continue;
      const float d = (q.pos - pred).norm();
      if (!alt || d < da) {
        alt = &q;
        da = d;
      }
    }
    // ... and, below the root, keeps the bone to this frameset's parent
    // nearer its last length: a failure stretches it. (Without this a
    // foot thrown off in the front camera whose ankle was not went to the
    // other view, the ankle stayed, and the bone mixed both cameras'
    // errors: docs/fusion.md.)
    bool bone_ok = true;
    if (alt && parent_fresh) {
      const float last = (st->pos[j] - st->parent_pos[j]).norm();
      const float lp = (pick->pos - st->raw[parent]).norm();
      const float la = (alt->pos - st->raw[parent]).norm();
      bone_ok = std::fabs(la - last) < std::fabs(lp - last);
    }
    if (alt && bone_ok && da < dp - 0.03f) pick = alt;
  }
  const Candidate &b = *pick;
  Eigen::Vector3f pos = b.pos;
  if (p.blend) {
    // Weighted mean of the cameras within blend_margin of the best, weights
    // falling linearly to 0 at the margin, and of the side and back views.
    // Never a sample far from the chosen one (a failure or a mirror): it
    // would pull the joint into the middle.
    Eigen::Vector3f acc = Eigen::Vector3f::Zero();
    float wsum = 0.0f;
    for (int i = 0; i < n + nother; i++) {
      const Candidate &q = i < n ? cand[i] : other[i - n];
      float w = i < n ? p.blend_margin - (b.score - q.score) : p.blend_margin;
      // (At most the chosen one's weight: a side or back view chosen over
      // the front cameras scores lower than they do.)
      if (&q == pick || w > p.blend_margin) w = p.blend_margin;
      if (!(w > 0.0f) || q.state == JOINT_NOT_TRACKED) continue;
      if (i >= n && q.state != JOINT_TRACKED) continue;
      if ((q.pos - b.pos).norm() > kBlendGate) continue;
      w *= q.noise_w;
      acc += w * q.pos;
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
  if (parent >= 0) st->parent_pos[j] = st->pos[parent];
  st->have[j] = 1;
  st->fresh[j] = 1;
}

}  // namespace mocap
