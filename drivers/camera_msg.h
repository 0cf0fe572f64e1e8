/*
 * camera_msg.h - camera frames and skeletons to and from their LCM form
 * (lcm_types/), without the generated code's allocations.
 *
 * Encoding goes into a caller-owned buffer with the generated _encode(), so
 * nothing allocates. Decoding of untrusted input is done here by hand: every
 * length field is checked against its documented bound (in lcm_types/)
 * and against the message size before anything is copied, straight into a
 * caller-owned frame_buf. Nothing here allocates or logs.
 *
 * Returns: 0 (or a byte count) on success, a negative errno value on
 * failure, with `why` (when not NULL) naming the field, the value and what
 * was expected.
 */
#ifndef MOCAP_CAMERA_MSG_H
#define MOCAP_CAMERA_MSG_H

#include <stddef.h>
#include <stdint.h>

#include "source.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Bounds of camera_frame_t (see lcm_types/camera_frame_t.lcm). */
#define CAMERA_MSG_MAX_DEPTH (MOCAP_MAX_WIDTH * MOCAP_MAX_HEIGHT * 2)
#define CAMERA_MSG_MAX_COLOUR (MOCAP_MAX_WIDTH * MOCAP_MAX_HEIGHT * 3)
#define CAMERA_MSG_MAX_PATCH_RADIUS 7
#define CAMERA_MSG_MAX_PATCHES (SKELETON_MAX_JOINTS * 15 * 15)
/* Largest encoded camera_frame_t with raw images, bytes. */
#define CAMERA_MSG_MAX_SIZE \
	(1024 + CAMERA_MSG_MAX_DEPTH + CAMERA_MSG_MAX_COLOUR + \
	 2 * CAMERA_MSG_MAX_PATCHES)
/* Encoded size of a skeleton_t, bytes (fixed: no variable fields). */
#define SKELETON_MSG_SIZE (8 + 8 + 8 + 1 + 1 + SKELETON_MAX_JOINTS * 18)

/* What to put in an encoded camera frame. */
enum camera_msg_flags {
	CAMERA_MSG_DEPTH = 1,	/* depth image */
	CAMERA_MSG_COLOUR = 2,	/* colour image */
	CAMERA_MSG_LZ4 = 4,	/* LZ4-compress the images (encoding 2) */
	CAMERA_MSG_PATCHES = 8,	/* depth patches around each joint */
};

/* Radius of the depth patches a capture node sends (15 x 15 pixels). */
#define CAMERA_MSG_PATCH_RADIUS 7

/* Scratch bytes camera_msg_encode_packed() needs for LZ4. */
#define CAMERA_MSG_SCRATCH \
	(CAMERA_MSG_MAX_DEPTH + CAMERA_MSG_MAX_COLOUR + \
	 (CAMERA_MSG_MAX_DEPTH + CAMERA_MSG_MAX_COLOUR) / 255 + 64 + \
	 2 * CAMERA_MSG_MAX_PATCHES)

/*
 * Encode a camera frame as camera_frame_t into buf (cap bytes). Images are
 * included when flagged and present. The skeleton goes with its layout (0:
 * none), convention, confidence and each joint's conf (as its score).
 * Returns the encoded length or -ENOSPC / -EINVAL.
 */
int camera_msg_encode(const struct camera_frame *f, int flags, uint8_t *buf,
		      size_t cap);

/*
 * As camera_msg_encode(), and through `scratch` (CAMERA_MSG_SCRATCH bytes,
 * caller-owned): with CAMERA_MSG_LZ4 the images are compressed (LZ4 works
 * on the stack: nothing allocates); with CAMERA_MSG_PATCHES the depth
 * patches of radius CAMERA_MSG_PATCH_RADIUS around each joint's projection
 * are cut from the depth image (the bounded depth summary a capture node
 * sends instead of whole images). A decoder that gets patches but no depth
 * image paints them into a depth image that is 0 (no reading) elsewhere.
 */
int camera_msg_encode_packed(const struct camera_frame *f, int flags,
			     uint8_t *scratch, size_t scratch_cap,
			     uint8_t *buf, size_t cap);

/*
 * Decode a camera_frame_t from untrusted bytes into out (its buffers are
 * caller-owned, see source.h). Checks the fingerprint, every length field
 * against its bound and the remaining bytes, the camera id, the layout
 * (0 = no skeleton, 20 or 25), the intrinsics, that every position is
 * finite, every joint's score (into joint[j].conf) and the skeleton's
 * confidence are 0..1 and its convention 0 or 1. Returns 0 or -EBADMSG
 * (malformed), -ENOSPC (out's buffers too small for a valid frame).
 */
int camera_msg_decode(const uint8_t *buf, size_t len, struct frame_buf *out,
		      char *why, size_t whylen);

/* Encode a unified skeleton as skeleton_t (camera -1). Returns length. */
int skeleton_msg_encode_unified(const struct unified_skeleton *u,
				uint8_t *buf, size_t cap);

/* Encode a skeleton (truth or camera) as skeleton_t. Returns length. */
int skeleton_msg_encode(const struct skeleton *s, int64_t utime,
			int64_t frame, int camera, uint8_t *buf, size_t cap);

/*
 * Decode a skeleton_t from untrusted bytes (fixed size: no allocation).
 * Fills the skeleton and, when not NULL, utime/frame/camera and per-joint
 * score and source camera (score/src arrays of SKELETON_MAX_JOINTS).
 * Returns 0 or -EBADMSG with `why`.
 */
int skeleton_msg_decode(const uint8_t *buf, size_t len, struct skeleton *s,
			int64_t *utime, int64_t *frame, int *camera,
			float *score, int8_t *src, char *why, size_t whylen);

#ifdef __cplusplus
}
#endif

#endif /* MOCAP_CAMERA_MSG_H */
