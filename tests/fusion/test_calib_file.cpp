// test_calib_file.cpp - calibration_file (fusion/calib_file.h through
// fusion.h): saved extrinsics load back as given, and a bad line is refused
// with the file and line named.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <unistd.h>

#include "fusion/fusion.h"
#include "tests/harness.h"

static fusion *Make(int ncams) {
  fusion_config c;
  char err[256];
  fusion_config_default(&c, ncams, 20);
  c.face_detection = 0;
  fusion *f = fusion_create(&c, err, sizeof(err));
  if (!f) std::printf("# fusion_create: %s\n", err);
  return f;
}

static void Write(const char *path, const char *text) {
  FILE *fp = std::fopen(path, "w");
  std::fputs(text, fp);
  std::fclose(fp);
}

int main() {
  char dir[] = "/tmp/mocap-calib-XXXXXX", path[300], err[512];
  if (!mkdtemp(dir)) return 1;
  std::snprintf(path, sizeof(path), "%s/extrinsics.txt", dir);
  fusion *a = Make(3), *b = Make(3);
  pose p0 = {{0, 0, 1, 0, 1, 0, -1, 0, 0}, {2.5, 1.0, -0.25}};
  pose p2 = {{1, 0, 0, 0, 1, 0, 0, 0, 1}, {0.0, 1.2, 3.0}};
  CHECK(fusion_set_extrinsics(a, 0, &p0) == 0 &&
            fusion_set_extrinsics(a, 2, &p2) == 0,
        "extrinsics given for cameras 0 and 2");
  CHECK(fusion_save_calibration(a, path, err, sizeof(err)) == 0,
        "saved to %s", path);
  CHECK(fusion_load_calibration(b, path, err, sizeof(err)) == 0,
        "loaded into a new fusion object");
  pose q;
  double worst = 0;
  bool ok = fusion_get_extrinsics(b, 0, &q, nullptr, nullptr) == 0;
  for (int i = 0; ok && i < 9; i++) worst = std::fmax(worst, std::fabs(q.r[i] - p0.r[i]));
  for (int i = 0; ok && i < 3; i++) worst = std::fmax(worst, std::fabs(q.t[i] - p0.t[i]));
  CHECK(ok && worst < 1e-6, "camera 0 round-trips (worst %.2g)", worst);
  CHECK(fusion_get_extrinsics(b, 1, &q, nullptr, nullptr) == -ENOENT,
        "camera 1, never known, stays unknown");
  CHECK(fusion_get_extrinsics(b, 2, &q, nullptr, nullptr) == 0 &&
            std::fabs(q.t[2] - 3.0) < 1e-6,
        "camera 2 round-trips");

  Write(path, "# comment\n\ncamera 0 1 0 0 0 1 0 0 0 1 0 0 0 0 0\ncamera 7 1 0 0 0 1 0 0 0 1 0 0 0 0 0\n");
  int rc = fusion_load_calibration(b, path, err, sizeof(err));
  char want[320];
  std::snprintf(want, sizeof(want), "%s:4:", path);
  CHECK(rc == -EINVAL && std::strstr(err, want),
        "a camera outside the rig is refused at its line (%s)", err);
  Write(path, "camera 0 2 0 0 0 1 0 0 0 1 0 0 0\n");
  rc = fusion_load_calibration(b, path, err, sizeof(err));
  CHECK(rc == -EINVAL && std::strstr(err, "rotation"),
        "a matrix that is no rotation is refused (%s)", err);
  Write(path, "camera 0 1 0 0\n");
  rc = fusion_load_calibration(b, path, err, sizeof(err));
  CHECK(rc == -EINVAL, "a short line is refused (%s)", err);
  std::snprintf(want, sizeof(want), "%s/none", dir);
  rc = fusion_load_calibration(b, want, err, sizeof(err));
  CHECK(rc == -ENOENT && std::strstr(err, want), "a missing file: -ENOENT (%s)", err);
  fusion_destroy(a);
  fusion_destroy(b);
  unlink(path);
  rmdir(dir);
  return test_done();
}
