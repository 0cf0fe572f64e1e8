// test_vmc_out.cpp - the VMC sender (daemon/vmc_out.h) in process: zero
// heap allocations per pose (decode, axes, liblo's serialisation into our
// buffer, send) with the in-process counter, armed after the first pose,
// over the simulator's walking truth (a positive control proves the
// counter counts); one datagram per pose, all the same size; the bone
// names and the Unity axes (a quarter turn to the body's left is a
// negative yaw in Unity).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "daemon/vmc_out.h"
#include "drivers/pose_msg.h"
#include "drivers/sim/sim.h"
#include "model/pose.h"
#include "tests/harness.h"

#include "tests/alloc_counter.h"

int main() {
  // A receiver socket on an ephemeral port of this machine.
  int rx = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t al = sizeof(a);
  int big = 1 << 22;
  setsockopt(rx, SOL_SOCKET, SO_RCVBUF, &big, sizeof(big));
  if (bind(rx, reinterpret_cast<sockaddr *>(&a), sizeof(a)) < 0 ||
      getsockname(rx, reinterpret_cast<sockaddr *>(&a), &al) < 0) {
    CHECK(0, "receiver socket: %s", std::strerror(errno));
    return test_done();
  }
  char err[256];
  vmc_out *v = vmc_out_open("127.0.0.1", ntohs(a.sin_port), 20, err, sizeof(err));
  CHECK(v != nullptr, "vmc_out_open to 127.0.0.1:%d (%s)", ntohs(a.sin_port), v ? "" : err);
  if (!v) return test_done();

  CHECK(!std::strcmp(vmc_bone_name(20, V1_HIP_CENTER), "Hips") &&
            !std::strcmp(vmc_bone_name(20, V1_SHOULDER_LEFT), "LeftUpperArm") &&
            !std::strcmp(vmc_bone_name(20, V1_KNEE_RIGHT), "RightLowerLeg") &&
            !std::strcmp(vmc_bone_name(25, V2_SPINE_SHOULDER), "Chest") &&
            vmc_bone_name(20, V1_HAND_LEFT) == nullptr && vmc_bone_name(20, 20) == nullptr,
        "HumanBodyBones names: hip_center Hips, shoulder_left LeftUpperArm, knee_right "
        "RightLowerLeg, v2 spine_shoulder Chest, leaves none");
  {
    const float s = std::sqrt(0.5f);
    const float yaw_left[4] = {s, 0, s, 0};  // +90 deg about +y: +z to +x (the body's left)
    float u[4];
    vmc_unity_rotation(yaw_left, u);
    CHECK(std::fabs(u[0]) < 1e-7 && std::fabs(u[1] + s) < 1e-7 && std::fabs(u[2]) < 1e-7 &&
              std::fabs(u[3] - s) < 1e-7,
          "a quarter turn to the body's left is (x y z w) = (0 -0.707 0 0.707) in Unity: %.3f %.3f %.3f %.3f", u[0],
          u[1], u[2], u[3]);
  }

  sim_options so;
  sim_options_default(&so);
  so.width = 64;
  so.height = 48;
  so.render_depth = 0;
  so.render_colour = 0;
  so.ncameras = 1;
  const char *build = std::getenv("BUILD");
  std::snprintf(so.face_image, sizeof(so.face_image), "%s/share/face.ppm", build ? build : "build");
  sim *sm = sim_create(&so, err, sizeof(err));
  pose_builder *pb = pose_builder_create(20, err, sizeof(err));
  if (!CHECK(sm && pb, "simulator and pose builder (%s)", err)) return test_done();
  frameset *fs = new frameset();
  skeleton truth;
  static uint8_t msgs[300][POSE_MSG_SIZE];
  int n = 0;
  for (int i = 0; i < 300; i++) {
    if (sim_next(sm, fs, &truth) < 0) break;
    unified_skeleton u{};
    u.utime = fs->utime;
    u.frame = fs->frame;
    u.layout = 20;
    for (int j = 0; j < 20; j++) {
      std::memcpy(u.joint[j].pos, truth.joint[j].pos, sizeof(u.joint[j].pos));
      u.joint[j].state = JOINT_TRACKED;
    }
    body_pose p;
    if (pose_builder_step(pb, &u, &p) == 0 && pose_msg_encode(&p, msgs[n], POSE_MSG_SIZE) == POSE_MSG_SIZE) n++;
  }
  char why[160];
  int rc = vmc_out_handle(v, msgs[0], POSE_MSG_SIZE, why, sizeof(why));  // warm-up
#if defined(__SANITIZE_ADDRESS__)
  std::printf("# ASan build: allocations cannot be counted, the zero-allocation check is not made\n");
  long allocs = 0;
  for (int i = 1; i < n; i++) rc |= vmc_out_handle(v, msgs[i], POSE_MSG_SIZE, why, sizeof(why));
#else
  g_allocs = 0;
  g_armed = 1;
  void *control = std::malloc(16);
  g_armed = 0;
  std::free(control);
  CHECK(g_allocs == 1, "positive control: the counter sees a malloc (%ld)", g_allocs.load());
  g_allocs = 0;
  g_armed = 1;
  for (int i = 1; i < n; i++) rc |= vmc_out_handle(v, msgs[i], POSE_MSG_SIZE, why, sizeof(why));
  g_armed = 0;
  long allocs = g_allocs.load();
  CHECK(allocs == 0, "vmc_out_handle (decode, Unity axes, liblo serialise, send): %ld heap allocations over %d poses",
        allocs, n - 1);
#endif
  CHECK(rc == 0 && n == 300 && vmc_out_sent(v) == n, "%d poses sent (%lld), no error", n,
        static_cast<long long>(vmc_out_sent(v)));
  int got = 0, same = 1;
  long first = -1;
  uint8_t buf[16384];
  for (;;) {
    ssize_t k = recv(rx, buf, sizeof(buf), MSG_DONTWAIT);
    if (k < 0) break;
    if (first < 0) first = k;
    same &= k == first;
    got++;
  }
  CHECK(got == n && same && first > 16 && !std::memcmp(buf, "#bundle", 8),
        "one OSC bundle per pose received (%d of %d), each %ld bytes", got, n, first);
  uint8_t bad[POSE_MSG_SIZE];
  std::memcpy(bad, msgs[0], sizeof(bad));
  bad[24] = 21;  // layout
  int rb = vmc_out_handle(v, bad, sizeof(bad), why, sizeof(why));
  CHECK(rb == -EBADMSG && vmc_out_malformed(v) == 1 && std::strstr(why, "layout"),
        "a pose_t of layout 21: dropped and counted (%s)", why);
  delete fs;
  pose_builder_destroy(pb);
  sim_destroy(sm);
  vmc_out_close(v);
  close(rx);
  (void)allocs;
  return test_done();
}
