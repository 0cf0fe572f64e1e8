/*
 * vmc_out.h - poses as the VMC protocol (OSC over UDP), for mocap-vmc.
 *
 * One OSC bundle per pose (the fused rate), built with liblo: /VMC/Ext/OK 1,
 * /VMC/Ext/T (seconds since the first pose sent), /VMC/Ext/Root/Pos "root"
 * at the world origin, unrotated, and one /VMC/Ext/Bone/Pos per mapped
 * joint: its Unity HumanBodyBones name, its local position (the pose's
 * offset from its parent; Hips: the world position of the root joint) and
 * its local rotation, in Unity's axes: a left-handed frame with +y up and
 * the avatar facing +z, i.e. (x, y, z) -> (-x, y, z) and a quaternion
 * (w, x, y, z) -> (x, -y, -z, w) as VMC orders it (docs/lcm.md, "VMC").
 *
 * Every message and the bundle are made once at open; a send writes the
 * numbers into the messages' arguments, serialises the bundle with
 * lo_bundle_serialise() into a buffer owned here and sends it with
 * send(2) on a socket connected at open: no allocation per pose (liblo's
 * own lo_send_bundle() would allocate its output for every packet).
 *
 * Ownership: vmc_out_open() returns an object freed by vmc_out_close().
 * One thread at a time.
 */
#ifndef MOCAP_VMC_OUT_H
#define MOCAP_VMC_OUT_H

#include <stddef.h>
#include <stdint.h>

#include "../model/pose.h"

#ifdef __cplusplus
extern "C" {
#endif

struct vmc_out;

/*
 * Send to host:port (a name or address, resolved once here; UDP) the
 * poses of `layout` (20 or 25). NULL with a message in err.
 */
struct vmc_out *vmc_out_open(const char *host, int port, int layout,
			     char *err, size_t errlen);
void vmc_out_close(struct vmc_out *v);	/* accepts NULL */

/*
 * Send one pose (of the layout given at open). 0, -EINVAL for another
 * layout, or the negative errno of send(2) (counted; the next pose is
 * sent as usual).
 */
int vmc_out_send(struct vmc_out *v, const struct body_pose *p);

/*
 * One encoded pose_t (a MOCAP_POSE message): checked with the validating
 * decoder (drivers/pose_msg.h), then sent. 0; -EBADMSG with why (the
 * message is dropped and counted in vmc_out_malformed); or as
 * vmc_out_send. Allocates nothing.
 */
int vmc_out_handle(struct vmc_out *v, const void *data, size_t len,
		   char *why, size_t whylen);

int64_t vmc_out_malformed(const struct vmc_out *v);
int64_t vmc_out_sent(const struct vmc_out *v);
int64_t vmc_out_errors(const struct vmc_out *v);

/* The HumanBodyBones name joint j of `layout` is sent as, or NULL. */
const char *vmc_bone_name(int layout, int joint);

/* A pose's local rotation (w x y z) in VMC's order and axes (x y z w). */
void vmc_unity_rotation(const float q[4], float out[4]);

#ifdef __cplusplus
}
#endif

#endif /* MOCAP_VMC_OUT_H */
