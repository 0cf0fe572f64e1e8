/*
 * pose_msg.h - pose_t (MOCAP_POSE) to and from a struct body_pose.
 *
 * Encoding goes into the caller's buffer (no allocation); decoding checks
 * the fingerprint, the size, the layout, every parent index and that every
 * number is finite and every quaternion unit (within 1e-3), and says which
 * field was wrong. pose_t has only fixed-size fields, so its size is fixed.
 *
 * Plain C11; nothing here allocates or keeps a pointer.
 */
#ifndef MOCAP_POSE_MSG_H
#define MOCAP_POSE_MSG_H

#include <stddef.h>
#include <stdint.h>

#include "../model/pose.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Encoded size of every pose_t, fingerprint included. */
#define POSE_MSG_SIZE (8 + 8 + 8 + 1 + 25 + 25 * 12 * 2 + 12 + 25 * 16 + 25)

/* Bytes written, or -EINVAL (bad layout) / -ENOSPC (cap too small). */
int pose_msg_encode(const struct body_pose *p, uint8_t *buf, size_t cap);

/* 0, or -EBADMSG with why naming the field and the value expected. */
int pose_msg_decode(const uint8_t *buf, size_t len, struct body_pose *p,
		    char *why, size_t whylen);

#ifdef __cplusplus
}
#endif

#endif /* MOCAP_POSE_MSG_H */
