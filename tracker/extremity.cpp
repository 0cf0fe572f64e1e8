// extremity.cpp - see extremity.h.
#include "extremity.h"

#include <algorithm>
#include <cmath>

namespace mocap {
namespace track {
namespace {

constexpr float kInf = 1e9f;
constexpr float kMinGeo = 0.30f;   // an end is this far from the torso

}  // namespace

void Extremities::Init(int max_pixels) {
  dist_.assign(static_cast<size_t>(max_pixels), kInf);
  heap_.assign(static_cast<size_t>(max_pixels), 0);
  pos_.assign(static_cast<size_t>(max_pixels), -1);
}

void Extremities::Up(int s) {
  while (s > 0) {
    const int p = (s - 1) / 2;
    if (dist_[heap_[p]] <= dist_[heap_[s]]) break;
    std::swap(heap_[p], heap_[s]);
    pos_[heap_[p]] = p;
    pos_[heap_[s]] = s;
    s = p;
  }
}

void Extremities::Down(int s) {
  for (;;) {
    const int l = 2 * s + 1, r = l + 1;
    int m = s;
    if (l < nheap_ && dist_[heap_[l]] < dist_[heap_[m]]) m = l;
    if (r < nheap_ && dist_[heap_[r]] < dist_[heap_[m]]) m = r;
    if (m == s) break;
    std::swap(heap_[m], heap_[s]);
    pos_[heap_[m]] = m;
    pos_[heap_[s]] = s;
    s = m;
  }
}

void Extremities::Push(int i) {
  if (pos_[i] >= 0) {
    Up(pos_[i]);
    return;
  }
  heap_[nheap_] = i;
  pos_[i] = nheap_;
  Up(nheap_++);
}

int Extremities::Pop() {
  const int top = heap_[0];
  pos_[top] = -1;
  if (--nheap_ > 0) {
    heap_[0] = heap_[nheap_];
    pos_[heap_[0]] = 0;
    Down(0);
  }
  return top;
}

// Dijkstra from `src` (distance 0), lowering only distances that shrink:
// run once per new source, it keeps the distance to the nearest source.
void Extremities::Relax(const Scene &sc, int src) {
  const int W = sc.w(), H = sc.h();
  dist_[src] = 0;
  nheap_ = 0;
  Push(src);
  while (nheap_) {
    const int i = Pop();
    const int x = i % W, y = i / W;
    const Vec3 &p = sc.xyz(i);
    const float zi = sc.z(i);
    // Depth jumps cut the surface: beyond a few pixel widths, another part.
    const float jump = std::max(0.05f, 3.0f * zi / sc.fx());
    for (int dy = -1; dy <= 1; dy++)
      for (int dx = -1; dx <= 1; dx++) {
        if (!dx && !dy) continue;
        const int xx = x + dx, yy = y + dy;
        if (xx < 0 || yy < 0 || xx >= W || yy >= H) continue;
        const int j = yy * W + xx;
        if (!sc.actor(j)) continue;
        if (std::fabs(sc.z(j) - zi) > jump) continue;
        const float d = dist_[i] + (sc.xyz(j) - p).norm();
        if (d < dist_[j]) {
          dist_[j] = d;
          Push(j);
        }
      }
  }
}

int Extremities::Find(const Scene &sc, const Vec3 &centre, Extremity *out) {
  const int na = sc.nactor();
  int src = -1;
  float best = kInf;
  for (int k = 0; k < na; k++) {
    const int i = sc.actor_pixel(k);
    dist_[i] = kInf;
    pos_[i] = -1;
    const float d = (sc.xyz(i) - centre).squaredNorm();
    if (d < best) {
      best = d;
      src = i;
    }
  }
  if (src < 0) return 0;
  Relax(sc, src);
  // The geodesic distance from the centre, kept for each end found.
  int ne = 0;
  for (; ne < kMaxExtremities; ne++) {
    int far = -1;
    float fd = kMinGeo;
    for (int k = 0; k < na; k++) {
      const int i = sc.actor_pixel(k);
      if (dist_[i] < kInf && dist_[i] > fd) {
        fd = dist_[i];
        far = i;
      }
    }
    if (far < 0) break;
    out[ne].p = sc.xyz(far);
    out[ne].geo_m = fd;
    out[ne].pixel = far;
    Relax(sc, far);
  }
  return ne;
}

}  // namespace track
}  // namespace mocap
