// test_tracker_input.cpp - bad depth into the tracker (tracker/tracker.h):
// all-zero, all-far (8 m), random, constant and hole-riddled (90 % zeros)
// depth, 30 frames each, at 640x480 (Kinect v1), 512x424 (Kinect v2) and
// 640x576 (Azure Kinect NFOV), each with its sensor's intrinsics, into a
// fresh tracker: every frame gives a skeleton (the configured layout, the
// body's convention) with every joint NOT_TRACKED and confidence 0, the
// report says SEARCHING, nothing crashes, and tracker_step() makes zero
// heap allocations (malloc, calloc, realloc and posix_memalign interposed
// in this program, which sees calls from shared libraries and operator new
// too; armed only around the steps). Then sizes and intrinsics beyond the
// bounds (0, negative, 2000 px, NaN focal lengths) and a frame without
// depth: refused (-EINVAL) or NOT_TRACKED, no crash, no allocation. A
// positive control shows the counter counts and that the tracker does
// track a person from the simulator's depth through the same calls.
#include <malloc.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "drivers/sim/sim.h"
#include "tests/harness.h"
#include "tracker/tracker.h"

#include "tests/alloc_counter.h"

namespace {

uint64_t g_rng;

uint32_t Next() {
  g_rng ^= g_rng << 13;
  g_rng ^= g_rng >> 7;
  g_rng ^= g_rng << 17;
  return static_cast<uint32_t>(g_rng >> 16);
}

struct Size {
  const char *name;
  int w, h;
  float fx, fy;
};

const Size kSizes[] = {
    {"640x480 (Kinect v1)", 640, 480, 525.0f, 525.0f},
    {"512x424 (Kinect v2)", 512, 424, 365.0f, 365.0f},
    {"640x576 (Azure Kinect NFOV)", 640, 576, 504.0f, 504.0f},
};

enum Pattern { kZero, kFar, kRandom, kConstant, kHoles, kPatterns };
const char *const kPatternName[] = {"all-zero", "all-far (8000 mm)",
                                    "random", "constant (2000 mm)",
                                    "hole-riddled (90 % zeros)"};

void Fill(Pattern p, std::vector<uint16_t> *d) {
  for (uint16_t &v : *d) {
    switch (p) {
      case kZero: v = 0; break;
      case kFar: v = 8000; break;
      case kRandom: v = static_cast<uint16_t>(Next() % 8001); break;
      case kConstant: v = 2000; break;
      default:
        v = Next() % 10 ? 0 : static_cast<uint16_t>(400 + Next() % 7600);
        break;
    }
  }
}

// Every joint NOT_TRACKED, the tracker's marks, no confidence.
bool NotTracked(const skeleton &s, int layout) {
  if (s.layout != layout || s.convention != SKELETON_BODY ||
      s.confidence != 0.0f)
    return false;
  for (int j = 0; j < SKELETON_MAX_JOINTS; j++)
    if (s.joint[j].state != JOINT_NOT_TRACKED) return false;
  return true;
}

}  // namespace

int main() {
#if defined(__SANITIZE_ADDRESS__)
  test_skip("ASan replaces malloc: the counter cannot interpose it");
#endif
  g_rng = test_seed() | 1;
  tracker_config tc;
  tracker_config_default(&tc, 20);
  char err[256];

  // Positive control: the counter counts.
  g_armed = 1;
  void *volatile p = std::malloc(24);
  g_armed = 0;
  std::free(p);
  CHECK(g_allocs == 1, "positive control: one malloc counted");
  g_allocs = 0;

  for (const Size &sz : kSizes) {
    std::vector<uint16_t> depth(static_cast<size_t>(sz.w) * sz.h);
    std::vector<uint8_t> colour(depth.size() * 3);
    for (uint8_t &c : colour) c = static_cast<uint8_t>(Next());
    for (int pat = 0; pat < kPatterns; pat++) {
      tracker *t = tracker_create(&tc, err, sizeof(err));
      if (!CHECK(t != nullptr, "tracker (%s)", t ? "ok" : err)) continue;
      camera_frame f{};
      f.k.fx = sz.fx;
      f.k.fy = sz.fy;
      f.k.cx = (sz.w - 1) * 0.5f;
      f.k.cy = (sz.h - 1) * 0.5f;
      f.k.width = sz.w;
      f.k.height = sz.h;
      f.depth = depth.data();
      f.colour = pat % 2 ? colour.data() : nullptr;
      int bad = 0, searching = 0, rcs = 0;
      long allocs = 0;
      for (int i = 0; i < 30; i++) {
        Fill(static_cast<Pattern>(pat), &depth);
        skeleton out;
        tracker_report rep;
        std::memset(&out, 0x5a, sizeof(out));
        const long before = g_allocs;
        g_armed = 1;
        const int rc = tracker_step(t, &f, &out, &rep);
        g_armed = 0;
        allocs += g_allocs - before;
        rcs += rc != 0;
        bad += !NotTracked(out, 20);
        searching += rep.state == TRACKER_SEARCHING;
      }
      CHECK(bad == 0 && searching == 30 && rcs == 0,
            "%s, %s depth: 30 frames, every joint NOT_TRACKED in every "
            "one (%d not), SEARCHING in %d, returned 0", sz.name,
            kPatternName[pat], bad, searching);
      CHECK(allocs == 0, "... and no heap allocation (%ld)", allocs);
      tracker_destroy(t);
    }
  }

  // Sizes and intrinsics beyond the bounds, no depth: refused, no crash.
  {
    static uint16_t big[TRACKER_MAX_WIDTH * TRACKER_MAX_HEIGHT];
    tracker *t = tracker_create(&tc, err, sizeof(err));
    struct Case {
      const char *what;
      int w, h;
      float fx;
      bool depth;
      bool refused;  // must return -EINVAL
    } cases[] = {
        {"width 0", 0, 480, 525, true, true},
        {"height -5", 640, -5, 525, true, true},
        {"2000 x 10 (beyond 1024)", 2000, 10, 525, true, true},
        {"10 x 1025", 10, 1025, 525, true, true},
        {"no depth", 640, 480, 525, false, true},
        {"fx NaN", 640, 480, NAN, true, true},
        {"fx 0", 640, 480, 0.0f, true, true},
        {"fx -525", 640, 480, -525.0f, true, true},
        {"fx 1e30", 640, 480, 1e30f, true, true},
        {"1024 x 1024 random", 1024, 1024, 525, true, false},
        {"1 x 1", 1, 1, 525, true, false},
    };
    for (uint16_t &v : big) v = static_cast<uint16_t>(Next() % 9000);
    for (const Case &c : cases) {
      camera_frame f{};
      f.k.fx = c.fx;
      f.k.fy = 525.0f;
      f.k.cx = 319.5f;
      f.k.cy = 239.5f;
      f.k.width = c.w;
      f.k.height = c.h;
      f.depth = c.depth ? big : nullptr;
      skeleton out;
      tracker_report rep;
      int bad = 0, rcs = 0;
      const long before = g_allocs;
      for (int i = 0; i < 5; i++) {
        g_armed = 1;
        const int rc = t ? tracker_step(t, &f, &out, &rep) : -1;
        g_armed = 0;
        rcs += c.refused ? rc != -EINVAL : rc != 0;
        bad += !NotTracked(out, 20) || rep.state != TRACKER_SEARCHING;
      }
      CHECK(t && rcs == 0 && bad == 0 && g_allocs == before,
            "%s: %s, every joint NOT_TRACKED, no allocation", c.what,
            c.refused ? "refused (-EINVAL)" : "taken (0)");
    }
    tracker_destroy(t);
  }

  // The same calls track a person from the simulator's depth.
  {
    sim_options so;
    sim_options_default(&so);
    char why[64];
    sim_options_set(&so, "sensor_skeleton", "no", why, sizeof(why));
    sim_options_set(&so, "cameras", "1", why, sizeof(why));
    sim *sm = sim_create(&so, err, sizeof(err));
    tracker *t = tracker_create(&tc, err, sizeof(err));
    static frameset fs;
    skeleton truth, out;
    tracker_report rep;
    int tracked = 0;
    long before = g_allocs;
    // (the acquisition spreads its fits over the first 15 frames)
    for (int i = 0; sm && t && i < 45; i++) {
      sim_next(sm, &fs, &truth);
      g_armed = 1;
      tracker_step(t, &fs.cam[0], &out, &rep);
      g_armed = 0;
      int n = 0;
      for (int j = 0; j < out.layout; j++) n += out.joint[j].state == JOINT_TRACKED;
      tracked += n >= 10;
    }
    CHECK(tracked >= 25 && rep.state == TRACKER_TRACKING,
          "control: a person in the simulator's depth is tracked (%d of "
          "45 frames)", tracked);
    CHECK(g_allocs == before, "... with no allocation either (%ld)",
          g_allocs - before);
    tracker_destroy(t);
    sim_destroy(sm);
  }
  return test_done();
}
