// fit.cpp - see fit.h.
#include "fit.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>

namespace mocap {
namespace track {
namespace {

// Closest point of segment a-b to p: parameter t in [0, 1].
inline float SegParam(const Vec3 &a, const Vec3 &b, const Vec3 &p) {
  const Vec3 ab = b - a;
  const float l2 = ab.squaredNorm();
  if (l2 < 1e-12f) return 0.0f;
  float t = (p - a).dot(ab) / l2;
  return t < 0 ? 0 : t > 1 ? 1 : t;
}

// A weak prior toward a neutral stance, per dof (relative weights): the
// small joints (wrists, shoulder girdle, ankles) and the twists and sideways
// bends that a single view sees badly. Flexions (hips, knees, shoulders,
// elbows, the lean) go where the data says.
float RestWeight(int d) {
  switch (d) {
    case kLumbarSide: return 1.0f;
    case kLumbarTwist: return 0.5f;
    case kNeckFlex: return 0.3f;
    case kNeckSide: return 0.5f;
    case kNeckTwist: return 1.0f;
    default: break;
  }
  if (d >= kArmL && d < kLegL) {
    switch ((d - kArmL) % 8) {
      case kGirdleElev: case kGirdleProt: return 2.0f;
      case kWristFlex: case kWristDev: return 1.0f;
      case kShTwist: return 0.3f;
      default: return 0.0f;
    }
  }
  if (d >= kLegL) {
    switch ((d - kLegL) % 6) {
      case kHipAbd: return 0.5f;
      case kHipTwist: return 1.0f;
      case kAnkleYaw: return 1.0f;
      case kAnklePitch: return 0.3f;
      default: return 0.0f;
    }
  }
  return 0.0f;
}

}  // namespace

// One linearisation: assign points, accumulate the normal equations (when
// `build`), return the energy. The pose is not changed.
float Fitter::Pass(const Scene &sc, const Vec3 *pts, int npts,
                   const Pose &pred, const FitParams &p, const Pose &pose,
                   const Shape &shape, float gate, float scale, bool build,
                   FitStats *st) {
  body_->Forward(pose, shape, &kin_);
  nprims_ = body_->Prims(shape, prims_);
  const int N = kNumDof + (p.learn_lengths ? body_->nlen() : 0);
  const uint64_t live = N >= 64 ? ~0ull : (1ull << N) - 1;
  if (build) {
    std::memset(H_, 0, sizeof(H_));
    std::memset(g_, 0, sizeof(g_));
  }
  double e_data = 0;
  int inl = 0;
  double rsum = 0;
  if (st) {
    for (int k = 0; k < nprims_; k++) st->prim_points[k] = 0, st->prim_dist[k] = 0;
  }
  const float s2 = scale * scale;
  int idx[kNumParams];
  float jr[kNumParams];
  // Each capsule's geometry once per pass, one lane per capsule (padded
  // to whole SIMD packets with capsules no point comes near): every point
  // is measured against all capsules at once, branch-free, so a frame
  // costs the same whichever pose it holds (the p99 is what the budget
  // is about).
  using Lanes = Eigen::Array4f;
  constexpr int kBlocks = (kMaxPrims + 3) / 4;
  const int nblk = (nprims_ + 3) / 4;
  Lanes cax[kBlocks], cay[kBlocks], caz[kBlocks], cbx[kBlocks], cby[kBlocks],
      cbz[kBlocks], il2[kBlocks], rad[kBlocks];
  float notlimb[kBlocks * 4];
  struct Geo {
    Vec3 a, ab;
  } geo[kMaxPrims];
  struct CapsuleSum {
    double S[6][6];  // upper triangle used
    double q[6];
    bool used;
  } csum[kMaxPrims];
  if (build) std::memset(csum, 0, sizeof(csum[0]) * nprims_);
  for (int k = 0; k < 4 * nblk; k++) {
    const int b = k / 4, l = k % 4;
    if (k >= nprims_) {  // padding: far away, never nearest
      cax[b][l] = cay[b][l] = caz[b][l] = 1e4f;
      cbx[b][l] = cby[b][l] = cbz[b][l] = il2[b][l] = rad[b][l] = 0;
      notlimb[k] = 1e9f;
      continue;
    }
    const Prim &pr = prims_[k];
    Geo &g = geo[k];
    g.a = kin_.p[pr.a];
    g.ab = kin_.p[pr.b] - g.a;
    const float l2 = g.ab.squaredNorm();
    cax[b][l] = g.a.x(), cay[b][l] = g.a.y(), caz[b][l] = g.a.z();
    cbx[b][l] = g.ab.x(), cby[b][l] = g.ab.y(), cbz[b][l] = g.ab.z();
    il2[b][l] = l2 > 1e-12f ? 1.0f / l2 : 0.0f;
    rad[b][l] = pr.r;
    // the torso and head are no limb: the far term below draws limbs only
    notlimb[k] = pr.part != kPartTorso && pr.part != kPartHead ? 0.0f : 1e9f;
  }
  float dl[kBlocks * 4], tl[kBlocks * 4];
  for (int i = 0; i < npts; i++) {
    const Vec3 &x = pts[i];
    for (int b = 0; b < nblk; b++) {
      Lanes ex = x.x() - cax[b], ey = x.y() - cay[b], ez = x.z() - caz[b];
      const Lanes tb =
          ((ex * cbx[b] + ey * cby[b] + ez * cbz[b]) * il2[b]).max(0.0f).min(
              1.0f);
      ex -= tb * cbx[b];
      ey -= tb * cby[b];
      ez -= tb * cbz[b];
      Eigen::Map<Lanes>(dl + 4 * b) = (ex * ex + ey * ey + ez * ez).sqrt() -
                                      rad[b];
      Eigen::Map<Lanes>(tl + 4 * b) = tb;
    }
    int bk = -1, lk = -1;
    float abest = 1e8f, alb = 1e8f;
    for (int k = 0; k < nprims_; k++) {
      const float a = std::fabs(dl[k]);
      if (a < abest) abest = a, bk = k;
      if (a + notlimb[k] < alb) alb = a + notlimb[k], lk = k;
    }
    float best = bk >= 0 ? dl[bk] : 1e9f, bt = bk >= 0 ? tl[bk] : 0;
    const float lbest = lk >= 0 ? dl[lk] : 1e9f, lt = lk >= 0 ? tl[lk] : 0;
    float w;
    if (bk >= 0 && std::fabs(best) <= gate) {
      const Prim &pr = prims_[bk];
      w = 1.0f / (1.0f + best * best / s2);
      if (!build) e_data += s2 * std::log1p(best * best / s2);
      inl++;
      rsum += std::fabs(best);
      // For the radius: points near the surface (a window symmetric about
      // it, so the mean is not dragged by neighbours) along the middle.
      if (st && std::fabs(best) < 0.03f && bt > 0.15f && bt < 0.85f) {
        st->prim_points[bk]++;
        st->prim_dist[bk] += best + pr.r;
      }
    } else if (lk >= 0 && p.w_far > 0 && std::fabs(lbest) < p.far_gate) {
      // Nothing explains this point: the nearest limb is drawn to it, weakly
      // (a limb the fit lost to the torso comes back to its own points).
      const float f2 = p.far_scale * p.far_scale;
      w = p.w_far / (1.0f + lbest * lbest / f2);
      best = lbest;
      bk = lk;
      bt = lt;
    } else {
      continue;
    }
    if (!build) continue;
    const Geo &g = geo[bk];
    Vec3 nrm = x - (g.a + bt * g.ab);
    const float nl = nrm.norm();
    if (nl < 1e-6f) continue;
    nrm /= nl;
    // d r / d dof = -n . d c / d dof = -y . [d a; d b] with
    // y = [(1 - t) n; t n]: the point's whole Jacobian row is the capsule's
    // end derivatives seen through this 6-vector, so the capsule's points
    // sum into a 6x6 (and a 6-vector) here and reach H_ once per capsule
    // below (the same normal equations, a fraction of the work).
    float y[6];
    for (int c = 0; c < 3; c++) {
      y[c] = (1 - bt) * nrm[c];
      y[3 + c] = bt * nrm[c];
    }
    CapsuleSum &cs = csum[bk];
    cs.used = true;
    for (int u = 0; u < 6; u++) {
      cs.q[u] -= static_cast<double>(w * best * y[u]);
      const float wy = w * y[u];
      for (int v = u; v < 6; v++) cs.S[u][v] += static_cast<double>(wy * y[v]);
    }
  }
  if (build) {
    for (int k = 0; k < nprims_; k++) {
      const CapsuleSum &cs = csum[k];
      if (!cs.used) continue;
      const Prim &pr = prims_[k];
      double S[6][6];
      for (int u = 0; u < 6; u++)
        for (int v = u; v < 6; v++) S[u][v] = S[v][u] = cs.S[u][v];
      const uint64_t m = kin_.mask[pr.a] | kin_.mask[pr.b];
      int nz = 0;
      double col[kNumParams][6], Sc[kNumParams][6];
      for (uint64_t bits = m & live; bits; bits &= bits - 1) {
        const int d = __builtin_ctzll(bits);
        idx[nz] = d;
        for (int c = 0; c < 3; c++) {
          col[nz][c] = kin_.d[pr.a][d][c];
          col[nz][3 + c] = kin_.d[pr.b][d][c];
        }
        for (int u = 0; u < 6; u++) {
          double acc = 0;
          for (int v = 0; v < 6; v++) acc += S[u][v] * col[nz][v];
          Sc[nz][u] = acc;
        }
        nz++;
      }
      // J = -col^T y per point: H += col^T S col, g += col^T q (q holds
      // the minus sign already).
      for (int u = 0; u < nz; u++) {
        double gq = 0;
        for (int c = 0; c < 6; c++) gq += col[u][c] * cs.q[c];
        g_[idx[u]] += gq;
        for (int v = u; v < nz; v++) {
          double h = 0;
          for (int c = 0; c < 6; c++) h += col[u][c] * Sc[v][c];
          H_[idx[u]][idx[v]] += h;
        }
      }
    }
  }
  // Silhouette: axis samples that fall where the camera sees past them.
  double e_sil = 0;
  int viol = 0;
  const float fs[3] = {0.15f, 0.5f, 0.85f};
  for (int k = 0; k < nprims_; k++) {
    const Prim &pr = prims_[k];
    const int ns = pr.a == pr.b ? 1 : 3;
    // The capsule's outline as the camera sees it: either side of the axis,
    // perpendicular to it and to the line of sight.
    Vec3 perp(0, 0, 0);
    {
      const Vec3 ax = kin_.p[pr.b] - kin_.p[pr.a];
      const Vec3 mid = 0.5f * (kin_.p[pr.a] + kin_.p[pr.b]);
      perp = ax.cross(mid);
      const float pn = perp.norm();
      perp = pn > 1e-9f ? Vec3(perp / pn) : Vec3(1, 0, 0);
      if (pr.a == pr.b) perp = Vec3(mid.z(), 0, -mid.x()).normalized();
    }
    for (int s = 0; s < 3 * ns; s++) {
      const float f = ns == 1 ? 0.0f : fs[s / 3];
      const float side = (s % 3 == 0) ? 0.0f : (s % 3 == 1 ? 0.8f : -0.8f);
      const Vec3 X = (1 - f) * kin_.p[pr.a] + f * kin_.p[pr.b] +
                     side * pr.r * perp;
      float u, v;
      if (!sc.Project(X, &u, &v)) continue;
      const int xi = static_cast<int>(u + 0.5f), yi = static_cast<int>(v + 0.5f);
      if (xi < 1 || yi < 1 || xi >= sc.w() - 1 || yi >= sc.h() - 1) continue;
      const int i = yi * sc.w() + xi;
      const uint64_t m = kin_.mask[pr.a] | kin_.mask[pr.b];
      if (sc.actor(i)) {
        // Inside the silhouette the camera must not see past the model's
        // axis: where it does (everywhere around the axis's pixel, so that
        // a thin limb's edge over the torso behind it does not count), push
        // the model back along the ray.
        if (s % 3 != 0) continue;
        float zs = 1e9f;
        for (int dy = -1; dy <= 1; dy++)
          for (int dx = -1; dx <= 1; dx++) {
            const float z2 = sc.z(i + dy * sc.w() + dx);
            zs = std::min(zs, z2 > 0 ? z2 : 1e9f);
          }
        if (zs > 1e8f) continue;
        const float tol = 0.03f + 0.003f * zs * zs;
        if (zs > X.z() + tol) {
          const float r = X.z() + tol - zs;  // < 0
          const float w = p.w_depth;
          e_sil += w * r * r;
          viol++;
          if (build) {
            int nz = 0;
            for (uint64_t bits = m & live; bits; bits &= bits - 1) {
              const int d = __builtin_ctzll(bits);
              idx[nz] = d;
              jr[nz] = (1 - f) * kin_.d[pr.a][d].z() + f * kin_.d[pr.b][d].z();
              nz++;
            }
            for (int a2 = 0; a2 < nz; a2++) {
              g_[idx[a2]] += w * jr[a2] * r;
              for (int b2 = a2; b2 < nz; b2++)
                H_[idx[a2]][idx[b2]] += w * jr[a2] * jr[b2];
            }
          }
        }
        continue;
      }
      const float zs = sc.z(i);
      if (zs <= 0) continue;                       // no reading: unknown
      if (zs < X.z() - pr.r - 0.05f &&
          sc.label(i) != kPxBackground) continue;  // something nearer hides it
      const float dpx = sc.dt(i);
      if (dpx > 1e5f) continue;                    // no silhouette at all
      const float mpp = X.z() / sc.fx();           // metres per pixel
      const float r = dpx * mpp;
      const float w = p.w_sil;
      e_sil += w * r * r;
      viol++;
      if (!build) continue;
      const float gu = 0.5f * (sc.dt(i + 1) - sc.dt(i - 1));
      const float gv = 0.5f * (sc.dt(i + sc.w()) - sc.dt(i - sc.w()));
      const float iz = 1.0f / X.z();
      // d(u,v)/dX for u = cx - fx x/z, v = cy - fy y/z
      const Vec3 du(-sc.fx() * iz, 0, sc.fx() * X.x() * iz * iz);
      const Vec3 dv(0, -sc.fy() * iz, sc.fy() * X.y() * iz * iz);
      const Vec3 dr = mpp * (gu * du + gv * dv);
      int nz = 0;
      for (uint64_t bits = m & live; bits; bits &= bits - 1) {
        const int d = __builtin_ctzll(bits);
        const Vec3 dX = (1 - f) * kin_.d[pr.a][d] + f * kin_.d[pr.b][d];
        idx[nz] = d;
        jr[nz] = dr.dot(dX);
        nz++;
      }
      for (int a2 = 0; a2 < nz; a2++) {
        g_[idx[a2]] += w * jr[a2] * r;
        for (int b2 = a2; b2 < nz; b2++)
          H_[idx[a2]][idx[b2]] += w * jr[a2] * jr[b2];
      }
    }
  }
  // Body ends toward the depth's geodesic ends (robust: a wrong match costs
  // a bounded amount).
  double e_tip = 0;
  for (int k = 0; k < p.ntips; k++) {
    const TipTarget &tt = p.tips[k];
    const Vec3 &X = kin_.p[tt.point];
    Vec3 n = X - tt.target;
    const float d = n.norm();
    if (d <= tt.r || d < 1e-6f) continue;
    n /= d;
    const float r = d - tt.r;
    const float sc2 = 0.15f * 0.15f;
    const float w = p.w_tip / (1.0f + r * r / sc2);
    e_tip += p.w_tip * sc2 * std::log1p(r * r / sc2);
    if (!build) continue;
    const uint64_t m = kin_.mask[tt.point];
    int nz = 0;
    for (uint64_t bits = m & live; bits; bits &= bits - 1) {
      const int d2 = __builtin_ctzll(bits);
      idx[nz] = d2;
      jr[nz] = n.dot(kin_.d[tt.point][d2]);
      nz++;
    }
    for (int a2 = 0; a2 < nz; a2++) {
      g_[idx[a2]] += w * jr[a2] * r;
      for (int b2 = a2; b2 < nz; b2++)
        H_[idx[a2]][idx[b2]] += w * jr[a2] * jr[b2];
    }
  }
  // Priors, scaled by the number of points so they weigh the same whatever
  // the person's size in the image.
  const double np = std::max(1, inl);
  double e_rest = 0;
  for (int d = kLumbarFlex; d < kNumDof; d++) {
    if (RestWeight(d) > 0) {
      const double w = p.w_rest * RestWeight(d) * np * 1e-3;
      e_rest += w * pose.q[d] * pose.q[d];
      if (build) {
        g_[d] += w * pose.q[d];
        H_[d][d] += w;
      }
    }
    if (build && p.w_temporal > 0) {
      const double w = p.w_temporal * np * 1e-3;
      g_[d] += w * (pose.q[d] - pred.q[d]);
      H_[d][d] += w;
    }
  }
  if (build && p.learn_lengths) {
    // Lengths stay near where this fit started (they are learned over many
    // frames) and, weakly, near the proportions of the stature.
    float ref[SKELETON_MAX_BONES];
    skeleton_ideal_bone_lengths(body_->layout(), shape.stature, ref);
    bool seen[kMaxLenGroups] = {};
    for (int b = 0; b < body_->layout()->nbones; b++) {
      const int g = body_->len_group(b);
      if (g < 0 || seen[g]) continue;
      seen[g] = true;
      const double w = p.w_length * np * 1e-3;
      const double w0 = 0.05 * w;
      g_[kNumDof + g] += w * (shape.len[b] - len_start_[b]) +
                         w0 * (shape.len[b] - ref[b]);
      H_[kNumDof + g][kNumDof + g] += w + w0;
    }
  }
  if (build && p.w_temporal > 0) {
    const double w = p.w_temporal * np * 1e-3 * 10;
    const Vec3 dt = pose.t - pred.t;
    for (int i = 0; i < 3; i++) {
      g_[kTx + i] += w * dt[i];
      H_[kTx + i][kTx + i] += w;
    }
    // rotation: the small angle from pred to pose, about camera axes
    const Mat3 dR = pose.R * pred.R.transpose();
    const Vec3 rv(dR(2, 1) - dR(1, 2), dR(0, 2) - dR(2, 0),
                  dR(1, 0) - dR(0, 1));
    for (int i = 0; i < 3; i++) {
      g_[kRx + i] += w * 0.5 * rv[i];
      H_[kRx + i][kRx + i] += w;
    }
  }
  if (st) {
    st->inliers = inl;
    st->residual_m = inl ? static_cast<float>(rsum / inl) : 0.0f;
    st->sil_violations = viol;
    for (int k = 0; k < nprims_; k++)
      if (st->prim_points[k]) st->prim_dist[k] /= st->prim_points[k];
  }
  // Unexplained points cost as much as a point at the gate.
  const double e_out = static_cast<double>(npts - inl) * s2 *
                       std::log1p(gate * gate / s2);
  const float e = static_cast<float>((e_data + e_out + e_sil + e_rest +
                                      e_tip) /
                                     std::max(1, npts));
  if (st) st->energy = e;
  return e;
}

// The damped normal equations of the first M parameters (fixed size: no
// allocation; the pose alone is 40, with the lengths 56, and LDLT costs the
// cube). False if the step is not finite.
template <int M>
bool Fitter::Solve(float damping, float *dx) {
  Eigen::Matrix<double, M, M> A;
  Eigen::Matrix<double, M, 1> b;
  for (int i = 0; i < M; i++) {
    for (int j = i; j < M; j++) A(i, j) = A(j, i) = H_[i][j];
    b(i) = -g_[i];
  }
  for (int i = 0; i < M; i++) A(i, i) += damping * (1.0 + A(i, i)) + 1e-6;
  Eigen::LDLT<Eigen::Matrix<double, M, M>> ldlt(A);
  const Eigen::Matrix<double, M, 1> x = ldlt.solve(b);
  for (int i = 0; i < M; i++) {
    dx[i] = static_cast<float>(x(i));
    if (!std::isfinite(dx[i])) return false;
  }
  return true;
}

void Fitter::Fit(const Scene &sc, const Vec3 *pts, int npts, const Pose &pred,
                 const FitParams &p, Pose *pose, Shape *shape, FitStats *st) {
  const int N = kNumParams;
  std::memcpy(len_start_, shape->len, sizeof(len_start_));
  for (int it = 0; it < p.iterations; it++) {
    const float a = p.iterations > 1
                        ? static_cast<float>(it) / (p.iterations - 1)
                        : 1.0f;
    const float gate = p.gate0 + a * (p.gate1 - p.gate0);
    const float scale = p.scale0 + a * (p.scale1 - p.scale0);
    Pass(sc, pts, npts, pred, p, *pose, *shape, gate, scale, true, nullptr);
    float dx[kNumParams] = {};
    const bool ok = p.learn_lengths ? Solve<kNumParams>(p.damping, dx)
                                    : Solve<kNumDof>(p.damping, dx);
    if (!ok) break;
    // Bound the step: at most 15 cm and 0.5 rad per iteration.
    float tmax = 0, amax = 0;
    float lmax = 0;
    for (int i = 0; i < 3; i++) tmax = std::max(tmax, std::fabs(dx[i]));
    for (int i = 3; i < kNumDof; i++) amax = std::max(amax, std::fabs(dx[i]));
    for (int i = kNumDof; i < N; i++) lmax = std::max(lmax, std::fabs(dx[i]));
    const float k = std::min(1.0f, std::min(0.15f / std::max(tmax, 1e-9f),
                                            0.5f / std::max(amax, 1e-9f)));
    for (int i = 0; i < kNumDof; i++) dx[i] *= k;
    const float kl = std::min(1.0f, 0.02f / std::max(lmax, 1e-9f));
    for (int i = kNumDof; i < N; i++) dx[i] *= kl;
    Pose next;
    Body::Apply(*pose, dx, &next);
    *pose = next;
    if (p.learn_lengths) body_->ApplyLengths(dx + kNumDof, shape);
  }
  if (st)
    Pass(sc, pts, npts, pred, p, *pose, *shape, p.gate1, p.scale1, false, st);
}

float Fitter::Energy(const Scene &sc, const Vec3 *pts, int npts,
                     const Pose &pose, const Shape &shape, const FitParams &p,
                     FitStats *st) {
  FitStats tmp;
  return Pass(sc, pts, npts, pose, p, pose, shape, p.gate1, p.scale1, false,
              st ? st : &tmp);
}

}  // namespace track
}  // namespace mocap
