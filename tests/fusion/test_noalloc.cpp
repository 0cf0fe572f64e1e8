// test_noalloc.cpp - fusion_step makes zero heap allocations per frameset:
// scoring, calibration, normals and selection, and the face test, whose
// OpenCV allocations come from its arena (fusion/arena.h). malloc, calloc,
// realloc and posix_memalign are interposed in this program (which catches
// calls from shared libraries too), armed after a warm-up; fusion runs on
// the simulator's framesets with face detection off (static and moving
// calibration, the smoother) and on (640x480, the real cascades: the arena
// must never overflow to the heap either).
#include <dlfcn.h>
#include <malloc.h>

#include <atomic>
#include <cstring>

#include "drivers/sim/sim.h"
#include "fusion/fusion.h"
#include "tests/harness.h"

#include "tests/alloc_counter.h"

// Camera-framesets used as side or back views while counting: the paths
// all_views adds must run for the count to mean anything.
static long g_other_views = 0;
static fusion_arena_stats g_arena;  // of the last run with face detection

static long Run(const char *fopts_calib, int face, int frames, int colour,
                int width = 320, int lookahead = 0) {
  sim_options so;
  sim_options_default(&so);
  so.width = width;
  so.height = width * 3 / 4;
  so.render_colour = colour;
  const char *build = getenv("BUILD");
  snprintf(so.face_image, sizeof(so.face_image), "%s/share/face.ppm",
           build ? build : "build");
  char err[256], why[256];
  sim *sm = sim_create(&so, err, sizeof(err));
  if (!sm) {
    printf("# %s\n", err);
    return -1;
  }
  fusion_config fc;
  fusion_config_default(&fc, 4, 20);
  fusion_config_set(&fc, "calibration", fopts_calib, why, sizeof(why));
  fc.face_detection = face;
  fc.blend = 1;
  fc.hysteresis = 0.3f;
  fc.smoothing = 0.3f;
  fc.coherence = 0.6f;      // every selection path the shipped config runs
  fc.relative_filter = 1;
  fc.blend_margin = 1.0f;
  fc.all_views = 1;         // side and back views
  if (lookahead) {          // the recording profile: the fixed-lag smoother
    fc.smooth_lookahead = lookahead;
    fc.smoothing = 0.0f;
  }
  fusion *fu = fusion_create(&fc, err, sizeof(err));
  if (!fu) {
    printf("# %s\n", err);
    sim_destroy(sm);
    return -1;
  }
  frameset *fs = new frameset();
  skeleton truth;
  pose p;
  for (int c = 0; c < 4; c++) {
    sim_extrinsics(sm, c, &p);
    if (c == 0 || std::strcmp(fopts_calib, "moving")) fusion_set_extrinsics(fu, c, &p);
  }
  unified_skeleton u;
  for (int i = 0; i < 60; i++) {  // warm-up: learning the bones, first solves
    sim_next(sm, fs, &truth);
    fusion_step(fu, fs, &u);
  }
  long total = 0;
  for (int i = 0; i < frames; i++) {
    sim_next(sm, fs, &truth);  // the simulator is not under test
    g_allocs = 0;
    g_armed = 1;
    fusion_step(fu, fs, &u);
    g_armed = 0;
    total += g_allocs;
    for (int c = 0; c < 4; c++) {
      struct fusion_camera_report r;
      if (fusion_camera_report(fu, c, &r) == 0 && r.view >= FUSION_VIEW_SIDE)
        g_other_views++;
    }
  }
  delete fs;
  if (face) fusion_face_arena(fu, &g_arena);
  fusion_destroy(fu);
  sim_destroy(sm);
  return total;
}

int main() {
#if defined(__SANITIZE_ADDRESS__)
  test_skip("ASan replaces malloc: the allocation counter cannot interpose");
#endif
  // The hook must see the allocations it is meant to see.
  g_allocs = 0;
  g_armed = 1;
  void *volatile probe = malloc(16);
  g_armed = 0;
  free(probe);
  CHECK(g_allocs == 1, "the malloc hook counts (%ld)", g_allocs.load());
  long a = Run("static", 0, 1000, 0);
  CHECK(g_other_views > 100, "the side and back views ran while counted "
        "(%ld camera-framesets)", g_other_views);
  CHECK(a == 0, "static calibration: 0 heap allocations in 1000 framesets (%ld)", a);
  long b = Run("moving", 0, 1000, 0);
  CHECK(b == 0, "moving calibration (per-frame solves): 0 allocations in 1000 "
        "framesets (%ld)", b);
  long d = Run("static", 0, 1000, 0, 320, 4);
  CHECK(d == 0, "the fixed-lag smoother (smooth_lookahead = 4): 0 allocations "
        "in 1000 framesets (%ld)", d);
  // 640x480, where the face test finds faces (the budgeted ROI search).
  long c = Run("static", 1, 600, 1, 640);
  CHECK(c == 0 && g_arena.allocs > 0 && g_arena.overflows == 0,
        "face detection (OpenCV detectMultiScale, ROI test, budget of 4 "
        "cascade runs, 640x480): 0 heap allocations in 600 framesets (%ld); "
        "its arena served %ld blocks, high water %zu of %zu bytes, %ld "
        "overflows", c, g_arena.allocs, g_arena.high, g_arena.bytes,
        g_arena.overflows);
  return test_done();
}
