/*
 * fuzz_lcm_source.c - the decode path of remote camera frames in the "lcm"
 * source (drivers/lcm_source.c): the same function the LCM subscription
 * handler calls, on a memq:// source with a small ring, then read() so
 * accepted frames are copied out too. Seeded with valid frames
 * (tests/fuzz/corpus/lcm_source: skeleton-only, with raw and LZ4 images,
 * with depth patches) and tests/data/bad-inputs. Arrival time is taken from
 * the input's own utime field half the time, so the window checks pass and
 * the deeper paths run; a quarter of the inputs arrive on a channel named
 * by their own last bytes, so the per-sender table sees hostile names.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "drivers/lcm_source.h"
#include "fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static struct lcm_source *s;
	static struct frame_buf fb;
	int64_t utime = 0;
	char err[256];

	if (!s) {
		struct lcm_source_options o;

		lcm_source_options_default(&o);
		snprintf(o.url, sizeof(o.url), "memq://");
		o.ring = 4;
		s = lcm_source_open(&o, 1, err, sizeof(err));
		if (!s)
			abort();
		fb.depth_cap = MOCAP_MAX_WIDTH * MOCAP_MAX_HEIGHT;
		fb.colour_cap = fb.depth_cap * 3;
		fb.depth_buf = malloc(fb.depth_cap * 2);
		fb.colour_buf = malloc(fb.colour_cap);
	}
	if (size >= 16 && !(data[size - 1] & 1)) {
		for (int i = 8; i < 16; i++)	/* big-endian utime */
			utime = (int64_t)((uint64_t)utime << 8 | data[i]);
	}
	if (size >= 2 && (data[size - 1] & 2)) {
		/* the sender table: a channel named by the input's last bytes
		 * (any byte values; it fills, then "(other)" takes the rest) */
		char ch[80] = "MOCAP_CAMERA/";
		size_t n = size - 1 < 40 ? size - 1 : 40, at = strlen(ch);

		for (size_t i = 0; i < n && data[size - 2 - i]; i++)
			ch[at++] = (char)data[size - 2 - i];
		ch[at] = '\0';
		lcm_source_inject_channel(s, ch, data, size, utime);
	} else {
		lcm_source_inject(s, data, size, utime);
	}
	while (lcm_source_read(s, &fb) == 1)
		;
	return 0;
}
