/* status_msg.c - status_t bytes checked before decoding (status_msg.h). */
#include <stdint.h>

#include "status_msg.h"

#define LAST_ERROR_MAX 128	/* camera_status_t.lcm: "At most 127 bytes" */
#define TAKE_FILE_MAX 4096	/* a path */
#define MESSAGE_MAX 4096
#define NODE_MAX 64
#define STATUS_MAX_CAMERAS 8	/* status_t.cameras[8] */


struct rd {
	const uint8_t *p;
	size_t len, pos;
};

static int skip(struct rd *r, size_t n)
{
	if (r->len - r->pos < n)
		return -1;
	r->pos += n;
	return 0;
}

static int get_i8(struct rd *r, int8_t *v)
{
	if (r->len - r->pos < 1)
		return -1;
	*v = (int8_t)r->p[r->pos++];
	return 0;
}

/* An LCM string: int32 length (with the NUL), bytes, NUL last. */
static int check_string(struct rd *r, int32_t bound)
{
	const uint8_t *q = r->p + r->pos;
	int32_t n;

	if (r->len - r->pos < 4)
		return -1;
	n = (int32_t)((uint32_t)q[0] << 24 | (uint32_t)q[1] << 16 |
		      (uint32_t)q[2] << 8 | q[3]);
	r->pos += 4;
	if (n < 1 || n > bound || r->len - r->pos < (size_t)n ||
	    r->p[r->pos + (size_t)n - 1] != '\0')
		return -1;
	r->pos += (size_t)n;
	return 0;
}

/*
 * Walk an encoded status_t (lcm_types/status_t.lcm, field order) and
 * check every length. Returns 0 if the generated decoder may see it.
 */
int status_msg_check(const void *buf, size_t len, const char **why)
{
	struct rd r = { buf, len, 0 };
	int8_t ncam;
	int i;

	*why = "truncated";
	if (skip(&r, 8) || skip(&r, 5 * 8 + 2 * 4 + 8) || get_i8(&r, &ncam))
		return -1;
	if (ncam < 0 || ncam > STATUS_MAX_CAMERAS) {
		*why = "ncameras out of 0..8";
		return -1;
	}
	for (i = 0; i < STATUS_MAX_CAMERAS; i++) {
		if (skip(&r, 1 + 1 + 4 + 8 + 8 + 8))
			return -1;
		if (check_string(&r, LAST_ERROR_MAX)) {
			*why = "cameras[].last_error length";
			return -1;
		}
		/* tracker_state, _confidence, _ms, _max_ms, _acquisitions,
		 * _losses, _no_depth; refused[6] (the gate, issue 13) */
		if (skip(&r, 1 + 4 + 4 + 4 + 4 + 4 + 8 + 6 * 8))
			return -1;
	}
	if (skip(&r, 1 + 4))
		return -1;
	if (check_string(&r, TAKE_FILE_MAX)) {
		*why = "take_file length";
		return -1;
	}
	if (skip(&r, 3 * 8))
		return -1;
	if (check_string(&r, MESSAGE_MAX)) {
		*why = "message length";
		return -1;
	}
	if (check_string(&r, NODE_MAX)) {
		*why = "node length";
		return -1;
	}
	if (skip(&r, 1))
		return -1;
	return 0;
}
