// calib_file.cpp - see calib_file.h.
#include "calib_file.h"

#include <Eigen/LU>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace mocap {

using Eigen::Matrix3d;
using Eigen::Vector3d;

bool PoseToRigid(const pose &p, Matrix3d *r, Vector3d *t) {
  for (int i = 0; i < 9; i++) {
    if (!std::isfinite(p.r[i])) return false;
    (*r)(i / 3, i % 3) = p.r[i];
  }
  for (int i = 0; i < 3; i++) {
    if (!std::isfinite(p.t[i])) return false;
    (*t)(i) = p.t[i];
  }
  // A rotation: orthonormal with determinant +1 (to float precision).
  if (((*r) * r->transpose() - Matrix3d::Identity()).norm() > 1e-3 ||
      r->determinant() < 0.0)
    return false;
  return true;
}

int SaveCalibrationFile(const Calibrator &c, int ncameras, const char *path,
                        char *err, size_t errlen) {
  FILE *fp = std::fopen(path, "w");
  if (!fp) {
    int e = errno ? errno : EIO;
    std::snprintf(err, errlen, "%s: %s", path, std::strerror(e));
    return -e;
  }
  std::fprintf(fp, "# mocapd extrinsics: camera r00 r01 r02 r10 r11 r12 r20 "
                   "r21 r22 tx ty tz residual_m joints (world from camera)\n");
  for (int cam = 0; cam < ncameras; cam++) {
    if (!c.Known(cam)) continue;
    const Matrix3d &r = c.R(cam);
    const Vector3d &t = c.T(cam);
    std::fprintf(fp, "camera %d", cam);
    for (int i = 0; i < 9; i++) std::fprintf(fp, " %.9f", r(i / 3, i % 3));
    std::fprintf(fp, " %.6f %.6f %.6f %.5f %d\n", t(0), t(1), t(2),
                 c.Residual(cam), c.JointsUsed(cam));
  }
  if (std::fclose(fp) != 0) {
    int e = errno ? errno : EIO;
    std::snprintf(err, errlen, "%s: %s", path, std::strerror(e));
    return -e;
  }
  return 0;
}

int LoadCalibrationFile(Calibrator *c, int ncameras, const char *path,
                        char *err, size_t errlen) {
  FILE *fp = std::fopen(path, "r");
  if (!fp) {
    int e = errno ? errno : EIO;
    std::snprintf(err, errlen, "%s: %s", path, std::strerror(e));
    return -e;
  }
  char line[1024];
  int lineno = 0, rc = 0;
  while (std::fgets(line, sizeof(line), fp)) {
    lineno++;
    if (line[0] == '#' || line[0] == '\n') continue;
    int cam, used;
    double v[13];
    float res;
    int got = std::sscanf(line,
                          "camera %d %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf "
                          "%lf %lf %f %d",
                          &cam, &v[0], &v[1], &v[2], &v[3], &v[4], &v[5], &v[6],
                          &v[7], &v[8], &v[9], &v[10], &v[11], &res, &used);
    pose p;
    Matrix3d r;
    Vector3d t;
    if (got >= 13) {
      for (int i = 0; i < 9; i++) p.r[i] = v[i];
      for (int i = 0; i < 3; i++) p.t[i] = v[9 + i];
    }
    if (got < 13 || cam < 0 || cam >= ncameras || !PoseToRigid(p, &r, &t)) {
      std::snprintf(err, errlen,
                    "%s:%d: expected \"camera N\" (0..%d), 9 rotation values "
                    "(a rotation matrix) and 3 translation values",
                    path, lineno, ncameras - 1);
      rc = -EINVAL;
      break;
    }
    c->SetGiven(cam, r, t);
  }
  std::fclose(fp);
  return rc;
}

}  // namespace mocap
