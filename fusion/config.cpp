// config.cpp - the [fusion] configuration: defaults, one key from its text,
// the check of the whole set (fusion.h's fusion_config_* entry points; the
// keys are documented in docs/fusion.md and etc/mocapd.conf).
#include <cerrno>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstring>

#include "../util/num.h"
#include "config.h"
#include "fusion.h"
#include "guard.h"
#include "smooth.h"

using namespace mocap;

namespace {

void ConfigDefault(fusion_config *c, int ncameras, int layout) {
  std::memset(c, 0, sizeof(*c));
  c->ncameras = ncameras;
  c->layout = layout;
  c->sigma = 1.2f;
  c->rho = 2.0f;
  c->still_m = 0.005f;
  c->occlusion_m = 0.10f;
  c->learn_frames = 30;
  c->face_detection = 1;
  std::snprintf(c->cascade_dir, sizeof(c->cascade_dir), "%s",
                "/usr/share/opencv4/haarcascades");
  c->face_lookahead = 0;
  c->face_gap_max = 8;
  c->calibration = FUSION_CALIB_STATIC;
  c->reference_camera = 0;
  c->normals = 1;
  c->hysteresis = 0.0f;
  c->blend = 0;
  c->smoothing = 0.0f;
  c->coherence = 0.0f;
  c->relative_filter = 0;
  c->all_views = 0;
  c->smooth_lookahead = 0;
  c->normal_radius_m = 0.15f;
  c->face_rotate = 1;
  c->face_budget = 4;
  c->inferred_bones = 1;
  c->blend_margin = 0.5f;
  c->calib_min_score = 2.0f;
  c->timing = 0;
  c->face_keep_deg = 70.0f;
  c->face_arena_kb = 512;
  c->align = 1;
  c->align_max_ms = 20.0f;
  c->noise_weights = 0;
}

// Numbers: util/num.h, the one parser.
// The range is checked on the float the value becomes: 0.95 is within
// [0, 0.95f] although 0.95 > (double)0.95f.
bool ParseFloat(const char *v, float lo, float hi, float *out) {
  double d;
  if (num_double(v, -HUGE_VAL, HUGE_VAL, &d) < 0) return false;
  const float f = static_cast<float>(d);
  if (!(f >= lo && f <= hi)) return false;
  *out = f;
  return true;
}

bool ParseInt(const char *v, long lo, long hi, int *out) {
  int64_t l;
  if (num_int(v, lo, hi, &l) < 0) return false;
  *out = static_cast<int>(l);
  return true;
}

int Bad(char *why, size_t n, const char *key, const char *value,
        const char *expected) {
  (void)key;
  (void)value;
  std::snprintf(why, n, "%s", expected);
  return -EINVAL;
}

int ConfigSet(fusion_config *c, const char *key, const char *value, char *why,
              size_t whylen) {
  struct FloatKey {
    const char *name;
    float *dst;
    float lo, hi;
    const char *expect;
  };
  const FloatKey fkeys[] = {
      {"sigma", &c->sigma, 1.0f, 10.0f, "a number from 1 to 10 (paper: 1.2)"},
      {"rho", &c->rho, 1.0f, 20.0f, "a number from 1 to 20 (paper: 2.0)"},
      {"still_m", &c->still_m, 0.0f, 0.5f, "metres per frame, 0 to 0.5"},
      {"occlusion_m", &c->occlusion_m, 0.0f, 2.0f, "metres, 0 to 2"},
      {"hysteresis", &c->hysteresis, 0.0f, 5.0f, "a score margin, 0 to 5"},
      {"smoothing", &c->smoothing, 0.0f, 0.95f, "0 (off) to 0.95"},
      {"normal_radius_m", &c->normal_radius_m, 0.02f, 0.5f,
       "metres, 0.02 to 0.5"},
      {"blend_margin", &c->blend_margin, 0.01f, 5.0f, "a score margin, 0.01 to 5"},
      {"calib_min_score", &c->calib_min_score, 0.0f, 4.0f,
       "an Eq. 1 score, 0 to 4 (paper: 2)"},
      {"face_keep_deg", &c->face_keep_deg, 0.0f, 90.0f, "degrees, 0 to 90"},
      {"coherence", &c->coherence, 0.0f, 5.0f, "a score margin, 0 (off) to 5"},
      {"align_max_ms", &c->align_max_ms, 0.0f, 50.0f, "milliseconds, 0 to 50"},
  };
  for (const FloatKey &k : fkeys) {
    if (std::strcmp(key, k.name)) continue;
    if (!ParseFloat(value, k.lo, k.hi, k.dst))
      return Bad(why, whylen, key, value, k.expect);
    return 0;
  }
  struct IntKey {
    const char *name;
    int *dst;
    long lo, hi;
    const char *expect;
  };
  const IntKey ikeys[] = {
      {"learn_frames", &c->learn_frames, 1, 10000, "framesets, 1 to 10000"},
      {"face_detection", &c->face_detection, 0, 1, "0 or 1"},
      {"face_lookahead", &c->face_lookahead, 0, kMaxFaceLookahead,
       "framesets, 0 (live) to 8"},
      {"face_gap_max", &c->face_gap_max, 0, 300, "framesets, 0 to 300"},
      {"smooth_lookahead", &c->smooth_lookahead, 0, FixedLagSmoother::kMaxLag,
       "framesets, 0 (live: off) to 8"},
      {"reference_camera", &c->reference_camera, 0, MOCAP_MAX_CAMERAS - 1,
       "a camera id, 0 to 7"},
      {"normals", &c->normals, 0, 1, "0 or 1"},
      {"blend", &c->blend, 0, 1, "0 or 1"},
      {"relative_filter", &c->relative_filter, 0, 1, "0 or 1"},
      {"all_views", &c->all_views, 0, 1, "0 or 1"},
      {"face_rotate", &c->face_rotate, 0, 1, "0 or 1"},
      {"inferred_bones", &c->inferred_bones, 0, 1, "0 or 1"},
      {"face_budget", &c->face_budget, 3, 60,
       "cascade runs per frameset, 3 to 60"},
      {"timing", &c->timing, 0, 1, "0 or 1"},
      {"align", &c->align, 0, 1, "0 or 1"},
      {"noise_weights", &c->noise_weights, 0, 1, "0 or 1"},
      {"face_arena_kb", &c->face_arena_kb, 0, 65536,
       "KiB for the face test's OpenCV allocations, 0 (the heap) to 65536"},
  };
  for (const IntKey &k : ikeys) {
    if (std::strcmp(key, k.name)) continue;
    if (!ParseInt(value, k.lo, k.hi, k.dst))
      return Bad(why, whylen, key, value, k.expect);
    return 0;
  }
  if (!std::strcmp(key, "calibration")) {
    if (!std::strcmp(value, "fixed"))
      c->calibration = FUSION_CALIB_FIXED;
    else if (!std::strcmp(value, "static"))
      c->calibration = FUSION_CALIB_STATIC;
    else if (!std::strcmp(value, "moving"))
      c->calibration = FUSION_CALIB_MOVING;
    else
      return Bad(why, whylen, key, value, "fixed, static or moving");
    return 0;
  }
  if (!std::strcmp(key, "cascade_dir")) {
    size_t n = std::strlen(value);
    if (n == 0 || n >= sizeof(c->cascade_dir))
      return Bad(why, whylen, key, value, "a directory path of 1 to 255 bytes");
    std::memcpy(c->cascade_dir, value, n + 1);
    return 0;
  }
  if (!std::strcmp(key, "ideal_bones")) {
    // Comma-separated lengths in metres, in the layout's bone order
    // (model/skeleton.c), or "learn" to learn them from the first frames.
    if (!std::strcmp(value, "learn")) {
      c->have_ideal_bones = 0;
      return 0;
    }
    const skeleton_layout *lay = skeleton_layout_get(c->layout);
    int want = lay ? lay->nbones : SKELETON_MAX_BONES;
    double list[SKELETON_MAX_BONES];
    float tmp[SKELETON_MAX_BONES];
    int n = 0;
    if (num_list(value, 0.0, 2.0, list, SKELETON_MAX_BONES, &n) < 0) {
      char exp[96];
      std::snprintf(exp, sizeof(exp),
                    "%d comma-separated lengths in metres (0 to 2), or learn",
                    want);
      return Bad(why, whylen, key, value, exp);
    }
    for (int b = 0; b < n; b++) {
      if (!(list[b] > 0.0)) {
        char exp[96];
        std::snprintf(exp, sizeof(exp),
                      "%d comma-separated lengths in metres (0 to 2), or learn",
                      want);
        return Bad(why, whylen, key, value, exp);
      }
      tmp[b] = static_cast<float>(list[b]);
    }
    if (n != want) {
      char exp[96];
      std::snprintf(exp, sizeof(exp), "%d lengths (one per bone), got %d",
                    want, n);
      return Bad(why, whylen, key, value, exp);
    }
    std::memcpy(c->ideal_bones, tmp, sizeof(float) * n);
    c->have_ideal_bones = 1;
    return 0;
  }
  std::snprintf(why, whylen,
                "unknown [fusion] key \"%s\" (known: sigma, rho, still_m, "
                "occlusion_m, learn_frames, ideal_bones, face_detection, "
                "cascade_dir, face_lookahead, face_gap_max, face_rotate, "
                "face_budget, inferred_bones, "
                "face_keep_deg, calibration, reference_camera, "
                "calib_min_score, normals, normal_radius_m, hysteresis, "
                "blend, blend_margin, smoothing, coherence, relative_filter, all_views, "
                "smooth_lookahead, timing, face_arena_kb, align, align_max_ms, noise_weights)",
                key);
  return -ENOENT;
}

int ConfigCheck(const fusion_config *c, char *why, size_t whylen) {
  if (c->ncameras < 1 || c->ncameras > MOCAP_MAX_CAMERAS) {
    std::snprintf(why, whylen, "ncameras = %d: expected 1 to %d", c->ncameras,
                  MOCAP_MAX_CAMERAS);
    return -EINVAL;
  }
  if (!skeleton_layout_get(c->layout)) {
    std::snprintf(why, whylen, "layout = %d: expected 20 or 25", c->layout);
    return -EINVAL;
  }
  if (!(c->rho >= c->sigma)) {
    std::snprintf(why, whylen, "rho = %g below sigma = %g: expected rho >= sigma",
                  c->rho, c->sigma);
    return -EINVAL;
  }
  if (c->reference_camera < 0 || c->reference_camera >= c->ncameras) {
    std::snprintf(why, whylen,
                  "reference_camera = %d: expected a camera 0 to %d",
                  c->reference_camera, c->ncameras - 1);
    return -EINVAL;
  }
  if (c->calibration < FUSION_CALIB_FIXED || c->calibration > FUSION_CALIB_MOVING) {
    std::snprintf(why, whylen, "calibration = %d: expected fixed, static or moving",
                  c->calibration);
    return -EINVAL;
  }
  if (c->face_lookahead < 0 || c->face_lookahead > kMaxFaceLookahead) {
    std::snprintf(why, whylen, "face_lookahead = %d: expected 0 to %d",
                  c->face_lookahead, kMaxFaceLookahead);
    return -EINVAL;
  }
  if (c->smooth_lookahead < 0 || c->smooth_lookahead > FixedLagSmoother::kMaxLag) {
    std::snprintf(why, whylen, "smooth_lookahead = %d: expected 0 to %d",
                  c->smooth_lookahead, FixedLagSmoother::kMaxLag);
    return -EINVAL;
  }
  if (c->all_views && !c->blend) {
    std::snprintf(why, whylen,
                  "all_views = 1 with blend = 0: side and back views join "
                  "the blend; expected blend = 1 or all_views = 0");
    return -EINVAL;
  }
  if ((c->align != 0 && c->align != 1) ||
      (c->noise_weights != 0 && c->noise_weights != 1) ||
      !(c->align_max_ms >= 0.0f && c->align_max_ms <= 50.0f)) {
    std::snprintf(why, whylen,
                  "align = %d, align_max_ms = %g, noise_weights = %d: expected "
                  "0 or 1, 0 to 50 ms, 0 or 1", c->align, c->align_max_ms,
                  c->noise_weights);
    return -EINVAL;
  }
  if (c->learn_frames < 1) {
    std::snprintf(why, whylen, "learn_frames = %d: expected at least 1",
                  c->learn_frames);
    return -EINVAL;
  }
  if (c->have_ideal_bones) {
    const skeleton_layout *lay = skeleton_layout_get(c->layout);
    for (int b = 0; b < lay->nbones; b++) {
      if (!(c->ideal_bones[b] > 0.0f)) {
        std::snprintf(why, whylen,
                      "ideal_bones[%d] = %g: expected a length > 0 m", b,
                      c->ideal_bones[b]);
        return -EINVAL;
      }
    }
  }
  return 0;
}

// Every [fusion] key, and whether a running fusion object can take a new
// value (fusion_reconfigure): the scoring and selection parameters are read
// per frameset; the rest sized or loaded what fusion_create() allocated,
// or set the calibration's course.
struct DiffKey {
  const char *name;
  size_t off, size;
  bool live;
};
#define KEY(name, field, live) \
  { name, offsetof(fusion_config, field), sizeof(fusion_config::field), live }
const DiffKey kDiffKeys[] = {
    KEY("ncameras", ncameras, false),
    KEY("layout", layout, false),
    KEY("sigma", sigma, true),
    KEY("rho", rho, true),
    KEY("still_m", still_m, true),
    KEY("occlusion_m", occlusion_m, true),
    KEY("learn_frames", learn_frames, false),
    KEY("face_detection", face_detection, false),
    KEY("face_lookahead", face_lookahead, false),
    KEY("face_gap_max", face_gap_max, true),
    KEY("calibration", calibration, false),
    KEY("reference_camera", reference_camera, false),
    KEY("normals", normals, true),
    KEY("hysteresis", hysteresis, true),
    KEY("blend", blend, true),
    KEY("smoothing", smoothing, true),
    KEY("normal_radius_m", normal_radius_m, true),
    KEY("face_rotate", face_rotate, true),
    KEY("blend_margin", blend_margin, true),
    KEY("calib_min_score", calib_min_score, false),
    KEY("timing", timing, true),
    KEY("face_keep_deg", face_keep_deg, true),
    KEY("face_budget", face_budget, true),
    KEY("inferred_bones", inferred_bones, true),
    KEY("coherence", coherence, true),
    KEY("relative_filter", relative_filter, true),
    KEY("all_views", all_views, true),
    KEY("smooth_lookahead", smooth_lookahead, false),
    KEY("face_arena_kb", face_arena_kb, false),
    KEY("align", align, true),
    KEY("align_max_ms", align_max_ms, true),
    KEY("noise_weights", noise_weights, true),
};
#undef KEY

void Append(char *list, size_t len, const char *name) {
  if (!list || !len) return;
  const size_t used = std::strlen(list);
  std::snprintf(list + used, len - used, "%s%s", used ? ", " : "", name);
}

int ConfigDiff(const fusion_config *a, const fusion_config *b, char *live,
               size_t livelen, char *restart, size_t restartlen) {
  int n = 0;
  if (live && livelen) live[0] = '\0';
  if (restart && restartlen) restart[0] = '\0';
  const char *pa = reinterpret_cast<const char *>(a);
  const char *pb = reinterpret_cast<const char *>(b);
  for (const DiffKey &k : kDiffKeys) {
    if (!std::memcmp(pa + k.off, pb + k.off, k.size)) continue;
    Append(k.live ? live : restart, k.live ? livelen : restartlen, k.name);
    n++;
  }
  if (std::strcmp(a->cascade_dir, b->cascade_dir)) {
    Append(restart, restartlen, "cascade_dir");
    n++;
  }
  if (a->have_ideal_bones != b->have_ideal_bones ||
      (a->have_ideal_bones &&
       std::memcmp(a->ideal_bones, b->ideal_bones, sizeof(a->ideal_bones)))) {
    Append(restart, restartlen, "ideal_bones");
    n++;
  }
  if (n == 0) {
    // A field added to fusion_config since this table: a restart.
    fusion_config x = *a, y = *b;
    std::memset(x.cascade_dir, 0, sizeof(x.cascade_dir));
    std::memset(y.cascade_dir, 0, sizeof(y.cascade_dir));
    if (!x.have_ideal_bones) std::memset(x.ideal_bones, 0, sizeof(x.ideal_bones));
    if (!y.have_ideal_bones) std::memset(y.ideal_bones, 0, sizeof(y.ideal_bones));
    if (std::memcmp(&x, &y, sizeof(x))) {
      Append(restart, restartlen, "(a key)");
      n++;
    }
  }
  return n;
}

}  // namespace

// The entry points: nothing above throws, and Guard() makes sure of it.
extern "C" void fusion_config_default(fusion_config *c, int ncameras,
                                      int layout) {
  char dummy[8];
  Guard("fusion_config_default", dummy, sizeof(dummy), [&] {
    ConfigDefault(c, ncameras, layout);
    return 0;
  });
}

extern "C" int fusion_config_set(fusion_config *c, const char *key,
                                 const char *value, char *why, size_t whylen) {
  return Guard("fusion_config_set", why, whylen,
               [&] { return ConfigSet(c, key, value, why, whylen); });
}

extern "C" int fusion_config_check(const fusion_config *c, char *why,
                                   size_t whylen) {
  return Guard("fusion_config_check", why, whylen,
               [&] { return ConfigCheck(c, why, whylen); });
}

extern "C" int fusion_config_diff(const fusion_config *a, const fusion_config *b,
                                  char *live, size_t livelen, char *restart,
                                  size_t restartlen) {
  char dummy[8];
  return Guard("fusion_config_diff", dummy, sizeof(dummy), [&] {
    return ConfigDiff(a, b, live, livelen, restart, restartlen);
  });
}
