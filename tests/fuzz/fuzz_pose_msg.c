/*
 * fuzz_pose_msg.c - a MOCAP_POSE message from the network, as mocap-vmc
 * takes it (drivers/pose_msg.h's validating decoder, then forward
 * kinematics and the VMC axes), and the same bytes read as a unified
 * skeleton (25 joints of x, y, z floats and a state byte) through the pose
 * builder, whose every output must be finite: positions of any size or
 * kind must never make a NaN rotation.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "daemon/vmc_out.h"
#include "drivers/pose_msg.h"
#include "fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static struct pose_builder *pb;
	struct body_pose p;
	struct unified_skeleton u;
	float pos[SKELETON_MAX_JOINTS][3], q[4];
	char why[160];
	char err[64];

	if (pose_msg_decode(data, size, &p, why, sizeof(why)) == 0) {
		pose_forward(&p, 0, pos);
		for (int j = 0; j < p.layout; j++)
			vmc_unity_rotation(p.rotation[j], q);
	}
	if (!pb)
		pb = pose_builder_create(20, err, sizeof(err));
	memset(&u, 0, sizeof(u));
	u.layout = 20;
	for (int j = 0; j < 20 && (size_t)(j + 1) * 13 <= size; j++) {
		memcpy(u.joint[j].pos, data + 13 * j, 12);
		u.joint[j].state = (int8_t)(data[13 * j + 12] % 3);
	}
	if (size && (data[0] & 0x80))
		pose_builder_reset(pb);
	pose_builder_step(pb, &u, &p);
	pose_forward(&p, 0, pos);
	for (int j = 0; j < 20; j++) {
		for (int i = 0; i < 4; i++)
			if (!isfinite(p.rotation[j][i]))
				abort();
		for (int i = 0; i < 3; i++)
			if (!isfinite(pos[j][i]) || !isfinite(p.offset[j][i]))
				abort();
	}
	return 0;
}
