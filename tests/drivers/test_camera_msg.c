/*
 * test_camera_msg.c - camera frames and skeletons through their LCM form.
 *
 * Round trips against the generated code, then hostile bytes: every
 * truncation of a valid message, lying length fields (the bad-inputs
 * README's negative n), NaN positions, unknown layouts, bad fingerprints,
 * conventions and confidences out of range. Each must come back as
 * -EBADMSG with a message, never a crash. A frame without a skeleton
 * (layout 0: a depth-only camera) encodes and decodes; the skeleton's
 * convention, confidence and per-joint conf (as joint_t.score) cross.
 */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "drivers/camera_msg.h"
#include "mocap_camera_frame_t.h"
#include "mocap_skeleton_t.h"
#include "tests/harness.h"

#define W 64
#define H 48

static uint16_t depth[W * H];
static uint8_t colour[W * H * 3];

static void make_frame(struct camera_frame *f, uint64_t *rng)
{
	memset(f, 0, sizeof(*f));
	f->utime = 1700000000000000LL;
	f->sequence = 42;
	f->camera = 3;
	f->k = kinect_v1_intrinsics(W, H);
	f->skel.layout = 20;
	f->skel.convention = SKELETON_BODY;
	f->skel.confidence = 0.8125f;
	f->face = FACE_FRONTAL;
	for (int j = 0; j < 20; j++) {
		f->skel.joint[j].conf = (float)j / 20.0f;
		for (int k = 0; k < 3; k++) {
			*rng = *rng * 6364136223846793005ULL + 1442695040888963407ULL;
			f->skel.joint[j].pos[k] = (float)(*rng >> 40) / 1e7f;
		}
		f->skel.joint[j].state = (int8_t)(j % 3);
	}
	for (int i = 0; i < W * H; i++)
		depth[i] = (uint16_t)(500 + i % 3000);
	for (int i = 0; i < W * H * 3; i++)
		colour[i] = (uint8_t)(i * 7);
	f->depth = depth;
	f->colour = colour;
}

static struct frame_buf out;

static int decode(const uint8_t *b, size_t n, char *why, size_t wl)
{
	return camera_msg_decode(b, n, &out, why, wl);
}

int main(void)
{
	static uint8_t buf[CAMERA_MSG_MAX_SIZE];
	uint64_t rng = test_seed();
	struct camera_frame f;
	char why[256];
	int len, rc;

	out.depth_cap = MOCAP_MAX_WIDTH * MOCAP_MAX_HEIGHT;
	out.colour_cap = out.depth_cap * 3;
	out.depth_buf = malloc(out.depth_cap * 2);
	out.colour_buf = malloc(out.colour_cap);

	make_frame(&f, &rng);
	len = camera_msg_encode(&f, CAMERA_MSG_DEPTH | CAMERA_MSG_COLOUR, buf,
				sizeof(buf));
	CHECK(len > W * H * 5, "encode with images gives %d bytes", len);

	/* The generated decoder agrees with what we encoded. */
	mocap_camera_frame_t m;
	rc = mocap_camera_frame_t_decode(buf, 0, len, &m);
	CHECK(rc == len, "generated decoder reads all %d bytes (%d)", len, rc);
	CHECK(m.camera == 3 && m.width == W && m.height == H &&
	      m.depth_size == W * H * 2 && m.colour_size == W * H * 3,
	      "generated decoder sees camera, size and image lengths");
	CHECK(rc >= 0 && memcmp(m.depth, depth, sizeof(depth)) == 0,
	      "raw depth is little-endian uint16 on the wire");
	rc = decode(buf, (size_t)len, why, sizeof(why));
	CHECK(rc == 0, "validated decode of a good frame (%s)",
	      rc ? why : "ok");
	CHECK(out.f.camera == 3 && out.f.sequence == 42 &&
	      out.f.utime == f.utime && out.f.k.width == W &&
	      out.f.face == FACE_FRONTAL, "header fields round-trip");
	CHECK(memcmp(out.f.skel.joint, f.skel.joint,
		     sizeof(f.skel.joint[0]) * 20) == 0,
	      "all 20 joints round-trip exactly");
	CHECK(out.f.skel.convention == SKELETON_BODY &&
	      out.f.skel.confidence == 0.8125f && out.f.skel.joint[7].conf ==
	      7.0f / 20.0f, "the skeleton's convention (%d), confidence (%g) "
	      "and each joint's conf (joint 7: %g) round-trip",
	      out.f.skel.convention, (double)out.f.skel.confidence,
	      (double)out.f.skel.joint[7].conf);
	CHECK(m.skeleton_convention == 1 && m.skeleton_confidence == 0.8125f &&
	      m.skeleton.joints[7].score == 7.0f / 20.0f, "... as any LCM "
	      "client reads them: skeleton_convention, skeleton_confidence, "
	      "joints[j].score");
	CHECK(out.f.depth && memcmp(out.f.depth, depth, sizeof(depth)) == 0,
	      "depth image round-trips");
	CHECK(out.f.colour && memcmp(out.f.colour, colour, sizeof(colour)) == 0,
	      "colour image round-trips");
	mocap_camera_frame_t_decode_cleanup(&m);

	/* Every truncation is an error with a message, not a crash. */
	int all_bad = 1, all_said = 1;
	for (int n = 0; n < len; n++) {
		why[0] = '\0';
		if (decode(buf, (size_t)n, why, sizeof(why)) != -EBADMSG)
			all_bad = 0;
		if (!why[0])
			all_said = 0;
	}
	CHECK(all_bad, "every one of the %d truncations is -EBADMSG", len);
	CHECK(all_said, "every truncation says why");

	/* Skeleton-only frame: find the depth_size field and lie in it. */
	len = camera_msg_encode(&f, 0, buf, sizeof(buf));
	CHECK(len > 0 && len < 1024, "skeleton-only frame is %d bytes", len);
	int off_depth_size = 8 + 8 + 8 + 1 + 16 + 4 + 476 - 8 + 1 + 1;
	int32_t lies[] = { -20, -1, INT32_MAX, W * H * 2 + 1, 100 };
	for (size_t i = 0; i < sizeof(lies) / sizeof(lies[0]); i++) {
		uint8_t b2[2048];
		uint32_t v = (uint32_t)lies[i];

		memcpy(b2, buf, (size_t)len);
		b2[off_depth_size] = (uint8_t)(v >> 24);
		b2[off_depth_size + 1] = (uint8_t)(v >> 16);
		b2[off_depth_size + 2] = (uint8_t)(v >> 8);
		b2[off_depth_size + 3] = (uint8_t)v;
		rc = decode(b2, (size_t)len, why, sizeof(why));
		CHECK(rc == -EBADMSG && strstr(why, "depth"),
		      "depth_size = %d is refused naming the field: %s",
		      lies[i], why);
	}

	/* NaN position, bad state, bad layout, bad fingerprint. */
	make_frame(&f, &rng);
	f.skel.joint[5].pos[1] = NAN;
	len = camera_msg_encode(&f, 0, buf, sizeof(buf));
	rc = decode(buf, (size_t)len, why, sizeof(why));
	CHECK(rc == -EBADMSG && strstr(why, "joints[5]"),
	      "a NaN joint is refused naming the joint: %s", why);
	make_frame(&f, &rng);
	f.skel.joint[2].state = 7;
	len = camera_msg_encode(&f, 0, buf, sizeof(buf));
	rc = decode(buf, (size_t)len, why, sizeof(why));
	CHECK(rc == -EBADMSG && strstr(why, "state"),
	      "tracking state 7 is refused: %s", why);
	make_frame(&f, &rng);
	len = camera_msg_encode(&f, 0, buf, sizeof(buf));
	buf[0] ^= 0x55;
	rc = decode(buf, (size_t)len, why, sizeof(why));
	CHECK(rc == -EBADMSG && strstr(why, "fingerprint"),
	      "a foreign type's fingerprint is refused: %s", why);
	make_frame(&f, &rng);
	f.camera = 9;
	CHECK(camera_msg_encode(&f, 0, buf, sizeof(buf)) == -EINVAL,
	      "encode refuses camera 9");
	make_frame(&f, &rng);
	f.skel.layout = 17;
	CHECK(camera_msg_encode(&f, 0, buf, sizeof(buf)) == -EINVAL,
	      "encode refuses layout 17");

	/* No skeleton: a depth-only camera (layout 0). */
	make_frame(&f, &rng);
	memset(&f.skel, 0, sizeof(f.skel));
	len = camera_msg_encode(&f, CAMERA_MSG_DEPTH, buf, sizeof(buf));
	CHECK(len > W * H * 2, "a depth-only frame (layout 0) encodes (%d "
	      "bytes)", len);
	rc = decode(buf, (size_t)len, why, sizeof(why));
	CHECK(rc == 0 && out.f.skel.layout == 0 && out.f.depth &&
	      memcmp(out.f.depth, depth, sizeof(depth)) == 0 && !out.f.colour,
	      "... and decodes: layout 0, its depth (%s)", rc ? why : "ok");
	rc = mocap_camera_frame_t_decode(buf, 0, len, &m);
	CHECK(rc == len && m.skeleton.layout == 0 &&
	      m.skeleton.joints[0].state == 0 && m.skeleton_confidence == 0,
	      "any LCM client reads layout 0, zero joints, confidence 0");
	if (rc >= 0)
		mocap_camera_frame_t_decode_cleanup(&m);
	{
		mocap_skeleton_t sk;
		struct skeleton s0;

		memset(&sk, 0, sizeof(sk));
		rc = mocap_skeleton_t_encode(buf, 0, (int)sizeof(buf), &sk);
		CHECK(rc > 0 && skeleton_msg_decode(buf, (size_t)rc, &s0,
						    NULL, NULL, NULL, NULL,
						    NULL, why, sizeof(why)) ==
		      -EBADMSG && strstr(why, "layout = 0"),
		      "but a skeleton_t message of layout 0 (MOCAP_SKELETON, "
		      "MOCAP_TRUTH) is refused: %s", why);
	}

	/* The skeleton's convention and confidence, each joint's score. */
	{
		struct { int conv; float conf, score; const char *field; }
		bad[] = {
			{ 2, 0.5f, 0.5f, "skeleton_convention = 2" },
			{ -1, 0.5f, 0.5f, "skeleton_convention = -1" },
			{ 1, 1.5f, 0.5f, "skeleton_confidence = 1.5" },
			{ 1, NAN, 0.5f, "skeleton_confidence = nan" },
			{ 1, -0.25f, 0.5f, "skeleton_confidence = -0.25" },
			{ 1, 0.5f, -0.5f, "joints[4].score = -0.5" },
			{ 1, 0.5f, 2.0f, "joints[4].score = 2" },
		};

		for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
			make_frame(&f, &rng);
			f.skel.convention = (int8_t)bad[i].conv;
			f.skel.confidence = bad[i].conf;
			f.skel.joint[4].conf = bad[i].score;
			len = camera_msg_encode(&f, 0, buf, sizeof(buf));
			why[0] = '\0';
			rc = decode(buf, (size_t)len, why, sizeof(why));
			CHECK(rc == -EBADMSG && strstr(why, bad[i].field),
			      "%s is refused naming it: %s", bad[i].field,
			      why);
		}
	}

	/* Depth patches: the bounded depth summary of a capture node. */
	{
		static uint8_t scratch[CAMERA_MSG_SCRATCH];
		int r = CAMERA_MSG_PATCH_RADIUS, inside = 1, outside = 1;

		make_frame(&f, &rng);
		for (int j = 0; j < 20; j++) {	/* joints in front, in view */
			f.skel.joint[j].pos[0] = 0.02f * (float)(j - 10);
			f.skel.joint[j].pos[1] = 0.03f * (float)(j % 5 - 2);
			f.skel.joint[j].pos[2] = 2.0f;
			f.skel.joint[j].state = JOINT_TRACKED;
		}
		len = camera_msg_encode_packed(&f, CAMERA_MSG_PATCHES, scratch,
					       sizeof(scratch), buf,
					       sizeof(buf));
		CHECK(len > 0 && len < 16000, "skeleton + 25 patches of "
		      "15x15: %d bytes (raw depth alone: %d)", len, W * H * 2);
		rc = decode(buf, (size_t)len, why, sizeof(why));
		CHECK(rc == 0 && out.f.depth && !out.f.colour,
		      "a frame with patches decodes to a depth image (%s)",
		      rc ? why : "ok");
		for (int v = 0; rc == 0 && v < H; v++) {
			for (int u = 0; u < W; u++) {
				int near = 0;
				for (int j = 0; j < 20 && !near; j++) {
					float fu = -1e9f, fv = -1e9f;
					camera_project(&f.k, f.skel.joint[j].pos,
						       &fu, &fv);
					near = abs(u - (int)lrintf(fu)) <= r &&
					       abs(v - (int)lrintf(fv)) <= r;
				}
				uint16_t d = out.f.depth[v * W + u];
				if (near && d != depth[v * W + u])
					inside = 0;
				if (!near && d != 0)
					outside = 0;
			}
		}
		CHECK(inside, "inside every joint's 15x15 window the depth is "
		      "the sensor's");
		CHECK(outside, "outside them it is 0 (no reading)");
	}

	/* Unified skeleton: encode, generated decode, validated decode. */
	struct unified_skeleton u;
	memset(&u, 0, sizeof(u));
	u.utime = 123456789;
	u.frame = 77;
	u.layout = 20;
	for (int j = 0; j < 20; j++) {
		u.joint[j].pos[0] = (float)j;
		u.joint[j].state = JOINT_TRACKED;
		u.joint[j].score = 4.5f;
		u.joint[j].camera = (int8_t)(j % 4);
	}
	len = skeleton_msg_encode_unified(&u, buf, sizeof(buf));
	CHECK(len == SKELETON_MSG_SIZE, "skeleton_t is %d bytes (%d)",
	      SKELETON_MSG_SIZE, len);
	mocap_skeleton_t sm;
	rc = mocap_skeleton_t_decode(buf, 0, len, &sm);
	CHECK(rc == len && sm.camera == -1 && sm.layout == 20 &&
	      sm.frame == 77 && sm.joints[7].camera == 3 &&
	      sm.joints[7].score == 4.5f && sm.joints[20].state == 0,
	      "generated decoder reads the unified skeleton; joints past "
	      "the layout are zero");
	struct skeleton s;
	int64_t ut, fr;
	int cam;
	float score[25];
	int8_t src[25];
	rc = skeleton_msg_decode(buf, (size_t)len, &s, &ut, &fr, &cam, score,
				 src, why, sizeof(why));
	CHECK(rc == 0 && ut == u.utime && fr == 77 && cam == -1 &&
	      s.joint[19].pos[0] == 19.0f && src[5] == 1 && score[0] == 4.5f,
	      "validated skeleton decode round-trips");
	all_bad = 1;
	for (int n = 0; n < len; n++)
		if (skeleton_msg_decode(buf, (size_t)n, &s, NULL, NULL, NULL,
					NULL, NULL, why, sizeof(why)) !=
		    -EBADMSG)
			all_bad = 0;
	CHECK(all_bad, "every truncated skeleton_t is -EBADMSG");

	free(out.depth_buf);
	free(out.colour_buf);
	return test_done();
}
