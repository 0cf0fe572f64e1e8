// guard.h - no exception crosses fusion.h.
//
// Every extern "C" entry point of the fusion core runs its body inside
// Guard(), which catches everything: std::bad_alloc (a throwing new, in our
// code or OpenCV's) becomes -ENOMEM, cv::Exception (a cascade file that does
// not parse, an allocation OpenCV could not make, a bad argument deep in
// OpenCV) and any other exception -EIO, each with one printable line naming
// the entry point and what was thrown, written into the caller's buffer
// (fusion.h: err, why, or the text fusion_last_error() returns). Nothing
// here logs: the daemon does. The normal path costs a try block: no
// allocation, no copy. Internal C++ header.
#ifndef MOCAP_FUSION_GUARD_H
#define MOCAP_FUSION_GUARD_H

#include <cstddef>

namespace mocap {

// The exception being handled (call from a catch block only) as an errno,
// and its text "fn: what" in err (control bytes escaped). Never throws.
int CaughtException(const char *fn, char *err, size_t errlen) noexcept;

// body() returns 0 or a negative errno; so does Guard.
template <typename F>
int Guard(const char *fn, char *err, size_t errlen, F &&body) noexcept {
  try {
    return body();
  } catch (...) {
    return CaughtException(fn, err, errlen);
  }
}

}  // namespace mocap

#endif  // MOCAP_FUSION_GUARD_H
