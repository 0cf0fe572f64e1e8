/*
 * fuzz_gate.c - the plausibility gate (daemon/gate.h) on frames made of
 * the input's bytes: camera id, utime (any int64, the ends included),
 * layout, joint states and positions (any float: NaN, inf, denormals), so
 * the time mapping's arithmetic and the joint checks see what no decoder
 * would pass and more. One gate for the whole run: its state (the
 * stream's time, each camera's mapping and last joints) carries over from
 * input to input, as it does over a stream. Under make asan: no overflow,
 * no out-of-range access.
 */
#include <stdlib.h>
#include <string.h>

#include "daemon/gate.h"
#include "fuzz.h"

static size_t take(const uint8_t *d, size_t n, size_t at, void *out,
		   size_t len)
{
	memset(out, 0, len);
	if (at < n)
		memcpy(out, d + at, n - at < len ? n - at : len);
	return at + len;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static struct gate *g;
	static int64_t now = 1;
	struct camera_frame f;
	size_t at = 0;
	uint8_t b = 0;

	if (!g && !(g = gate_create(4, 33333)))
		abort();
	memset(&f, 0, sizeof(f));
	at = take(data, size, at, &b, 1);
	f.camera = b % 6;		/* 4 and 5: outside the rig */
	at = take(data, size, at, &f.utime, sizeof(f.utime));
	at = take(data, size, at, &b, 1);
	f.skel.layout = b & 1 ? SKELETON_LAYOUT_V2 : SKELETON_LAYOUT_V1;
	if (b & 2)
		f.skel.layout = 0;
	for (int j = 0; j < SKELETON_MAX_JOINTS; j++) {
		at = take(data, size, at, &b, 1);
		f.skel.joint[j].state = (int8_t)(b % 3);
		at = take(data, size, at, f.skel.joint[j].pos,
			  sizeof(f.skel.joint[j].pos));
	}
	now += 1000 + (int64_t)(size & 0xffff) * 100;
	gate_frame(g, &f, now);
	return 0;
}
