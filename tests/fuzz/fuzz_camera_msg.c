/*
 * fuzz_camera_msg.c - the decode path of untrusted camera frames and
 * skeletons (drivers/camera_msg.c). Seeded with valid frames
 * (tests/fuzz/corpus/camera_msg) and tests/data/bad-inputs.
 */
#include <stdlib.h>

#include "drivers/camera_msg.h"
#include "fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static struct frame_buf fb;
	struct skeleton s;
	char why[256];

	if (!fb.depth_buf) {
		fb.depth_cap = MOCAP_MAX_WIDTH * MOCAP_MAX_HEIGHT;
		fb.colour_cap = fb.depth_cap * 3;
		fb.depth_buf = malloc(fb.depth_cap * 2);
		fb.colour_buf = malloc(fb.colour_cap);
	}
	camera_msg_decode(data, size, &fb, why, sizeof(why));
	skeleton_msg_decode(data, size, &s, NULL, NULL, NULL, NULL, NULL, why,
			    sizeof(why));
	return 0;
}
