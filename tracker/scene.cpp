// scene.cpp - see scene.h.
#include "scene.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstring>

namespace mocap {
namespace track {
namespace {

// Depth noise of a structured-light sensor grows with z^2 (about 1 cm at
// 2.5 m, 4 cm at 5 m for a Kinect v1, FACTS.md): tolerances follow it.
inline float BackgroundTol(float z) { return 0.05f + 0.007f * z * z; }
inline float FloorTol(float z) { return 0.03f + 0.002f * z * z; }
inline float PlaneTol(float z) { return 0.02f + 0.002f * z * z; }

constexpr float kCeiling = 2.4f;      // above this nobody's body is
constexpr float kCell = 0.08f;        // plan-view cell, m
constexpr int kAbsorbFrames = 150;    // still foreground becomes room (5 s)
constexpr int kDtMargin = 40;         // working pixels around the silhouette

uint32_t Lcg(uint32_t *s) {
  *s = *s * 1664525u + 1013904223u;
  return *s >> 8;
}

int Find(std::vector<int> &uf, int i) {
  while (uf[i] != i) {
    uf[i] = uf[uf[i]];
    i = uf[i];
  }
  return i;
}

void Union(std::vector<int> &uf, int a, int b) {
  a = Find(uf, a);
  b = Find(uf, b);
  if (a != b) uf[a < b ? b : a] = a < b ? a : b;
}

}  // namespace

bool Scene::Init(int max_w, int max_h, int work_w, float max_range_m,
                 int min_region_px) {
  work_w_ = work_w;
  // The stride rounds, so a working image can be up to 1.5x work_w wide;
  // the height bound follows the widest aspect (1:1).
  max_ww_ = work_w * 2;
  max_wh_ = work_w * 2;
  (void)max_w;
  (void)max_h;
  max_range_ = max_range_m;
  min_region_px_ = min_region_px;
  const size_t n = static_cast<size_t>(max_ww_) * max_wh_;
  z_.assign(n, 0.0f);
  xyz_.assign(n, Vec3::Zero());
  label_.assign(n, 0);
  bg_.assign(n, 0.0f);
  still_.assign(n, 0);
  last_z_.assign(n, 0.0f);
  pix_cell_.assign(n, -1);
  pix_region_.assign(n, -1);
  actor_.assign(n, 0);
  dt_.assign(n, 0.0f);
  actor_list_.assign(n, 0);
  // Plan view: +-0.8 range sideways, 0..range forward.
  cell_ = kCell;
  pw_ = static_cast<int>(std::ceil(1.6f * max_range_ / cell_));
  ph_ = static_cast<int>(std::ceil(max_range_ / cell_));
  cell_count_.assign(static_cast<size_t>(pw_) * ph_, 0);
  cell_label_.assign(static_cast<size_t>(pw_) * ph_, -1);
  uf_.assign(static_cast<size_t>(pw_) * ph_, 0);
  Reset();
  return true;
}

void Scene::Reset() {
  std::fill(bg_.begin(), bg_.end(), 0.0f);
  std::fill(still_.begin(), still_.end(), 0);
  std::fill(actor_.begin(), actor_.end(), 0);
  floor_known_ = false;
  floor_inliers_ = 0;
  up_ = Vec3(0, 1, 0);
  floor_d_ = 1.0f;
  frames_ = 0;
  nreg_ = 0;
}

bool Scene::Project(const Vec3 &p, float *u, float *v) const {
  if (!(p.z() > 0.05f)) return false;
  *u = cx_ - fx_ * p.x() / p.z();
  *v = cy_ - fy_ * p.y() / p.z();
  // callers round to int pixels: a NaN or far-off point is not in view
  return std::fabs(*u) < 1e6f && std::fabs(*v) < 1e6f;
}

void Scene::WorkingImage(const camera_frame &f) {
  const intrinsics &k = f.k;
  const int W = k.width;
  st_ = std::max(1, (W + work_w_ / 2) / work_w_);
  ww_ = W / st_;
  wh_ = k.height / st_;
  fx_ = k.fx / st_;
  fy_ = k.fy / st_;
  cx_ = (k.cx - 0.5f * (st_ - 1)) / st_;
  cy_ = (k.cy - 0.5f * (st_ - 1)) / st_;
  const int off[4][2] = {{st_ / 2, st_ / 2}, {0, 0}, {st_ - 1, st_ - 1},
                         {st_ - 1, 0}};
  for (int y = 0; y < wh_; y++) {
    for (int x = 0; x < ww_; x++) {
      const int i = y * ww_ + x;
      float zm = 0;
      int u = 0, v = 0;
      for (int s = 0; s < 4 && zm == 0; s++) {
        u = x * st_ + off[s][0];
        v = y * st_ + off[s][1];
        const uint16_t d = f.depth[static_cast<size_t>(v) * W + u];
        if (d) zm = d * 0.001f;
      }
      if (zm < 0.3f) zm = 0;
      z_[i] = zm;  // beyond max_range: kept, but labelled room (far)
      if (zm > 0) {
        float p[3];
        camera_unproject(&k, static_cast<float>(u), static_cast<float>(v), zm,
                         p);
        xyz_[i] = Vec3(p[0], p[1], p[2]);
        // intrinsics that pass (fx 1e-30) can still unproject to inf or
        // NaN: no point, rather than one the plan view rounds to an int
        if (!xyz_[i].allFinite()) z_[i] = 0;
      }
    }
  }
}

// RANSAC for the floor on pixels that are not the actor: a plane whose
// normal is within 45 degrees of the camera's up and that lies below the
// camera; then least squares on its inliers.
void Scene::FitFloor() {
  constexpr int kCand = 700;
  int idx[kCand];
  int nc = 0;
  const int step = std::max(1, (ww_ * wh_ * 2 / 3) / kCand);
  for (int i = (wh_ / 3) * ww_; i < ww_ * wh_ && nc < kCand; i += step)
    if (z_[i] > 0 && z_[i] <= max_range_ && !actor_[i]) idx[nc++] = i;
  if (nc < 50) return;
  int best = 0;
  Vec3 bn(0, 1, 0);
  float bd = 0;
  for (int it = 0; it < 120; it++) {
    const Vec3 &a = xyz_[idx[Lcg(&rng_) % nc]];
    const Vec3 &b = xyz_[idx[Lcg(&rng_) % nc]];
    const Vec3 &c = xyz_[idx[Lcg(&rng_) % nc]];
    Vec3 n = (b - a).cross(c - a);
    const float len = n.norm();
    if (len < 1e-6f) continue;
    n /= len;
    if (n.y() < 0) n = -n;
    if (n.y() < 0.707f) continue;
    const float d = -n.dot(a);
    if (d < 0.2f) continue;  // the camera must be above it
    int in = 0;
    for (int j = 0; j < nc; j++) {
      const Vec3 &p = xyz_[idx[j]];
      if (std::fabs(n.dot(p) + d) < PlaneTol(p.z())) in++;
    }
    if (in > best || (in == best && d > bd)) {
      best = in;
      bn = n;
      bd = d;
    }
  }
  if (best < nc / 8 || best < 40) return;
  // Least squares on the inliers (the covariance's smallest eigenvector).
  Vec3 m = Vec3::Zero();
  int cnt = 0;
  for (int j = 0; j < nc; j++) {
    const Vec3 &p = xyz_[idx[j]];
    if (std::fabs(bn.dot(p) + bd) < PlaneTol(p.z())) {
      m += p;
      cnt++;
    }
  }
  m /= static_cast<float>(cnt);
  Mat3 C = Mat3::Zero();
  for (int j = 0; j < nc; j++) {
    const Vec3 &p = xyz_[idx[j]];
    if (std::fabs(bn.dot(p) + bd) < PlaneTol(p.z())) {
      const Vec3 e = p - m;
      C += e * e.transpose();
    }
  }
  Eigen::SelfAdjointEigenSolver<Mat3> es(C);
  Vec3 n = es.eigenvectors().col(0);
  if (n.dot(bn) < 0) n = -n;
  const float d = -n.dot(m);
  if (!floor_known_ || cnt >= floor_inliers_ * 0.8f) {
    // A known floor moves only slowly (it is the same floor).
    if (floor_known_) {
      n = (0.7f * up_ + 0.3f * n).normalized();
      floor_d_ = 0.7f * floor_d_ + 0.3f * d;
    } else {
      floor_d_ = d;
    }
    up_ = n;
    floor_known_ = true;
    floor_inliers_ = cnt;
  }
}

void Scene::Label() {
  const int n = ww_ * wh_;
  for (int i = 0; i < n; i++) {
    const float zm = z_[i];
    uint8_t l = kPxInvalid;
    if (zm > max_range_) {
      l = kPxBackground;  // too far to be anyone in the volume
    } else if (zm > 0) {
      const float hgt = Height(xyz_[i]);
      if (floor_known_ && hgt < FloorTol(zm))
        l = kPxFloor;
      else if (floor_known_ && hgt > kCeiling)
        l = kPxBackground;
      else if (bg_[i] > 0 && zm > bg_[i] - BackgroundTol(zm))
        l = kPxBackground;
      else
        l = kPxForeground;
    }
    label_[i] = l;
  }
}

// Foreground points binned on the floor (plan view); 8-connected cells are
// one region. A standing person is a compact column; two people apart by
// more than a cell are two regions.
void Scene::PlanRegions() {
  // Plan axes: forward = the optical axis on the floor.
  Vec3 f = Vec3(0, 0, 1) - up_.z() * up_;
  if (f.norm() < 1e-3f) f = Vec3(0, 0, 1);
  fwd_ = f.normalized();
  lat_ = up_.cross(fwd_);
  const int nc = pw_ * ph_;
  std::fill(cell_count_.begin(), cell_count_.begin() + nc, 0);
  const int n = ww_ * wh_;
  for (int i = 0; i < n; i++) {
    pix_cell_[i] = -1;
    pix_region_[i] = -1;
    if (label_[i] != kPxForeground) continue;
    const Vec3 &p = xyz_[i];
    // in float first: a finite point 1e30 m away overflows an int
    const float fcx = std::floor(p.dot(lat_) / cell_) + pw_ / 2;
    const float fcy = std::floor(p.dot(fwd_) / cell_);
    if (!(fcx >= 0 && fcx < pw_ && fcy >= 0 && fcy < ph_)) continue;
    const int cx = static_cast<int>(fcx), cy = static_cast<int>(fcy);
    const int c = cy * pw_ + cx;
    pix_cell_[i] = static_cast<int16_t>(c);
    if (cell_count_[c] < 65535) cell_count_[c]++;
  }
  for (int c = 0; c < nc; c++) uf_[c] = c;
  for (int y = 0; y < ph_; y++)
    for (int x = 0; x < pw_; x++) {
      const int c = y * pw_ + x;
      if (!cell_count_[c]) continue;
      if (x > 0 && cell_count_[c - 1]) Union(uf_, c, c - 1);
      if (y > 0) {
        if (cell_count_[c - pw_]) Union(uf_, c, c - pw_);
        if (x > 0 && cell_count_[c - pw_ - 1]) Union(uf_, c, c - pw_ - 1);
        if (x + 1 < pw_ && cell_count_[c - pw_ + 1])
          Union(uf_, c, c - pw_ + 1);
      }
    }
  // Regions: the largest roots, up to kMaxRegions.
  nreg_ = 0;
  for (int c = 0; c < nc; c++) cell_label_[c] = -1;
  struct Acc {
    int root, npix;
    Vec3 sum;
    float top, bottom, a0, a1, b0, b1;
    bool border;
  };
  Acc acc[64];
  int nacc = 0;
  for (int i = 0; i < n; i++) {
    const int c = pix_cell_[i];
    if (c < 0) continue;
    const int r = Find(uf_, c);
    int k = 0;
    while (k < nacc && acc[k].root != r) k++;
    if (k == nacc) {
      if (nacc == 64) continue;  // more fragments than people: noise
      acc[k].root = r;
      acc[k].npix = 0;
      acc[k].sum = Vec3::Zero();
      acc[k].top = -1e9f;
      acc[k].bottom = 1e9f;
      acc[k].a0 = acc[k].b0 = 1e9f;
      acc[k].a1 = acc[k].b1 = -1e9f;
      acc[k].border = false;
      nacc++;
    }
    Acc &a = acc[k];
    const Vec3 &p = xyz_[i];
    const float hgt = Height(p);
    const float pa = p.dot(lat_), pb = p.dot(fwd_);
    a.npix++;
    a.sum += p;
    a.top = std::max(a.top, hgt);
    a.bottom = std::min(a.bottom, hgt);
    a.a0 = std::min(a.a0, pa);
    a.a1 = std::max(a.a1, pa);
    a.b0 = std::min(a.b0, pb);
    a.b1 = std::max(a.b1, pb);
    const int x = i % ww_, y = i / ww_;
    if (x == 0 || y == 0 || x == ww_ - 1 || y == wh_ - 1) a.border = true;
  }
  // Keep the biggest.
  for (int pass = 0; pass < kMaxRegions; pass++) {
    int bi = -1;
    for (int k = 0; k < nacc; k++)
      if (acc[k].npix >= min_region_px_ / 4 &&
          (bi < 0 || acc[k].npix > acc[bi].npix))
        bi = k;
    if (bi < 0) break;
    Acc &a = acc[bi];
    Region &g = reg_[nreg_];
    g.id = a.root;
    g.npix = a.npix;
    g.centroid = a.sum / static_cast<float>(a.npix);
    g.top_m = a.top;
    g.bottom_m = a.bottom;
    g.extent_m = std::max(a.a1 - a.a0, a.b1 - a.b0);
    g.plan[0] = g.centroid.dot(lat_);
    g.plan[1] = g.centroid.dot(fwd_);
    g.border = a.border;
    g.person = a.npix >= min_region_px_ && g.extent_m < 1.6f &&
               g.top_m > 0.7f && g.top_m < 2.5f &&
               (!floor_known_ || g.bottom_m < 0.5f);
    cell_label_[a.root] = static_cast<int16_t>(nreg_);
    nreg_++;
    a.npix = -1;  // taken
  }
  for (int i = 0; i < n; i++) {
    const int c = pix_cell_[i];
    if (c < 0) continue;
    pix_region_[i] = static_cast<int8_t>(cell_label_[Find(uf_, c)]);
  }
}

bool Scene::Prepare(const camera_frame &f) {
  if (!f.depth || f.k.width <= 0 || f.k.height <= 0) return false;
  const int st = std::max(1, (f.k.width + work_w_ / 2) / work_w_);
  if (f.k.width / st > max_ww_ || f.k.height / st > max_wh_) return false;
  if (f.k.width != in_w_ || f.k.height != in_h_) {
    // A new image size: the learned room no longer lines up.
    in_w_ = f.k.width;
    in_h_ = f.k.height;
    Reset();
  }
  WorkingImage(f);
  if (!floor_known_ || frames_ % 30 == 0) FitFloor();
  Label();
  PlanRegions();
  frames_++;
  return true;
}

void Scene::LearnBackground() {
  const int n = ww_ * wh_;
  for (int i = 0; i < n; i++) {
    const float zm = z_[i];
    if (zm <= 0) continue;
    const int r = pix_region_[i];
    const bool person = r >= 0 && reg_[r].person;
    if (person || actor_[i]) {
      still_[i] = 0;
      last_z_[i] = zm;
      continue;
    }
    const float tol = BackgroundTol(zm);
    float &b = bg_[i];
    if (b <= 0 || zm > b + tol) {
      b = zm;  // the room, or a farther surface revealed
      still_[i] = 0;
    } else if (zm > b - tol) {
      b += 0.05f * (zm - b);
      still_[i] = 0;
    } else {
      // Nearer than the room and not a person: a thing put down. Once it
      // stays put long enough it is part of the room.
      if (std::fabs(zm - last_z_[i]) < tol) {
        if (++still_[i] > kAbsorbFrames) {
          b = zm;
          still_[i] = 0;
        }
      } else {
        still_[i] = 0;
      }
    }
    last_z_[i] = zm;
  }
}

// Two-pass chamfer distance to the actor's silhouette, in pixels, computed
// inside the silhouette's bounding box grown by kDtMargin; beyond it the
// distance is at least the margin (the fit only looks near the body).
void Scene::DistanceTransform() {
  const int W = ww_, H = wh_;
  const float far = static_cast<float>(kDtMargin);
  if (box_[0] > box_[2]) {  // no silhouette
    std::fill(dt_.begin(), dt_.begin() + W * H, 1e6f);
    return;
  }
  const int x0 = std::max(0, box_[0] - kDtMargin), y0 = std::max(0, box_[1] - kDtMargin);
  const int x1 = std::min(W - 1, box_[2] + kDtMargin), y1 = std::min(H - 1, box_[3] + kDtMargin);
  for (int y = 0; y < H; y++) {
    const bool rowin = y >= y0 && y <= y1;
    for (int x = 0; x < W; x++) {
      const int i = y * W + x;
      dt_[i] = rowin && x >= x0 && x <= x1 ? (actor_[i] ? 0.0f : far) : far;
    }
  }
  for (int y = y0; y <= y1; y++)
    for (int x = x0; x <= x1; x++) {
      float &d = dt_[y * W + x];
      if (x > x0) d = std::min(d, dt_[y * W + x - 1] + 1.0f);
      if (y > y0) {
        d = std::min(d, dt_[(y - 1) * W + x] + 1.0f);
        if (x > x0) d = std::min(d, dt_[(y - 1) * W + x - 1] + 1.4f);
        if (x < x1) d = std::min(d, dt_[(y - 1) * W + x + 1] + 1.4f);
      }
    }
  for (int y = y1; y >= y0; y--)
    for (int x = x1; x >= x0; x--) {
      float &d = dt_[y * W + x];
      if (x < x1) d = std::min(d, dt_[y * W + x + 1] + 1.0f);
      if (y < y1) {
        d = std::min(d, dt_[(y + 1) * W + x] + 1.0f);
        if (x < x1) d = std::min(d, dt_[(y + 1) * W + x + 1] + 1.4f);
        if (x > x0) d = std::min(d, dt_[(y + 1) * W + x - 1] + 1.4f);
      }
    }
}

void Scene::Commit(int actor_region, const Vec3 *actor_points,
                   int nactor_points) {
  (void)actor_points;
  (void)nactor_points;
  const int n = ww_ * wh_;
  box_[0] = box_[1] = 1 << 20;
  box_[2] = box_[3] = -1;
  nactor_ = 0;
  for (int i = 0; i < n; i++) {
    actor_[i] = actor_region >= 0 && pix_region_[i] == actor_region &&
                label_[i] == kPxForeground;
    if (!actor_[i]) continue;
    const int x = i % ww_, y = i / ww_;
    box_[0] = std::min(box_[0], x);
    box_[1] = std::min(box_[1], y);
    box_[2] = std::max(box_[2], x);
    box_[3] = std::max(box_[3], y);
    actor_list_[nactor_++] = i;
  }
  LearnBackground();
  DistanceTransform();
}

}  // namespace track
}  // namespace mocap
