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
 * (layout 0, no skeleton). And DIR/tracker/, the input of fuzz_tracker.c
 * (its header comment has the format): person-shaped scenes at 640x480,
 * 512x424 and 640x576 with their sensors' intrinsics, raw depth and colour
 * at 160x120, sizes beyond the bounds and negative, NaN focal lengths, a
 * frame without depth. Deterministic: no clock, no random seed.
 */
#include <errno.h>
#include <math.h>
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

/* fuzz_tracker.c's input: flags, int16 w h, float fx fy cx cy, payload. */
struct tseed {
	const char *name;
	int flags, w, h;
	float fx, fy, cx, cy;
	uint8_t scene[7];	/* the scene's parameters (flags bit 1) */
};

static const struct tseed tseeds[] = {
	{ "person640.bin", 2 | 1 | 3 << 3, 640, 480, 525, 525, 319.5f, 239.5f,
	  { 80, 120, 128, 128, 40, 1, 0 } },
	{ "person512.bin", 2 | 3 << 3, 512, 424, 365, 365, 255.5f, 211.5f,
	  { 60, 90, 128, 160, 30, 2, 0 } },
	{ "person640x576.bin", 2 | 1 | 3 << 3, 640, 576, 504, 504, 319.5f,
	  287.5f, { 100, 140, 100, 140, 60, 0, 20 } },
	{ "raw160.bin", 1, 160, 120, 131.25f, 131.25f, 79.5f, 59.5f, { 0 } },
	{ "beyond.bin", 0, 2000, 10, 525, 525, 999.5f, 4.5f, { 0 } },
	{ "negative.bin", 2, -640, 480, 525, 525, 319.5f, 239.5f, { 0 } },
	{ "nan.bin", 2 | 3 << 3, 640, 480, NAN, 525, 319.5f, 239.5f,
	  { 80, 120, 128, 128, 40, 1, 0 } },
	{ "nodepth.bin", 32, 640, 480, 525, 525, 319.5f, 239.5f, { 0 } },
};

/* One tracker seed's bytes into buf; its length. */
static size_t tseed_bytes(const struct tseed *t, uint8_t *b)
{
	float fl[4] = { t->fx, t->fy, t->cx, t->cy };
	size_t n = 0;

	b[n++] = (uint8_t)t->flags;
	b[n++] = (uint8_t)(t->w & 0xff);
	b[n++] = (uint8_t)((t->w >> 8) & 0xff);
	b[n++] = (uint8_t)(t->h & 0xff);
	b[n++] = (uint8_t)((t->h >> 8) & 0xff);
	for (int i = 0; i < 4; i++) {
		uint32_t u;

		memcpy(&u, &fl[i], 4);
		for (int k = 0; k < 4; k++)
			b[n++] = (uint8_t)(u >> (8 * k));
	}
	if (t->flags & 2) {
		memcpy(b + n, t->scene, sizeof(t->scene));
		n += sizeof(t->scene);
		for (int i = 0; i < 249; i++)	/* the holes' pattern */
			b[n++] = (uint8_t)(i * 37 + 11);
	} else {
		for (int i = 0; i < 512; i++)	/* raw depth 0.5..4.6 m */
			b[n++] = (uint8_t)(i & 1 ? 2 + (i * 7) % 16
						 : (i * 53) & 0xff);
	}
	return n;
}

/* Write or check one seed file. 1 if it was stale. */
static int seed_file(const char *path, const uint8_t *b, size_t len,
		     int check)
{
	FILE *fp;

	if (check) {
		size_t got = 0;

		fp = fopen(path, "rb");
		if (fp) {
			got = fread(old, 1, sizeof(old), fp);
			fclose(fp);
		}
		if (!fp || got != len || memcmp(old, b, got)) {
			printf("%s: stale or missing (make fuzz-corpus)\n",
			       path);
			return 1;
		}
		return 0;
	}
	fp = fopen(path, "wb");
	if (!fp || fwrite(b, 1, len, fp) != len || fclose(fp)) {
		fprintf(stderr, "mkcorpus: %s: %s\n", path, strerror(errno));
		exit(1);
	}
	return 0;
}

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
			bad += seed_file(path, buf, (size_t)len, check);
		}
	}
	{
		char path[1024];

		snprintf(path, sizeof(path), "%s/tracker", top);
		if (!check)
			mkdir(path, 0755);
		for (size_t i = 0; i < sizeof(tseeds) / sizeof(*tseeds); i++) {
			size_t len = tseed_bytes(&tseeds[i], buf);

			snprintf(path, sizeof(path), "%s/tracker/%s", top,
				 tseeds[i].name);
			n++;
			bad += seed_file(path, buf, len, check);
		}
	}
	printf("%d seeds %s, %d stale\n", n, check ? "checked" : "written",
	       bad);
	free(fb.depth_buf);
	free(fb.colour_buf);
	return bad ? 1 : 0;
}
