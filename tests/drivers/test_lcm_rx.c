/*
 * test_lcm_rx.c - mocapd's own udpm receiver (drivers/lcm_rx.h): the
 * header checks, the channel regex, the per-address budget and the
 * fragment reassembly on injected datagrams; then the real wire: liblcm's
 * own publisher in another process sends a short message, a 300 kB
 * fragmented one and traffic on other channels over udpm multicast in a
 * private network namespace, and what arrives is byte for byte what was
 * sent. Last, a forger of a node's channel from another address is
 * another sender in the lcm source (lcm_source_inject_from): refused as
 * an impostor, the owner's frames still pass.
 */
#include <arpa/inet.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "drivers/camera_msg.h"
#include "drivers/clock.h"
#include "drivers/lcm_rx.h"
#include "drivers/lcm_source.h"
#include "tests/harness.h"

#define URL "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
#define BIG (300 * 1024)

struct got {
	int n, short_ok, good, evil;
	char channel[64];
	size_t len;
	uint8_t data[BIG];
	uint16_t port;
};

static void on_msg(void *u, const struct lcm_rx_msg *m)
{
	struct got *g = u;

	g->n++;
	snprintf(g->channel, sizeof(g->channel), "%s", m->channel);
	g->len = m->len < BIG ? m->len : BIG;
	memcpy(g->data, m->data, g->len);
	g->port = m->port;
	g->good += !strcmp(m->channel, "MOCAP_CAMERA/good");
	g->evil += !strcmp(m->channel, "MOCAP_CAMERA/evil");
	/* the wire test's short message, before a later one overwrites it */
	if (!strcmp(m->channel, "MOCAP_CAMERA/node1") && m->len == 500) {
		g->short_ok = 1;
		for (size_t i = 0; i < 500; i++)
			g->short_ok &= m->data[i] == (uint8_t)(i * 31 + (i >> 9));
	}
}

static size_t pkt_short(uint8_t *b, uint32_t seq, const char *ch,
			const void *d, size_t n)
{
	uint32_t h[2] = { htonl(0x4c433032), htonl(seq) };
	size_t cl = strlen(ch) + 1;

	memcpy(b, h, 8);
	memcpy(b + 8, ch, cl);
	memcpy(b + 8 + cl, d, n);
	return 8 + cl + n;
}

static size_t pkt_frag(uint8_t *b, uint32_t seq, uint32_t size, uint32_t off,
		       uint16_t no, uint16_t nf, const char *ch, const void *d,
		       size_t n)
{
	uint32_t h[4] = { htonl(0x4c433033), htonl(seq), htonl(size),
			  htonl(off) };
	uint16_t f[2] = { htons(no), htons(nf) };
	size_t at = 20;

	memcpy(b, h, 16);
	memcpy(b + 16, f, 4);
	if (ch) {
		memcpy(b + at, ch, strlen(ch) + 1);
		at += strlen(ch) + 1;
	}
	memcpy(b + at, d, n);
	return at + n;
}

static void test_injected(void)
{
	static struct got g;
	static uint8_t b[70000], payload[3000];
	struct lcm_rx_options o = { .url = "none",
				    .channel = "MOCAP_CAMERA(/.+)?",
				    .max_msg = 100000, .frag_slots = 2,
				    .peer_rate = 10, .peer_burst = 3 };
	char err[256];
	struct lcm_rx *rx = lcm_rx_open(&o, err, sizeof(err));
	struct lcm_rx_stats st;
	const uint32_t a = htonl(0x7f000001);
	int64_t t = 1000000;
	size_t n;

	if (!CHECK(rx != NULL, "open without a socket (%s)", rx ? "ok" : err))
		return;
	for (size_t i = 0; i < sizeof(payload); i++)
		payload[i] = (uint8_t)(i * 7);
	n = pkt_short(b, 1, "MOCAP_CAMERA/a", payload, 100);
	lcm_rx_inject(rx, b, n, a, htons(1), t, on_msg, &g);
	CHECK(g.n == 1 && !strcmp(g.channel, "MOCAP_CAMERA/a") && g.len == 100 &&
	      !memcmp(g.data, payload, 100), "a short message is delivered "
	      "with its channel and bytes");
	n = pkt_short(b, 2, "MOCAP_CAMERAS", payload, 10);
	lcm_rx_inject(rx, b, n, a, htons(1), t, on_msg, &g);
	n = pkt_short(b, 3, "XMOCAP_CAMERA", payload, 10);
	lcm_rx_inject(rx, b, n, a, htons(1), t, on_msg, &g);
	n = pkt_short(b, 4, "MOCAP_CAMERA/", payload, 10);
	lcm_rx_inject(rx, b, n, a, htons(1), t, on_msg, &g);
	CHECK(g.n == 1, "channels the anchored regex does not match are not "
	      "delivered (MOCAP_CAMERAS, XMOCAP_CAMERA, MOCAP_CAMERA/)");
	lcm_rx_inject(rx, "LC02abc", 7, a, htons(1), t, on_msg, &g);
	memset(b, 'A', 200);
	n = pkt_short(b, 5, "", payload, 0);
	memset(b + 8, 'M', 100);	/* a name of 100 bytes, no NUL */
	lcm_rx_inject(rx, b, 108, a, htons(1), t, on_msg, &g);
	/* 12 bytes that are not LCM: no LC02/LC03 magic */
	lcm_rx_inject(rx, "NOT-LCM-DATA", 12, a, htons(1), t, on_msg, &g);
	lcm_rx_get_stats(rx, &st);
	CHECK(g.n == 1 && st.bad == 3 && st.other == 3,
	      "too short, unterminated name and bad magic: counted as not "
	      "LCM (%lld), other channels counted (%lld)", (long long)st.bad,
	      (long long)st.other);
	/* budget: burst 3, 10 a second, per address and port */
	for (int i = 0; i < 10; i++) {
		n = pkt_short(b, 10 + (uint32_t)i, "MOCAP_CAMERA", payload, 4);
		lcm_rx_inject(rx, b, n, a, htons(2), t, on_msg, &g);
	}
	CHECK(g.n == 4, "a sender may send its burst (3) at once, no more "
	      "(%d delivered of 10)", g.n - 1);
	n = pkt_short(b, 30, "MOCAP_CAMERA", payload, 4);
	lcm_rx_inject(rx, b, n, a, htons(3), t, on_msg, &g);
	CHECK(g.n == 5 && g.port == htons(3), "another port is another "
	      "sender with its own budget");
	lcm_rx_inject(rx, b, n, a, htons(2), t + 110000, on_msg, &g);
	CHECK(g.n == 6, "after 110 ms at 10 a second, one more");
	/* fragments: 3000 bytes in 3 */
	t += 1000000;
	n = pkt_frag(b, 40, 3000, 0, 0, 3, "MOCAP_CAMERA/b", payload, 1000);
	lcm_rx_inject(rx, b, n, a, htons(4), t, on_msg, &g);
	n = pkt_frag(b, 40, 3000, 1000, 1, 3, NULL, payload + 1000, 1000);
	lcm_rx_inject(rx, b, n, a, htons(4), t, on_msg, &g);
	CHECK(g.n == 6, "nothing before the last fragment");
	lcm_rx_inject(rx, b, n, a, htons(4), t, on_msg, &g);
	CHECK(g.n == 6, "a repeated fragment ends the message, not completes it");
	n = pkt_frag(b, 41, 3000, 0, 0, 3, "MOCAP_CAMERA/b", payload, 1000);
	lcm_rx_inject(rx, b, n, a, htons(4), t, on_msg, &g);
	n = pkt_frag(b, 41, 3000, 2000, 2, 3, NULL, payload + 2000, 1000);
	lcm_rx_inject(rx, b, n, a, htons(4), t, on_msg, &g);
	n = pkt_frag(b, 41, 3000, 1000, 1, 3, NULL, payload + 1000, 1000);
	lcm_rx_inject(rx, b, n, a, htons(4), t, on_msg, &g);
	CHECK(g.n == 7 && g.len == 3000 && !memcmp(g.data, payload, 3000) &&
	      !strcmp(g.channel, "MOCAP_CAMERA/b"), "three fragments, out of "
	      "order after the first, make the message byte for byte");
	n = pkt_frag(b, 42, 3000, 2500, 1, 3, NULL, payload, 1000);
	lcm_rx_inject(rx, b, n, a, htons(4), t, on_msg, &g);
	n = pkt_frag(b, 43, 3000, 0, 0, 3, "MOCAP_CAMERA/b", payload, 1000);
	lcm_rx_inject(rx, b, n, a, htons(4), t, on_msg, &g);
	n = pkt_frag(b, 43, 3000, 2500, 1, 3, NULL, payload, 1000);
	lcm_rx_inject(rx, b, n, a, htons(4), t, on_msg, &g);
	n = pkt_frag(b, 44, 200000, 0, 0, 4, "MOCAP_CAMERA/b", payload, 1000);
	lcm_rx_inject(rx, b, n, a, htons(4), t, on_msg, &g);
	n = pkt_frag(b, 45, 3000, 0, 5, 3, "MOCAP_CAMERA/b", payload, 1000);
	lcm_rx_inject(rx, b, n, a, htons(4), t, on_msg, &g);
	lcm_rx_get_stats(rx, &st);
	CHECK(g.n == 7 && st.bad == 3 + 4, "a fragment beyond the size, "
	      "a message above max_msg, fragment_no >= fragments: refused, "
	      "counted (%lld)", (long long)st.bad);
	/* three senders, two slots: the oldest unfinished is given up */
	for (int s = 0; s < 3; s++) {
		n = pkt_frag(b, 50, 2000, 0, 0, 2, "MOCAP_CAMERA/c", payload,
			     1000);
		lcm_rx_inject(rx, b, n, a, htons(10 + (uint16_t)s),
			      t + s, on_msg, &g);
	}
	for (int s = 0; s < 3; s++) {
		n = pkt_frag(b, 50, 2000, 1000, 1, 2, NULL, payload + 1000,
			     1000);
		lcm_rx_inject(rx, b, n, a, htons(10 + (uint16_t)s),
			      t + 10, on_msg, &g);
	}
	lcm_rx_get_stats(rx, &st);
	CHECK(g.n == 9 && st.lost >= 1, "two slots, three senders: two "
	      "messages complete, the oldest is lost and counted (%d, lost "
	      "%lld)", g.n - 7, (long long)st.lost);
	lcm_rx_close(rx);
}

/* any_rate's bucket: any_burst datagrams of anything at once, then
 * refused, and blocked after LCM_RX_BLOCK_AFTER refusals; without
 * any_burst the bucket is a second's any_rate, as it was. */
static void test_any_burst(void)
{
	static struct got g;
	static uint8_t b[200];
	const double bursts[2] = { 50, 0 };
	const uint32_t a = htonl(0x7f000001);

	for (int k = 0; k < 2; k++) {
		struct lcm_rx_options o = { .url = "none",
					    .channel = "MOCAP_TRIGGER",
					    .max_msg = 65536, .frag_slots = 1,
					    .any_rate = 2000,
					    .any_burst = bursts[k] };
		struct lcm_rx_stats st;
		char err[256];
		struct lcm_rx *rx = lcm_rx_open(&o, err, sizeof(err));
		size_t n = pkt_short(b, 1, "MOCAP_TRIGGER", "x", 1);

		if (!CHECK(rx != NULL, "open (%s)", rx ? "ok" : err))
			return;
		memset(&g, 0, sizeof(g));
		/* 1000 at one instant, as a flood's first millisecond */
		for (int i = 0; i < 1000; i++)
			lcm_rx_inject(rx, b, n, a, htons(7), 5000000, on_msg,
				      &g);
		lcm_rx_get_stats(rx, &st);
		if (k == 0)
			CHECK(g.n == 50 && st.over_budget == 950 &&
			      st.blocked == 1, "any_burst 50: 50 of 1000 at "
			      "once delivered (%d), 950 refused (%lld), the "
			      "sender blocked (%lld)", g.n,
			      (long long)st.over_budget,
			      (long long)st.blocked);
		else
			CHECK(g.n == 1000 && st.over_budget == 0,
			      "any_burst 0: the bucket is any_rate (2000): "
			      "1000 at once delivered (%d)", g.n);
		lcm_rx_close(rx);
	}
}

static void test_wire(void)
{
	static struct got g;
	static uint8_t big[BIG];
	struct lcm_rx_options o = { .url = URL, .channel = "MOCAP_CAMERA(/.+)?",
				    .max_msg = 1 << 20, .frag_slots = 2 };
	char err[256];
	struct lcm_rx *rx = lcm_rx_open(&o, err, sizeof(err));
	int64_t end;
	int ok_short = 0, ok_big = 0, status = -1;
	pid_t pid;

	if (!CHECK(rx != NULL, "open on udpm (%s)", rx ? "ok" : err))
		return;
	for (size_t i = 0; i < BIG; i++)
		big[i] = (uint8_t)(i * 31 + (i >> 9));
	pid = fork();
	if (pid == 0) {
		lcm_t *pub = lcm_create(URL);

		usleep(100000);
		for (int i = 0; pub && i < 100; i++)
			lcm_publish(pub, i & 1 ? "NOT_OURS" : "FRESH_NAME_X",
				    big, 64);
		if (pub) {
			lcm_publish(pub, "MOCAP_CAMERA/node1", big, 500);
			lcm_publish(pub, "MOCAP_CAMERA/node2", big, BIG);
			lcm_destroy(pub);
		}
		_exit(pub ? 0 : 1);
	}
	end = mono_us() + 3000000;
	while ((!ok_short || !ok_big) && mono_us() < end) {
		struct pollfd p = { lcm_rx_fileno(rx), POLLIN, 0 };
		int before = g.n;

		poll(&p, 1, 100);
		lcm_rx_handle(rx, on_msg, &g, 64);
		ok_short = g.short_ok;
		if (g.n > before && !strcmp(g.channel, "MOCAP_CAMERA/node2"))
			ok_big = g.len == BIG && !memcmp(g.data, big, BIG);
	}
	waitpid(pid, &status, 0);
	CHECK(WIFEXITED(status) && WEXITSTATUS(status) == 0,
	      "liblcm's publisher ran in another process");
	CHECK(ok_short, "liblcm's short message arrives byte for byte");
	CHECK(ok_big, "liblcm's 300 kB message, in %d fragments, arrives "
	      "byte for byte", BIG / 65487 + 1);
	CHECK(g.n == 2, "the 100 messages on other channels are not "
	      "delivered (%d delivered)", g.n);
	lcm_rx_close(rx);
}

/* A sender far over its budget is dropped in the kernel (the socket's BPF
 * filter): the flood is no longer read at all, another sender still is,
 * and after LCM_RX_BLOCK_US the blocked one is heard again. */
static void test_block(void)
{
	static struct got g;
	struct lcm_rx_options o = { .url = URL, .channel = "MOCAP_CAMERA(/.+)?",
				    .max_msg = 65536, .frag_slots = 1,
				    .peer_rate = 300, .peer_burst = 10 };
	struct lcm_rx_stats st;
	char err[256];
	struct lcm_rx *rx = lcm_rx_open(&o, err, sizeof(err));
	int status = -1, evil_early = 0;
	int64_t end, t_late = mono_us() + 1700000;
	pid_t pid;

	if (!CHECK(rx != NULL, "open with a budget (%s)", rx ? "ok" : err))
		return;
	pid = fork();
	if (pid == 0) {
		lcm_t *flood = lcm_create(URL), *node = lcm_create(URL);
		uint8_t b[100] = { 0 };
		struct timespec gap = { 0, 1000000 };

		usleep(100000);
		/* 20 000 in 0.2 s or more from one socket; the node, 50 in
		 * the same time: 250 a second at most */
		for (int i = 0; flood && node && i < 20000; i++) {
			lcm_publish(flood, "MOCAP_CAMERA/evil", b, sizeof(b));
			if (i % 400 == 0)
				lcm_publish(node, "MOCAP_CAMERA/good", b, 10);
			if (i % 100 == 0)	/* 0.2 s of flood at least */
				nanosleep(&gap, NULL);
		}
		usleep(1500000);	/* the block is lifted ... */
		for (int i = 0; flood && i < 5; i++)	/* ... it is heard */
			lcm_publish(flood, "MOCAP_CAMERA/evil", b, sizeof(b));
		_exit(flood && node ? 0 : 1);
	}
	end = mono_us() + 4000000;
	while (mono_us() < end) {
		struct pollfd p = { lcm_rx_fileno(rx), POLLIN, 0 };

		poll(&p, 1, 50);
		lcm_rx_handle(rx, on_msg, &g, 256);
		if (mono_us() > t_late && !evil_early)
			evil_early = g.evil;
		if (waitpid(pid, &status, WNOHANG) == pid) {
			usleep(100000);
			lcm_rx_handle(rx, on_msg, &g, 256);
			break;
		}
	}
	lcm_rx_get_stats(rx, &st);
	CHECK(WIFEXITED(status) && WEXITSTATUS(status) == 0,
	      "the flooding process ran");
	CHECK(st.blocked >= 1 && !st.filter_errors, "the flooder was blocked "
	      "in the kernel (%lld times, %lld filter errors)",
	      (long long)st.blocked, (long long)st.filter_errors);
	CHECK(st.datagrams < 20000 / 2, "so most of its 20 000 datagrams were "
	      "never read (%lld read)", (long long)st.datagrams);
	CHECK(g.good >= 45, "the other sender's 50 messages got through (%d)",
	      g.good);
	CHECK(g.evil == evil_early + 5, "after the block's second, the "
	      "flooder is heard again (%d of its last 5)", g.evil - evil_early);
	lcm_rx_close(rx);
}

static void test_forger(void)
{
	struct lcm_source_options o;
	struct lcm_source *s;
	struct lcm_source_stats st;
	static struct frame_buf out;
	static uint8_t msg[8192];
	char err[256], why[256];
	int64_t t0 = real_us();
	int len, got = 0;
	const uint32_t a = htonl(0x7f000001);

	lcm_source_options_parse(&o, "memq://#cameras=1,fps=30", why,
				 sizeof(why));
	s = lcm_source_open(&o, 0, err, sizeof(err));
	if (!CHECK(s != NULL, "open (%s)", s ? "ok" : err))
		return;
	for (int i = 0; i < 30; i++) {
		struct camera_frame f;
		int64_t t = t0 + i * 33333;

		memset(&f, 0, sizeof(f));
		f.camera = 0;
		f.utime = t;
		f.sequence = i;
		f.k.fx = f.k.fy = 285;
		f.k.cx = 160;
		f.k.cy = 120;
		f.k.width = 320;
		f.k.height = 240;
		len = camera_msg_encode(&f, 0, msg, sizeof(msg));
		lcm_source_inject_from(s, "MOCAP_CAMERA/n", a, htons(1000), msg,
				       (size_t)len, t);
		/* the forger: the same channel, another port, 10x as often */
		for (int k = 0; k < 10; k++)
			lcm_source_inject_from(s, "MOCAP_CAMERA/n", a,
					       htons(2000), msg, (size_t)len,
					       t + k);
		while (lcm_source_read(s, &out) == 1)
			got++;
	}
	lcm_source_get_stats(s, &st);
	CHECK(got == 30, "all 30 of the owner's frames pass (%d)", got);
	CHECK(st.nsenders == 2 && !strcmp(st.sender[0].channel,
					  "MOCAP_CAMERA/n") &&
	      !strcmp(st.sender[1].channel, "MOCAP_CAMERA/n@127.0.0.1:2000"),
	      "the forger is a sender of its own, named by its address (%s)",
	      st.sender[1].channel);
	CHECK(st.sender[1].accepted == 0 && st.sender[1].dropped == 300,
	      "and none of its 300 frames passes (%lld impostor, %lld rate)",
	      (long long)st.sender[1].drops[LCM_DROP_IMPOSTOR],
	      (long long)st.sender[1].drops[LCM_DROP_RATE]);
	lcm_source_close(s);
}

int main(int argc, char **argv)
{
	test_private_netns(argv);
	test_injected();
	test_any_burst();
	test_wire();
	test_block();
	test_forger();
	return test_done();
}
