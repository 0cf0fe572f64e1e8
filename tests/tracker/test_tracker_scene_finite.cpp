// test_tracker_scene_finite.cpp - intrinsics the tracker accepts (finite,
// fx and fy positive, under 10^5) can still unproject a depth pixel to an
// infinity or a NaN (fx = 1e-30: x = (u - cx) z / fx overflows) or to a
// finite point 1e33 m away; the plan view rounds points to int cells and
// callers round projections to int pixels, which for such values is
// undefined (clang's UBSan: tracker/scene.cpp, the fuzz target's find).
// Through tracker/scene.h (internal): after Prepare() on such a frame,
// every pixel that has depth has a finite point; Project() of a point far
// outside the view, or of a NaN, says "not in view"; and a sane frame
// still has its points (the check is not "drop everything").
#include <cmath>
#include <cstdint>
#include <vector>

#include "tests/harness.h"
#include "tracker/scene.h"

using mocap::track::Scene;
using mocap::track::Vec3;

namespace {

// A wall at 3 m with a box at 2 m in front of it: depth everywhere.
void Fill(std::vector<uint16_t> *d, int w, int h) {
  for (int v = 0; v < h; v++)
    for (int u = 0; u < w; u++)
      (*d)[static_cast<size_t>(v) * w + u] =
          (u > w / 3 && u < 2 * w / 3 && v > h / 4) ? 2000 : 3000;
}

// Pixels with depth, and those of them whose point is not finite.
void Count(const Scene &sc, int *depth_px, int *bad) {
  *depth_px = *bad = 0;
  for (int i = 0; i < sc.w() * sc.h(); i++) {
    if (!(sc.z(i) > 0)) continue;
    (*depth_px)++;
    if (!sc.xyz(i).allFinite()) (*bad)++;
  }
}

// A w x h frame of `depth` with focal length fx (= fy), centred.
camera_frame Frame(float fx, int w, int h, const std::vector<uint16_t> &depth) {
  camera_frame f{};
  f.k.fx = f.k.fy = fx;
  f.k.cx = 0.5f * w;
  f.k.cy = 0.5f * h;
  f.k.width = w;
  f.k.height = h;
  f.depth = depth.data();
  return f;
}

}  // namespace

int main() {
  const int w = 160, h = 120;
  std::vector<uint16_t> depth(static_cast<size_t>(w) * h);
  Fill(&depth, w, h);
  const float fxs[] = {1e-30f, 1e-44f /* denormal */, 1e-20f};
  for (float fx : fxs) {
    Scene sc;
    if (!CHECK(sc.Init(w, h, 160, 6.0f, 60), "scene Init")) break;
    const camera_frame f = Frame(fx, w, h, depth);
    // three frames: the floor fit and the background model run too
    for (int k = 0; k < 3; k++) sc.Prepare(f);
    int n = 0, bad = 0;
    Count(sc, &n, &bad);
    CHECK(bad == 0, "fx %g: %d of %d pixels with depth have a non-finite "
          "point (want 0)", fx, bad, n);
  }

  Scene sc;
  if (CHECK(sc.Init(w, h, 160, 6.0f, 60), "scene Init")) {
    const camera_frame f = Frame(140.0f, w, h, depth);
    for (int k = 0; k < 3; k++) sc.Prepare(f);
    int n = 0, bad = 0;
    Count(sc, &n, &bad);
    CHECK(n == w * h && bad == 0,
          "fx 140 (sane): %d of %d pixels have depth and a finite point, "
          "%d non-finite", n, w * h, bad);
    float u = 0, v = 0;
    bool in = sc.Project(Vec3(0.1f, 0.2f, 2.0f), &u, &v);
    CHECK(in && u > 0 && u < w && v > 0 && v < h,
          "a point in front projects into the image: (%.1f, %.1f)", u, v);
    in = sc.Project(Vec3(1e9f, 0.0f, 1.0f), &u, &v);
    CHECK(!in, "a point 1e9 m aside is not in view (u %g: no int holds it)",
          u);
    in = sc.Project(Vec3(NAN, 0.0f, 1.0f), &u, &v);
    CHECK(!in, "a NaN point is not in view");
  }
  return test_done();
}
