// config.cpp - the [fusion] configuration: defaults, one key from its text,
// the check of the whole set (fusion.h's fusion_config_* entry points; the
// keys are documented in docs/fusion.md and etc/mocapd.conf).
#include <cerrno>
#include <cmath>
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
}

// Numbers: util/num.h, the one parser.
bool ParseFloat(const char *v, float lo, float hi, float *out) {
  double d;
  if (num_double(v, lo, hi, &d) < 0) return false;
  *out = static_cast<float>(d);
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
                "smooth_lookahead, timing)",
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
