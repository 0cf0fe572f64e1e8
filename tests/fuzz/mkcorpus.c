/*
 * mkcorpus.c - the seed corpora of the camera-frame fuzz targets
 * (tests/fuzz/corpus/camera_msg, .../lcm_source), made with mocapd's own
 * encoder (drivers/camera_msg.c) so that they follow camera_frame_t when it
 * changes: a seed whose fingerprint is stale is refused at its first eight
 * bytes, and the fuzzer then never gets deeper.
 *
 *   mkcorpus DIR          write DIR/camera_msg/ and DIR/lcm_source/
 *   mkcorpus --check DIR  exit 1 naming each committed seed that differs
 *                         from what would be written (make fuzz-corpus
 *                         remakes them), or that does not decode
 *
 * The seeds: skeleton-only frames of layout 20 and 25 (the Kinect SDK's
 * convention), raw images, LZ4 images with depth patches, a tracker's
 * skeleton (the body's convention, confidences), and a depth-only frame
 * (layout 0, no skeleton). Deterministic: no clock, no random seed.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "drivers/camera_msg.h"

static uint16_t depth[160 * 120];
static uint8_t colour[160 * 120 * 3];
static uint8_t buf[CAMERA_MSG_MAX_SIZE];
static uint8_t scratch[CAMERA_MSG_SCRATCH];
static uint8_t old[CAMERA_MSG_MAX_SIZE];

static void frame(struct camera_frame *f, int w, int h, int layout,
		  int convention)
{
	memset(f, 0, sizeof(*f));
	f->utime = 1767225600000000LL;
	f->sequence = 42;
	f->camera = 1;
	f->k = kinect_v1_intrinsics(w, h);
	f->face = FACE_FRONTAL;
	f->skel.layout = layout;
	f->skel.convention = (int8_t)convention;
	f->skel.confidence = layout ? (convention ? 0.75f : 1.0f) : 0.0f;
	for (int j = 0; j < layout; j++) {
		f->skel.joint[j].pos[0] = 0.02f * (float)(j - 10);
		f->skel.joint[j].pos[1] = 0.04f * (float)(j % 5 - 2);
		f->skel.joint[j].pos[2] = 2.5f;
		f->skel.joint[j].state = (int8_t)(j % 4 ? JOINT_TRACKED :
						  JOINT_INFERRED);
		f->skel.joint[j].conf = convention ? 0.5f + 0.02f * (float)j
						   : 0.0f;
	}
	for (int i = 0; i < w * h; i++) {
		depth[i] = (uint16_t)(2400 + (i % w) * 3 + (i / w) % 7);
		colour[3 * i] = (uint8_t)(i * 5);
		colour[3 * i + 1] = 120;
		colour[3 * i + 2] = (uint8_t)(i / w);
	}
	f->depth = depth;
	f->colour = colour;
}

struct seed {
	const char *name;
	int w, h, layout, convention, flags;
};

static const struct seed seeds[] = {
	{ "skeleton20.bin", 160, 120, 20, SKELETON_SENSOR, 0 },
	{ "skeleton25.bin", 160, 120, 25, SKELETON_SENSOR, 0 },
	{ "images_raw.bin", 8, 6, 20, SKELETON_SENSOR,
	  CAMERA_MSG_DEPTH | CAMERA_MSG_COLOUR },
	{ "lz4_patches.bin", 64, 48, 20, SKELETON_SENSOR,
	  CAMERA_MSG_DEPTH | CAMERA_MSG_COLOUR | CAMERA_MSG_LZ4 |
	  CAMERA_MSG_PATCHES },
	{ "tracker20.bin", 64, 48, 20, SKELETON_BODY, CAMERA_MSG_PATCHES },
	{ "depth_only.bin", 16, 12, 0, SKELETON_SENSOR, CAMERA_MSG_DEPTH },
};

static const char *const dirs[] = { "camera_msg", "lcm_source" };

int main(int argc, char **argv)
{
	static struct frame_buf fb;
	int check = argc == 3 && !strcmp(argv[1], "--check");
	const char *top = argc == 2 ? argv[1] : check ? argv[2] : NULL;
	int bad = 0, n = 0;

	if (!top) {
		fprintf(stderr, "usage: mkcorpus [--check] DIR\n");
		return 2;
	}
	fb.depth_cap = MOCAP_MAX_WIDTH * MOCAP_MAX_HEIGHT;
	fb.colour_cap = fb.depth_cap * 3;
	fb.depth_buf = malloc(fb.depth_cap * 2);
	fb.colour_buf = malloc(fb.colour_cap);
	for (size_t d = 0; d < sizeof(dirs) / sizeof(*dirs); d++) {
		char path[1024];

		snprintf(path, sizeof(path), "%s/%s", top, dirs[d]);
		if (!check)
			mkdir(path, 0755);
		for (size_t i = 0; i < sizeof(seeds) / sizeof(*seeds); i++) {
			const struct seed *s = &seeds[i];
			struct camera_frame f;
			char why[256];
			int len;
			FILE *fp;

			frame(&f, s->w, s->h, s->layout, s->convention);
			len = camera_msg_encode_packed(&f, s->flags, scratch,
						       sizeof(scratch), buf,
						       sizeof(buf));
			if (len < 0 || camera_msg_decode(buf, (size_t)len,
							 &fb, why,
							 sizeof(why)) < 0) {
				fprintf(stderr, "mkcorpus: %s: does not "
					"round-trip (%d)\n", s->name, len);
				return 1;
			}
			snprintf(path, sizeof(path), "%s/%s/%s", top, dirs[d],
				 s->name);
			n++;
			if (check) {
				size_t got = 0;

				fp = fopen(path, "rb");
				if (fp) {
					got = fread(old, 1, sizeof(old), fp);
					fclose(fp);
				}
				if (!fp || got != (size_t)len ||
				    memcmp(old, buf, got)) {
					printf("%s: stale or missing (make "
					       "fuzz-corpus)\n", path);
					bad++;
				}
				continue;
			}
			fp = fopen(path, "wb");
			if (!fp || fwrite(buf, 1, (size_t)len, fp) !=
					   (size_t)len || fclose(fp)) {
				fprintf(stderr, "mkcorpus: %s: %s\n", path,
					strerror(errno));
				return 1;
			}
		}
	}
	printf("%d seeds %s, %d stale\n", n, check ? "checked" : "written",
	       bad);
	free(fb.depth_buf);
	free(fb.colour_buf);
	return bad ? 1 : 0;
}
