/*
 * test_lcm_source.c - the "lcm" source (drivers/lcm_source.c): validation
 * and per-camera, per-reason drop counts through the handler path, the
 * clock-offset min filter against injected ground truth, the fixed ring,
 * and then real LCM over udpm:// multicast in a private network namespace
 * (the test re-executes itself under `unshare -n`), read through the common
 * source interface with the fd the loop polls.
 */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <sys/wait.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "drivers/clock.h"
#include "drivers/camera_msg.h"
#include "drivers/lcm_source.h"
#include "drivers/source.h"
#include "tests/harness.h"

#define URL "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
#define W 160
#define H 120

static uint8_t msg[CAMERA_MSG_MAX_SIZE];
static uint16_t depth[W * H];

static struct camera_frame make_frame(int camera, int64_t utime, int64_t seq,
				      int layout)
{
	struct camera_frame f;

	memset(&f, 0, sizeof(f));
	f.utime = utime;
	f.sequence = seq;
	f.camera = camera;
	f.k = kinect_v1_intrinsics(W, H);
	f.skel.layout = layout;
	for (int j = 0; j < layout; j++) {
		f.skel.joint[j].pos[0] = 0.01f * (float)j;
		f.skel.joint[j].pos[1] = 0.5f + 0.001f * (float)seq;
		f.skel.joint[j].pos[2] = 2.5f;
		f.skel.joint[j].state = JOINT_TRACKED;
	}
	f.face = FACE_FRONTAL;
	for (int i = 0; i < W * H; i++)
		depth[i] = (uint16_t)(1000 + (i + seq) % 3000);
	f.depth = depth;
	return f;
}

static int encode(int camera, int64_t utime, int64_t seq, int layout)
{
	struct camera_frame f = make_frame(camera, utime, seq, layout);

	return camera_msg_encode(&f, CAMERA_MSG_DEPTH, msg, sizeof(msg));
}

static struct frame_buf *new_buf(void)
{
	struct frame_buf *b = calloc(1, sizeof(*b));

	b->depth_cap = MOCAP_MAX_WIDTH * MOCAP_MAX_HEIGHT;
	b->colour_cap = b->depth_cap * 3;
	b->depth_buf = malloc(b->depth_cap * 2);
	b->colour_buf = malloc(b->colour_cap);
	return b;
}

static void test_options(void)
{
	struct lcm_source_options o;
	char why[256];
	int rc;

	rc = lcm_source_options_parse(&o, URL "#cameras=3,stale_ms=250,"
				      "layout=20,ring=8", why, sizeof(why));
	CHECK(rc == 0 && o.cameras == 3 && o.stale_us == 250000 &&
	      o.layout == 20 && o.ring == 8 && !strcmp(o.url, URL),
	      "URL with #options parses (url, cameras, stale, layout, ring)");
	rc = lcm_source_options_parse(&o, "#cameras=9", why, sizeof(why));
	CHECK(rc == -EINVAL && strstr(why, "cameras") && strstr(why, "'9'") &&
	      strstr(why, "1..8"), "cameras=9 rejected naming key, value, "
	      "range: %s", why);
	rc = lcm_source_options_parse(&o, "#colour=1", why, sizeof(why));
	CHECK(rc == -EINVAL && strstr(why, "unknown key 'colour'"),
	      "unknown key rejected: %s", why);
	rc = lcm_source_options_parse(&o, "#layout=21", why, sizeof(why));
	CHECK(rc == -EINVAL && strstr(why, "20 or 25"),
	      "layout=21 rejected: %s", why);
}

static int64_t drops(const struct lcm_source_stats *st, int cam, int why)
{
	return st->drops[cam][why];
}

static void test_validation(uint64_t seed)
{
	struct lcm_source_options o;
	struct lcm_source *s;
	struct lcm_source_stats st;
	struct frame_buf *out = new_buf();
	char err[256], why[256];
	int64_t now = real_us(), off;
	int len, n, rc;

	/* rate=0: these frames come faster than a camera's; the rate limit
	 * has its own test (test_floods) */
	lcm_source_options_parse(&o, "memq://#cameras=2,layout=20,ring=4,rate=0", why,
				 sizeof(why));
	s = lcm_source_open(&o, 1, err, sizeof(err));
	CHECK(s != NULL, "open on memq:// (%s)", s ? "ok" : err);
	if (!s)
		return;
	CHECK(lcm_source_fileno(s) >= 0, "LCM fd exposed (%d)",
	      lcm_source_fileno(s));

	len = encode(1, now - 1000, 7, 20);
	lcm_source_inject(s, msg, (size_t)len, now);
	rc = lcm_source_read(s, out);
	CHECK(rc == 1 && out->f.camera == 1 && out->f.sequence == 7 &&
	      out->f.utime == now - 1000 && out->f.k.width == W &&
	      out->f.skel.layout == 20 && out->f.face == FACE_FRONTAL,
	      "a valid frame comes out with its fields");
	CHECK(rc == 1 && out->f.depth == out->depth_buf &&
	      memcmp(out->f.depth, depth, sizeof(depth)) == 0,
	      "its depth image is copied into the caller's buffer exactly");
	CHECK(lcm_source_read(s, out) == 0, "then nothing: read returns 0");

	len = encode(3, now, 1, 20);
	lcm_source_inject(s, msg, (size_t)len, now);
	len = encode(0, now - 2000000, 1, 20);
	lcm_source_inject(s, msg, (size_t)len, now);
	len = encode(0, now + 2000000, 2, 20);
	lcm_source_inject(s, msg, (size_t)len, now);
	len = encode(1, now, 3, 25);
	lcm_source_inject(s, msg, (size_t)len, now);
	{
		struct camera_frame f = make_frame(1, now, 4, 20);

		f.skel.joint[5].pos[1] = NAN;
		len = camera_msg_encode(&f, CAMERA_MSG_DEPTH, msg, sizeof(msg));
		lcm_source_inject(s, msg, (size_t)len, now);
		f = make_frame(0, now, 5, 20);
		f.k.fx = NAN;
		len = camera_msg_encode(&f, 0, msg, sizeof(msg));
		lcm_source_inject(s, msg, (size_t)len, now);
	}
	/* a depth-only frame (no skeleton, layout 0) passes layout=20 */
	len = encode(1, now, 8, 0);
	lcm_source_inject(s, msg, (size_t)len, now);
	rc = lcm_source_read(s, out);
	CHECK(rc == 1 && out->f.sequence == 8 && out->f.skel.layout == 0 &&
	      out->f.depth && memcmp(out->f.depth, depth, sizeof(depth)) == 0,
	      "a frame without a skeleton (layout 0) passes the layout=20 "
	      "option, its depth with it");
	len = encode(1, now, 6, 20);
	lcm_source_inject(s, msg, (size_t)len / 2, now);	/* truncated */
	len = encode(0, now, 7, 20);
	/* depth_size set to -1: after header (45), skeleton (18 + 25 * 18),
	 * face and depth_encoding */
	{
		size_t at = 8 + 8 + 8 + 1 + 16 + 4 + 18 + 25 * 18 + 1 + 1;

		msg[at] = msg[at + 1] = msg[at + 2] = msg[at + 3] = 0xff;
		lcm_source_inject(s, msg, (size_t)len, now);
	}
	lcm_source_inject(s, "garbage", 7, now);
	lcm_source_get_stats(s, &st);
	CHECK(lcm_source_read(s, out) == 0, "none of the bad frames reaches "
	      "the reader");
	CHECK(drops(&st, 3, LCM_DROP_CAMERA) == 1, "camera 3 of 2: counted as "
	      "unknown camera for camera 3");
	CHECK(drops(&st, 0, LCM_DROP_STALE) == 1, "2 s old: stale, camera 0");
	CHECK(drops(&st, 0, LCM_DROP_FUTURE) == 1, "2 s ahead: future, "
	      "camera 0");
	CHECK(drops(&st, 1, LCM_DROP_LAYOUT) == 1, "layout 25 when 20 is "
	      "configured: wrong layout, camera 1");
	CHECK(drops(&st, 1, LCM_DROP_NONFINITE) == 1 &&
	      drops(&st, 0, LCM_DROP_NONFINITE) == 1,
	      "NaN joint (camera 1) and NaN fx (camera 0): non-finite");
	CHECK(drops(&st, 1, LCM_DROP_MALFORMED) == 1 &&
	      drops(&st, 0, LCM_DROP_MALFORMED) == 1,
	      "truncated (camera 1) and depth_size -1 (camera 0): malformed, "
	      "per claimed camera");
	CHECK(drops(&st, MOCAP_MAX_CAMERAS, LCM_DROP_MALFORMED) == 1,
	      "7 bytes of garbage: malformed, camera unknown");
	CHECK(st.dropped == 9 && st.accepted == 2 && st.received == 11,
	      "totals: 11 received, 2 accepted, 9 dropped (%lld/%lld/%lld)",
	      (long long)st.received, (long long)st.accepted,
	      (long long)st.dropped);
	CHECK(strstr(st.last_why, "malformed") != NULL,
	      "last drop explained: %s", st.last_why);

	/* ring of 4: six frames in, the two oldest overflow */
	for (int i = 0; i < 6; i++) {
		len = encode(i % 2, now, 100 + i, 20);
		lcm_source_inject(s, msg, (size_t)len, now);
	}
	n = 0;
	int64_t first = -1;
	while (lcm_source_read(s, out) == 1) {
		if (first < 0)
			first = out->f.sequence;
		n++;
	}
	lcm_source_get_stats(s, &st);
	CHECK(n == 4 && first == 102 &&
	      drops(&st, 0, LCM_DROP_OVERFLOW) + drops(&st, 1, LCM_DROP_OVERFLOW)
	      == 2, "ring of 4: 6 in, the 2 oldest dropped as overflow, 4 out "
	      "starting at sequence 102 (%d, %lld)", n, (long long)first);

	/* clock offset: true offset 5 ms plus random positive delays, and
	 * one bogus timestamp 1 s in the future that must not drag it */
	srand((unsigned)seed);
	int64_t truth = 5000, win[LCM_SOURCE_OFFSET_WINDOW];
	int nw = 0;
	for (int i = 0; i < 100; i++) {
		int64_t delay = 200 + rand() % 4000;
		int64_t t = now + i * 33333;

		if (i == 80)
			delay = -1000000 - truth;	/* future: dropped */
		len = encode(1, t - truth - delay, 200 + i, 20);
		lcm_source_inject(s, msg, (size_t)len, t);
		if (i >= 100 - LCM_SOURCE_OFFSET_WINDOW)
			win[nw++] = truth + delay;
		lcm_source_read(s, out);
	}
	/* ground truth: the same order statistic of what was injected */
	for (int i = 1; i < nw; i++)
		for (int k = i; k > 0 && win[k - 1] > win[k]; k--) {
			int64_t x = win[k];
			win[k] = win[k - 1];
			win[k - 1] = x;
		}
	int samples = 0;
	rc = lcm_source_clock_offset(s, 1, &off, &samples);
	CHECK(rc == 0 && off == win[nw / LCM_SOURCE_OFFSET_REJECT] &&
	      samples == LCM_SOURCE_OFFSET_WINDOW,
	      "clock offset of camera 1 = %lld us: the true 5000 us plus the "
	      "least delay but the bogus sample (%lld us expected)",
	      (long long)off, (long long)win[nw / LCM_SOURCE_OFFSET_REJECT]);
	CHECK(off >= truth && off < truth + 1000,
	      "so within 1 ms of the true offset despite 0.2..4.2 ms delays "
	      "and a timestamp 1 s in the future");
	/* a sender 2 s behind: every frame stale, its offset still known */
	for (int i = 0; i < LCM_SOURCE_OFFSET_WINDOW; i++) {
		len = encode(0, now - 2000000 - i, 300 + i, 20);
		lcm_source_inject(s, msg, (size_t)len, now);
	}
	rc = lcm_source_clock_offset(s, 0, &off, NULL);
	lcm_source_get_stats(s, &st);
	CHECK(rc == 0 && off >= 2000000 && off < 2000100 &&
	      drops(&st, 0, LCM_DROP_STALE) == 1 + LCM_SOURCE_OFFSET_WINDOW,
	      "a sender 2 s behind shows offset %lld us while all its frames "
	      "drop as stale", (long long)off);
	CHECK(lcm_source_clock_offset(s, 5, &off, NULL) == -ENOENT,
	      "no frame from camera 5: -ENOENT");
	/* utime at the ends of int64 (issue 13): no signed overflow (make
	 * asan runs this under UBSan), and the right reason: before the fix
	 * INT64_MIN wrapped round into "future" */
	len = encode(0, INT64_MIN, 9, 20);
	lcm_source_inject(s, msg, (size_t)len, now);
	len = encode(0, INT64_MAX, 10, 20);
	lcm_source_inject(s, msg, (size_t)len, now);
	lcm_source_get_stats(s, &st);
	CHECK(drops(&st, 0, LCM_DROP_STALE) == 2 + LCM_SOURCE_OFFSET_WINDOW &&
	      drops(&st, 0, LCM_DROP_FUTURE) == 2,
	      "utime INT64_MIN: stale, INT64_MAX: future (stale %lld, "
	      "future %lld)", (long long)drops(&st, 0, LCM_DROP_STALE),
	      (long long)drops(&st, 0, LCM_DROP_FUTURE));
	CHECK(lcm_source_read(s, out) == 0, "neither reaches the reader");
	lcm_source_close(s);
	free(out->depth_buf);
	free(out->colour_buf);
	free(out);
}

/* The bad inputs of tests/data/bad-inputs through the handler path. */
static void test_bad_inputs(void)
{
	static uint8_t buf[1 << 16];
	const char *paths[] = {
		"tests/data/bad-inputs/lcmlog-datalen-int32max.lcmlog",
	};
	struct lcm_source_options o;
	struct lcm_source_stats st;
	struct lcm_source *s;
	char err[256];
	FILE *f = NULL;
	size_t n;

	for (size_t i = 0; i < sizeof(paths) / sizeof(paths[0]) && !f; i++)
		f = fopen(paths[i], "rb");
	if (!f) {
		CHECK(0, "tests/data/bad-inputs not found");
		return;
	}
	n = fread(buf, 1, sizeof(buf), f);
	fclose(f);
	lcm_source_options_default(&o);
	snprintf(o.url, sizeof(o.url), "memq://");
	s = lcm_source_open(&o, 0, err, sizeof(err));
	for (size_t k = 0; s && k <= n; k++)
		lcm_source_inject(s, buf, k, real_us());	/* every prefix */
	lcm_source_get_stats(s, &st);
	CHECK(s && st.dropped == (int64_t)n + 1 && st.accepted == 0,
	      "every prefix of the bad log (%zu) dropped, no crash", n + 1);
	lcm_source_close(s);
}

static void test_udpm(void)
{
	struct source_options so = { .want_images = 1 };
	char err[512];
	struct source *src;
	struct frame_buf *out = new_buf();
	int got = 0, inorder = 1, len;
	int64_t last[2] = { -1, -1 }, t_end;

	/* rate=0: 60 frames in 120 ms, faster than any camera */
	src = source_open("lcm:" URL "#cameras=2,rate=0", &so, err, sizeof(err));
	CHECK(src != NULL, "source_open(\"lcm:udpm://...#cameras=2\") (%s)",
	      src ? "ok" : err);
	if (!src)
		return;
	CHECK(source_ncameras(src) == 2 && source_period_us(src) == 33333,
	      "2 cameras at 30 fps");
	CHECK(source_fd(src) >= 0 && source_next_due(src) == -1,
	      "the loop polls its fd (next_due -1 while empty)");
	/* the capture node: another process on the same group, 2 ms apart */
	pid_t pid = fork();
	if (pid == 0) {
		lcm_t *pub = lcm_create(URL);
		struct timespec gap = { 0, 2000000 };

		usleep(100000);
		for (int i = 0; pub && i < 60; i++) {
			len = encode(i % 2, real_us(), i / 2, 20);
			lcm_publish(pub, "MOCAP_CAMERA", msg, (unsigned)len);
			if (i % 6 == 0) {	/* malformed traffic in between */
				lcm_publish(pub, "MOCAP_CAMERA", msg,
					    (unsigned)len / 3);
				len = encode(5, real_us(), i, 20);
				lcm_publish(pub, "MOCAP_CAMERA", msg,
					    (unsigned)len);
			}
			nanosleep(&gap, NULL);
		}
		if (pub)
			lcm_destroy(pub);
		_exit(pub ? 0 : 1);
	}
	t_end = mono_us() + 5000000;
	while (got < 60 && mono_us() < t_end) {
		struct pollfd p = { source_fd(src), POLLIN, 0 };
		int rc;

		poll(&p, 1, 100);
		while ((rc = source_read(src, out)) == 1) {
			int c = out->f.camera;

			if (out->f.sequence <= last[c])
				inorder = 0;
			last[c] = out->f.sequence;
			got++;
		}
	}
	int status = -1;
	waitpid(pid, &status, 0);
	CHECK(WIFEXITED(status) && WEXITSTATUS(status) == 0,
	      "the publishing process ran");
	CHECK(got == 60, "60 valid frames arrived over udpm (%d)", got);
	CHECK(inorder, "in order per camera");
	CHECK(source_malformed(src) == 20, "10 truncated + 10 unknown-camera "
	      "frames dropped and counted (%lld)",
	      (long long)source_malformed(src));
	source_close(src);
	free(out->depth_buf);
	free(out->colour_buf);
	free(out);
}

/* Drops are counted per sender (channel) as well as per camera and reason;
 * the 17th channel and later share "(other)"; an overflow is charged to the
 * sender of the frame it pushes out. */
static void test_senders(void)
{
	struct lcm_source_options o;
	struct lcm_source *s;
	struct lcm_source_stats st;
	struct source_sender_status ss;
	char err[256], why[256], ch[64];
	int64_t now = real_us();
	int len, n_named = 0;
	static const uint8_t junk[9] = {1, 2, 3, 4, 5, 6, 7, 8, 9};

	lcm_source_options_parse(&o, "memq://#cameras=3,ring=2", why,
				 sizeof(why));
	CHECK(!strcmp(o.channel, "MOCAP_CAMERA(/.+)?"), "default subscription "
	      "hears every node: %s", o.channel);
	s = lcm_source_open(&o, 1, err, sizeof(err));
	if (!CHECK(s != NULL, "open (%s)", s ? "ok" : err))
		return;
	len = encode(0, now, 1, 20);
	lcm_source_inject_channel(s, "MOCAP_CAMERA/a", msg, (size_t)len, now);
	lcm_source_inject_channel(s, "MOCAP_CAMERA/b", junk, sizeof(junk), now);
	lcm_source_inject_channel(s, "MOCAP_CAMERA/b", junk, sizeof(junk), now);
	len = encode(1, now, 2, 20);
	lcm_source_inject_channel(s, "MOCAP_CAMERA/b", msg, (size_t)len, now);
	/* ring = 2: a's frame is the oldest and goes (c sends camera 2:
	 * camera 1 is b's) */
	len = encode(2, now, 3, 20);
	lcm_source_inject_channel(s, "MOCAP_CAMERA/c", msg, (size_t)len, now);
	lcm_source_get_stats(s, &st);
	CHECK(st.nsenders == 3 && !strcmp(st.sender[0].channel, "MOCAP_CAMERA/a")
	      && !strcmp(st.sender[1].channel, "MOCAP_CAMERA/b"),
	      "three senders, in order heard (%d)", st.nsenders);
	CHECK(st.sender[1].received == 3 && st.sender[1].accepted == 1 &&
	      st.sender[1].drops[LCM_DROP_MALFORMED] == 2,
	      "b: 3 received, 1 accepted, 2 malformed (%lld/%lld/%lld)",
	      (long long)st.sender[1].received,
	      (long long)st.sender[1].accepted,
	      (long long)st.sender[1].drops[LCM_DROP_MALFORMED]);
	CHECK(st.sender[0].dropped == 1 &&
	      st.sender[0].drops[LCM_DROP_OVERFLOW] == 1 &&
	      st.sender[2].dropped == 0,
	      "the overflow is charged to a, whose frame it pushed out, not to "
	      "c (a %lld, c %lld)", (long long)st.sender[0].dropped,
	      (long long)st.sender[2].dropped);
	CHECK(strstr(st.last_why, "MOCAP_CAMERA/a") != NULL,
	      "the last drop names its sender: %s", st.last_why);
	lcm_source_inject_channel(s, "MOCAP_CAMERA/\033[2Jx\n", junk,
				  sizeof(junk), now);
	lcm_source_get_stats(s, &st);
	CHECK(st.nsenders == 4 && !strcmp(st.sender[3].channel,
					  "MOCAP_CAMERA/?[2Jx?"),
	      "a channel name with control bytes is logged as printable: %s",
	      st.sender[3].channel);
	for (int i = 4; i < LCM_SOURCE_MAX_SENDERS + 4; i++) {
		snprintf(ch, sizeof(ch), "MOCAP_CAMERA/n%d", i);
		lcm_source_inject_channel(s, ch, junk, sizeof(junk), now);
	}
	lcm_source_get_stats(s, &st);
	CHECK(st.nsenders == LCM_SOURCE_MAX_SENDERS &&
	      st.sender[LCM_SOURCE_MAX_SENDERS].received == 4 &&
	      !strcmp(st.sender[LCM_SOURCE_MAX_SENDERS].channel, "(other)"),
	      "past %d channels the rest share (other): %lld messages",
	      LCM_SOURCE_MAX_SENDERS,
	      (long long)st.sender[LCM_SOURCE_MAX_SENDERS].received);
	/* through the source interface, as the daemon sees them */
	for (int i = 0; lcm_source_ops.sender_status(s, i, &ss) == 0; i++) {
		n_named++;
		if (i == 1)
			CHECK(ss.dropped == 2 && strstr(ss.why, "malformed 2"),
			      "sender_status: %s dropped %lld (%s)", ss.name,
			      (long long)ss.dropped, ss.why);
	}
	CHECK(n_named == LCM_SOURCE_MAX_SENDERS + 1, "sender_status lists %d "
	      "named senders and (other): %d", LCM_SOURCE_MAX_SENDERS,
	      n_named);
	lcm_source_close(s);
}

/* Issue 13: a flood of one camera's frames is held to its frame rate per
 * sender; a camera belongs to the first channel that sent it; an
 * impostor's frames are dropped and said, until the owner is silent. */
static void test_floods(void)
{
	struct lcm_source_options o;
	struct lcm_source *s;
	struct lcm_source_stats st;
	struct frame_buf *out = calloc(1, sizeof(*out));
	char err[256], why[256];
	int64_t t0 = real_us(), t;
	int len, got = 0, got_a = 0;

	lcm_source_options_parse(&o, "memq://#cameras=2,fps=30,ring=64", why,
				 sizeof(why));
	s = lcm_source_open(&o, 0, err, sizeof(err));
	if (!CHECK(s != NULL, "open (%s)", s ? "ok" : err)) {
		free(out);
		return;
	}
	/* 50 000 frames claiming camera 0 within 1 s from one channel, and
	 * the real camera 0 on its own channel at 30 fps meanwhile */
	for (int i = 0; i < 50000; i++) {
		t = t0 + i * 20;	/* 1 s */
		if (i % 1667 == 0) {
			len = encode(0, t, i, 20);
			lcm_source_inject_channel(s, "MOCAP_CAMERA/a", msg,
						  (size_t)len, t);
		}
		len = encode(0, t, 1000000 + i, 20);
		lcm_source_inject_channel(s, "MOCAP_CAMERA/evil", msg,
					  (size_t)len, t);
		while (lcm_source_read(s, out) == 1) {
			got++;
			got_a += out->f.sequence < 1000000;
		}
	}
	lcm_source_get_stats(s, &st);
	CHECK(got_a == 30, "the real camera 0 (channel a, 30 fps): all 30 of "
	      "its frames through the flood (%d)", got_a);
	CHECK(got == got_a, "none of the 50 000 impostor frames reaches the "
	      "reader (%d)", got - got_a);
	CHECK(lcm_source_camera_owner(s, 0) == 0 &&
	      !strcmp(st.sender[0].channel, "MOCAP_CAMERA/a"),
	      "camera 0 belongs to the first channel that sent it (a)");
	CHECK(st.sender[1].drops[LCM_DROP_RATE] + 
	      st.sender[1].drops[LCM_DROP_IMPOSTOR] == 50000 &&
	      st.sender[1].drops[LCM_DROP_RATE] > 49000,
	      "the flood: held to the rate first (rate %lld, impostor %lld)",
	      (long long)st.sender[1].drops[LCM_DROP_RATE],
	      (long long)st.sender[1].drops[LCM_DROP_IMPOSTOR]);
	CHECK(strstr(st.last_why, "MOCAP_CAMERA/evil") != NULL,
	      "the refusal names the sender: %s", st.last_why);

	/* a second node sending camera 1 at 30 fps, slowly: impostor
	 * frames of camera 0 from it are said as such */
	t = t0 + 1000000;
	len = encode(0, t, 5, 20);
	lcm_source_inject_channel(s, "MOCAP_CAMERA/b", msg, (size_t)len, t);
	lcm_source_get_stats(s, &st);
	CHECK(st.sender[2].drops[LCM_DROP_IMPOSTOR] == 1 &&
	      strstr(st.last_why, "camera 0 belongs to MOCAP_CAMERA/a"),
	      "camera 0 from channel b while a sends it: impostor (%s)",
	      st.last_why);
	/* a silent for longer than LCM_SOURCE_REBIND_US: b may take over */
	t += LCM_SOURCE_REBIND_US + 1000;
	len = encode(0, t, 6, 20);
	lcm_source_inject_channel(s, "MOCAP_CAMERA/b", msg, (size_t)len, t);
	CHECK(lcm_source_read(s, out) == 1 && out->f.sequence == 6 &&
	      lcm_source_camera_owner(s, 0) == 2,
	      "once a has been silent %d s, camera 0 moves to b",
	      LCM_SOURCE_REBIND_US / 1000000);
	t += 33333;
	len = encode(0, t, 7, 20);
	lcm_source_inject_channel(s, "MOCAP_CAMERA/a", msg, (size_t)len, t);
	lcm_source_get_stats(s, &st);
	CHECK(st.sender[0].drops[LCM_DROP_IMPOSTOR] == 1,
	      "and a, back, is now the impostor");
	lcm_source_close(s);
	free(out);
}

int main(int argc, char **argv)
{
	uint64_t seed;

	test_private_netns(argv);
	seed = test_seed();
	test_options();
	test_validation(seed);
	test_senders();
	test_floods();
	test_bad_inputs();
	test_udpm();
	return test_done();
}
