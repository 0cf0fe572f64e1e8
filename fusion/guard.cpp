// guard.cpp - see guard.h.
#include "guard.h"

#include <cerrno>
#include <cstdio>
#include <exception>
#include <new>

#include <opencv2/core.hpp>

namespace mocap {

namespace {

// what() as one line: OpenCV's messages end in '\n' and carry file paths;
// control bytes become '?' and the line is cut to fit.
void OneLine(const char *in, char *out, size_t n) {
  size_t k = 0;
  for (; in && *in && k + 1 < n; in++) {
    const unsigned char ch = static_cast<unsigned char>(*in);
    if (ch == '\n' || ch == '\r') {
      if (k && out[k - 1] != ' ') out[k++] = ' ';
      continue;
    }
    out[k++] = ch < 0x20 || ch == 0x7f ? '?' : static_cast<char>(ch);
  }
  while (k && out[k - 1] == ' ') k--;
  out[k] = '\0';
}

}  // namespace

int CaughtException(const char *fn, char *err, size_t errlen) noexcept {
  char what[320];
  char dummy[8];
  int rc = -EIO;
  if (!err || !errlen) {
    err = dummy;
    errlen = sizeof(dummy);
  }
  try {
    throw;
  } catch (const std::bad_alloc &) {
    OneLine("out of memory (std::bad_alloc)", what, sizeof(what));
    rc = -ENOMEM;
  } catch (const cv::Exception &e) {
    OneLine(e.what(), what, sizeof(what));
    rc = e.code == cv::Error::StsNoMem ? -ENOMEM : -EIO;
  } catch (const std::exception &e) {
    OneLine(e.what(), what, sizeof(what));
  } catch (...) {
    OneLine("an exception that is not a std::exception", what, sizeof(what));
  }
  std::snprintf(err, errlen, "%s: %s", fn, what);
  return rc;
}

}  // namespace mocap
