// test_webstate.cpp - mocap-web's modules in process: LCM messages into the
// page's texts (web/webstate.h: what they say, escaping, malformed input
// dropped and counted, the take's length, the truth calibration only as a
// fallback) with zero heap allocations per skeleton; the browser's
// messages and who may do what (web/webmsg.h); [web] settings
// (web/webconf.h).
#include <cmath>
#include <cstring>
#include <string>

#include "tests/alloc_counter.h"
#include "tests/harness.h"
#include "mocap_calibration_t.h"
#include "mocap_skeleton_t.h"
#include "mocap_status_t.h"
#include "mocap_trigger_t.h"
#include "web/webconf.h"
#include "web/webmsg.h"
#include "web/webstate.h"

namespace {

std::string Text(webstate *w, int kind, uint64_t *seq = nullptr) {
  char *t;
  size_t n;
  uint64_t s = webstate_text(w, kind, &t, &n);
  if (seq) *seq = s;
  return std::string(t, n);
}

bool Printable(const std::string &s) {
  for (unsigned char c : s)
    if (c < 0x20 || c > 0x7e) return false;
  return true;
}

int EncodeSkeleton(uint8_t *buf, int cap, int64_t frame, float x0) {
  mocap_skeleton_t m;
  std::memset(&m, 0, sizeof(m));
  m.utime = 1000 + frame;
  m.frame = frame;
  m.layout = 20;
  m.camera = -1;
  for (int j = 0; j < 20; j++) {
    m.joints[j].position[0] = x0 + 0.01f * j;
    m.joints[j].position[1] = 1.0f;
    m.joints[j].position[2] = 0.5f;
    m.joints[j].state = j == 5 ? 0 : 2;
    m.joints[j].camera = static_cast<int8_t>(j == 5 ? -1 : j % 4);
  }
  for (int j = 20; j < 25; j++) m.joints[j].camera = -1;
  return mocap_skeleton_t_encode(buf, 0, cap, &m);
}

int EncodeStatus(uint8_t *buf, int cap, int role, int take_state, int take) {
  mocap_status_t m;
  std::memset(&m, 0, sizeof(m));
  static char err[] = "usb \"gone\"\x01\xc3\xa9<script>";
  static char file[] = "/takes/t1.lcmlog";
  static char msg[] = "streaming 4 of 4";
  static char node[] = "box";
  m.ncameras = 4;
  for (int c = 0; c < 8; c++) {
    m.cameras[c].camera = static_cast<int8_t>(c);
    m.cameras[c].state = 1;
    m.cameras[c].fps = 30.0f;
    m.cameras[c].dropped = c;
    m.cameras[c].last_error = err;
  }
  m.take_state = static_cast<int8_t>(take_state);
  m.take_number = take;
  m.take_file = file;
  m.message = msg;
  m.node = node;
  m.role = static_cast<int8_t>(role);
  return mocap_status_t_encode(buf, 0, cap, &m);
}

int EncodeCalibration(uint8_t *buf, int cap, int source, float res) {
  mocap_calibration_t m;
  std::memset(&m, 0, sizeof(m));
  m.source = static_cast<int8_t>(source);
  m.ncameras = 4;
  for (int c = 0; c < 8; c++) {
    m.cameras[c].camera = static_cast<int8_t>(c);
    m.cameras[c].valid = c < 4;
    m.cameras[c].rotation[0] = m.cameras[c].rotation[4] = m.cameras[c].rotation[8] = 1;
    m.cameras[c].translation[0] = c;
    m.cameras[c].residual_m = res;
    m.cameras[c].state = 2;
  }
  return mocap_calibration_t_encode(buf, 0, cap, &m);
}

int EncodeTrigger(uint8_t *buf, int cap, int kind, int action, int take) {
  mocap_trigger_t m;
  std::memset(&m, 0, sizeof(m));
  m.kind = static_cast<int8_t>(kind);
  m.action = static_cast<int8_t>(action);
  m.take = take;
  return mocap_trigger_t_encode(buf, 0, cap, &m);
}

const size_t npos = std::string::npos;

}  // namespace

int main() {
  static uint8_t buf[8192];
  webstate *w = webstate_create();
  CHECK(w != nullptr, "webstate_create");
  const int64_t S = 1000000;

  // the skeleton
  int n = EncodeSkeleton(buf, sizeof(buf), 7, 0.5f);
  int r = webstate_on(w, "MOCAP_SKELETON", buf, static_cast<size_t>(n), S);
  uint64_t seq;
  std::string t = Text(w, WEBSTATE_SKELETON, &seq);
  CHECK(r == 1 << WEBSTATE_SKELETON && seq == 1, "a skeleton renders its text (mask %d, seq %llu)",
        r, static_cast<unsigned long long>(seq));
  CHECK(t.rfind("{\"t\":\"sk\",\"f\":7,\"u\":1007,\"l\":20,\"j\":[[0.500,1.000,0.500,0,2],", 0) == 0,
        "its text: frame, time, layout, first joint with camera and state (%.70s)", t.c_str());
  CHECK(t.find("[0.000,0.000,0.000,-1,0]") != npos,
        "a joint not tracked goes out at 0,0,0 with camera -1, state 0");
  int joints = 0;
  for (size_t p = t.find("[", t.find("\"j\"")); p != npos; p = t.find("[", p + 1)) joints++;
  CHECK(joints == 21, "20 joints in the array (%d brackets incl. the array's)", joints);
  CHECK(t.back() == '}' && Printable(t), "the text is closed and printable");

  // malformed: truncated, and a non-finite position
  r = webstate_on(w, "MOCAP_SKELETON", buf, static_cast<size_t>(n - 3), S);
  CHECK(r == -EBADMSG && webstate_malformed(w, WEBSTATE_SKELETON) == 1,
        "a truncated skeleton is dropped and counted");
  mocap_skeleton_t m;
  mocap_skeleton_t_decode(buf, 0, n, &m);
  m.joints[2].position[1] = NAN;
  int n2 = mocap_skeleton_t_encode(buf, 0, sizeof(buf), &m);
  r = webstate_on(w, "MOCAP_SKELETON", buf, static_cast<size_t>(n2), S);
  Text(w, WEBSTATE_SKELETON, &seq);
  CHECK(r == -EBADMSG && seq == 1, "a NaN position is dropped, the text before stays (seq %llu)",
        static_cast<unsigned long long>(seq));
  CHECK(webstate_on(w, "MOCAP_OTHER", buf, 4, S) == -ENOENT, "another channel: -ENOENT");

  // zero allocations per skeleton
  n = EncodeSkeleton(buf, sizeof(buf), 8, 0.6f);
  g_allocs = 0;
  g_armed = 1;
  for (int i = 0; i < 3000; i++) webstate_on(w, "MOCAP_SKELETON", buf, static_cast<size_t>(n), S + i);
  g_armed = 0;
#if !defined(__SANITIZE_ADDRESS__)
  CHECK(g_allocs == 0, "3000 skeletons rendered with %ld heap allocations", g_allocs.load());
#else
  std::printf("# ASan build: the allocation count is not measured here\n");
#endif

  // status: strings escaped, a capture node's ignored, a bad string length refused
  n = EncodeStatus(buf, sizeof(buf), 0, 0, 0);
  r = webstate_on(w, "MOCAP_STATUS", buf, static_cast<size_t>(n), S);
  t = Text(w, WEBSTATE_STATUS);
  CHECK(r == ((1 << WEBSTATE_STATUS) | (1 << WEBSTATE_TAKE)), "a status renders status and take (%d)", r);
  CHECK(t.find("\"err\":\"usb \\u0022gone\\u0022\\u0001\\u00c3\\u00a9\\u003cscript>\"") != npos &&
            Printable(t),
        "quotes, control and non-ASCII bytes and '<' escaped (%.160s)",
        t.substr(t.find("\"err\"")).c_str());
  CHECK(t.find("\"c\":3,\"state\":1,\"fps\":30.0,\"frames\":0,\"dropped\":3") != npos,
        "each camera's state, fps and drops");
  n = EncodeStatus(buf, sizeof(buf), 1, 0, 0);
  CHECK(webstate_on(w, "MOCAP_STATUS", buf, static_cast<size_t>(n), S) == 0,
        "a capture node's status changes nothing");
  n = EncodeStatus(buf, sizeof(buf), 0, 0, 0);
  // the first camera's last_error length field: fingerprint 8 + 57 + 30
  const size_t lenpos = 8 + 5 * 8 + 2 * 4 + 8 + 1 + 1 + 1 + 4 + 3 * 8;
  CHECK(buf[lenpos] == 0 && buf[lenpos + 3] == std::strlen("usb \"gone\"\x01\xc3\xa9<script>") + 1,
        "the test finds the string's length field");
  buf[lenpos] = 0xff;  // negative: LCM's own decoder would crash on it
  long before = webstate_malformed(w, WEBSTATE_STATUS);
  r = webstate_on(w, "MOCAP_STATUS", buf, static_cast<size_t>(n), S);
  CHECK(r == -EBADMSG && webstate_malformed(w, WEBSTATE_STATUS) == before + 1,
        "a negative string length is refused before LCM's decoder sees it");

  // the take: START event at 2 s, status recording, tick at 4.5 s, STOP at 5 s
  n = EncodeTrigger(buf, sizeof(buf), 0, 1, 1);
  CHECK(webstate_on(w, "MOCAP_TRIGGER", buf, static_cast<size_t>(n), 2 * S) == 0,
        "a request (kind 0) is not a take");
  n = EncodeTrigger(buf, sizeof(buf), 1, 1, 1);
  webstate_on(w, "MOCAP_TRIGGER", buf, static_cast<size_t>(n), 2 * S);
  n = EncodeStatus(buf, sizeof(buf), 0, 1, 1);
  webstate_on(w, "MOCAP_STATUS", buf, static_cast<size_t>(n), 3 * S);
  webstate_tick(w, 4500000);
  t = Text(w, WEBSTATE_TAKE);
  CHECK(t.find("\"state\":\"recording\",\"n\":1,\"file\":\"/takes/t1.lcmlog\"") != npos &&
            t.find("\"length_s\":2.50") != npos && t.find("\"since_heard\":false") != npos,
        "recording take 1 for 2.5 s since its START event (%s)", t.c_str());
  n = EncodeTrigger(buf, sizeof(buf), 1, 2, 1);
  webstate_on(w, "MOCAP_TRIGGER", buf, static_cast<size_t>(n), 5 * S);
  webstate_tick(w, 9 * S);
  t = Text(w, WEBSTATE_TAKE);
  CHECK(t.find("\"state\":\"idle\"") != npos && t.find("\"length_s\":3.00") != npos,
        "stopped: its length stays 3.00 s (%s)", t.c_str());
  // a take already running when mocap-web started: a lower bound
  webstate *w2 = webstate_create();
  n = EncodeStatus(buf, sizeof(buf), 0, 1, 4);
  webstate_on(w2, "MOCAP_STATUS", buf, static_cast<size_t>(n), S);
  webstate_tick(w2, 2 * S);
  t = Text(w2, WEBSTATE_TAKE);
  CHECK(t.find("\"since_heard\":true") != npos && t.find("\"length_s\":1.00") != npos,
        "a take found running: its length counted since heard, and marked so");
  webstate_destroy(w2);

  // calibration: fusion's; the truth only when fusion says nothing for 3 s
  n = EncodeCalibration(buf, sizeof(buf), 2, 0.012f);
  CHECK(webstate_on(w, "MOCAP_CALIBRATION", buf, static_cast<size_t>(n), 10 * S) ==
            1 << WEBSTATE_CALIBRATION,
        "fusion's calibration renders");
  t = Text(w, WEBSTATE_CALIBRATION);
  CHECK(t.find("\"c\":1,\"valid\":1,\"state\":2,\"R\":[1.00000,0.00000") != npos &&
            t.find("\"T\":[1.0000,0.0000,0.0000],\"res\":0.0120") != npos,
        "pose, residual, state (%.120s)", t.c_str());
  n = EncodeCalibration(buf, sizeof(buf), 0, 0.0f);
  CHECK(webstate_on(w, "MOCAP_CALIBRATION", buf, static_cast<size_t>(n), 11 * S) == 0,
        "the simulator's truth is ignored while fusion's is heard");
  CHECK(webstate_on(w, "MOCAP_CALIBRATION", buf, static_cast<size_t>(n), 14 * S) > 0,
        "... and used after 3 s without it");

  // JSON strings
  char out[32];
  CHECK(webstate_json_string("abcdefghijklmnopqrstuvwxyz0123456789", 36, out, sizeof(out)) == -1,
        "an escaped string that does not fit: -1");
  CHECK(webstate_json_string("a\"b", 3, out, sizeof(out)) == 10 &&
            !std::strcmp(out, "\"a\\u0022b\""),
        "a quote escaped (%s)", out);
  webstate_destroy(w);

  // the browser's messages
  webmsg wm;
  char why[256];
  const char *ok = " {\"cmd\" : \"start\", \"token\":\"a\\\"b\"} ";
  CHECK(webmsg_parse(ok, std::strlen(ok), &wm, why, sizeof(why)) == 0 && wm.cmd == WEBMSG_START &&
            wm.has_token && !std::strcmp(wm.token, "a\"b"),
        "a start with a token (escaped quote) parses");
  struct {
    const char *in, *why;
  } bad[] = {
      {"", "expected a JSON object"},
      {"[]", "expected a JSON object"},
      {"{\"cmd\":\"start\"", "expected ',' or '}'"},
      {"{\"cmd\":1}", "expected a string"},
      {"{\"cmd\":\"fly\"}", "unknown \"cmd\""},
      {"{\"cmd\":\"stop\",\"x\":\"y\"}", "unknown key"},
      {"{\"cmd\":\"stop\",\"cmd\":\"start\"}", "given twice"},
      {"{\"cmd\":\"stop\"} x", "bytes after the object"},
      {"{\"token\":\"t\"}", "no \"cmd\""},
      {"{\"cmd\":\"st\\u0061rt\"}", "escapes"},
      {"{\"cmd\":\"\xc3\xa9\"}", "printable ASCII"},
      {"{\"cmd\":\"stop", "unterminated"},
  };
  for (auto &b : bad) {
    int rc = webmsg_parse(b.in, std::strlen(b.in), &wm, why, sizeof(why));
    CHECK(rc == -EINVAL && std::strstr(why, b.why), "'%s' refused: %s", b.in, why);
  }
  std::string big = "{\"cmd\":\"hello\",\"token\":\"" + std::string(600, 'a') + "\"}";
  CHECK(webmsg_parse(big.data(), big.size(), &wm, why, sizeof(why)) == -EINVAL &&
            std::strstr(why, "at most 512"),
        "a message over 512 bytes: %s", why);
  // who may
  webmsg_parse("{\"cmd\":\"start\"}", 15, &wm, why, sizeof(why));
  CHECK(webmsg_allow(&wm, 0, "", 1, why, sizeof(why)) == -EPERM && std::strstr(why, "read-only"),
        "controls off: refused even on loopback (%s)", why);
  CHECK(webmsg_allow(&wm, 1, "", 1, why, sizeof(why)) == 0, "controls on, no token, loopback: allowed");
  CHECK(webmsg_allow(&wm, 1, "", 0, why, sizeof(why)) == -EPERM,
        "controls on, no token, beyond loopback: refused");
  CHECK(webmsg_allow(&wm, 1, "0123456789abcdef", 1, why, sizeof(why)) == -EPERM &&
            std::strstr(why, "need the token"),
        "a token configured: needed on loopback too (%s)", why);
  const char *wrong = "{\"cmd\":\"start\",\"token\":\"0123456789abcdeF\"}";
  webmsg_parse(wrong, std::strlen(wrong), &wm, why, sizeof(why));
  CHECK(webmsg_allow(&wm, 1, "0123456789abcdef", 0, why, sizeof(why)) == -EPERM &&
            std::strstr(why, "wrong token"),
        "one byte off: wrong token");
  const char *longer = "{\"cmd\":\"start\",\"token\":\"0123456789abcdef0\"}";
  webmsg_parse(longer, std::strlen(longer), &wm, why, sizeof(why));
  CHECK(webmsg_allow(&wm, 1, "0123456789abcdef", 0, why, sizeof(why)) == -EPERM,
        "the token and one more byte: wrong token");
  const char *right = "{\"cmd\":\"stop\",\"token\":\"0123456789abcdef\"}";
  webmsg_parse(right, std::strlen(right), &wm, why, sizeof(why));
  CHECK(webmsg_allow(&wm, 1, "0123456789abcdef", 0, why, sizeof(why)) == 0,
        "the right token beyond loopback: allowed");
  webmsg_parse("{\"cmd\":\"hello\"}", 15, &wm, why, sizeof(why));
  CHECK(webmsg_allow(&wm, 0, "x", 0, why, sizeof(why)) == 0, "hello is read-only: always allowed");

  // [web]
  webconf c;
  webconf_default(&c, "/usr");
  CHECK(!std::strcmp(c.listen, "127.0.0.1") && c.port == 8080 && !c.controls &&
            !std::strcmp(c.root, "/usr/share/mocapd/web"),
        "defaults: loopback, 8080, read-only, the installed page");
  CHECK(webconf_set(&c, "listen", "lan", why, sizeof(why)) == -EINVAL, "listen: an address (%s)", why);
  CHECK(webconf_set(&c, "nope", "1", why, sizeof(why)) == -ENOENT, "an unknown key: -ENOENT");
  CHECK(webconf_set(&c, "token", "has a blank inside!", why, sizeof(why)) == -EINVAL,
        "a token with a blank: refused (%s)", why);
  webconf_set(&c, "controls", "yes", why, sizeof(why));
  webconf_set(&c, "listen", "192.168.1.20", why, sizeof(why));
  CHECK(webconf_check(&c, why, sizeof(why)) == -EINVAL && std::strstr(why, "needs a token"),
        "controls on the LAN without a token: refused (%s)", why);
  webconf_set(&c, "listen", "::1", why, sizeof(why));
  CHECK(webconf_check(&c, why, sizeof(why)) == 0, "controls on IPv6 loopback without a token: fine");
  CHECK(webconf_is_loopback("127.3.2.1") && webconf_is_loopback("::ffff:127.0.0.1") &&
            !webconf_is_loopback("10.0.0.1") && !webconf_is_loopback("::2"),
        "loopback addresses told apart");
  return test_done();
}
