/*
 * webstate.h - what mocap-web knows of the box, from its LCM channels, as
 * the JSON texts it pushes to every page: the unified skeleton (each
 * joint's source camera), the status (cameras' state, fps, drops; fusion
 * latency), the calibration (poses, residuals, states) and the take
 * (state, number, file, length).
 *
 * Every message is decoded by a validating decoder (skeleton_msg_decode;
 * for status, calibration and trigger the generated decoder over the
 * exact length, then ranges checked); one that fails is dropped and
 * counted, never rendered. Each kind has one text buffer, allocated at
 * create, rewritten in place (no allocation per skeleton; the status
 * decoder allocates its strings once a second) and a sequence number
 * that grows with every new text: a client sends a kind again when its
 * sequence moved, so a slow client skips texts and never queues them.
 * The texts are printable ASCII (other bytes escaped), start
 * WEBSTATE_PRE bytes into their buffer (room for a WebSocket header).
 *
 * Owned by its creator; one thread.
 */
#ifndef MOCAP_WEBSTATE_H
#define MOCAP_WEBSTATE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define WEBSTATE_PRE 32
#define WEBSTATE_TEXT_MAX 8192

enum webstate_kind {
	WEBSTATE_SKELETON = 0,
	WEBSTATE_STATUS,
	WEBSTATE_CALIBRATION,
	WEBSTATE_TAKE,
	WEBSTATE_NKINDS
};

struct webstate;

/* NULL with errno ENOMEM. */
struct webstate *webstate_create(void);
void webstate_destroy(struct webstate *w);	/* NULL is fine */

/*
 * A message from LCM channel `channel` (MOCAP_SKELETON, MOCAP_STATUS,
 * MOCAP_CALIBRATION, MOCAP_TRIGGER) arrived at now_us (CLOCK_MONOTONIC).
 * Returns a bit mask (1 << kind) of the texts that changed, 0 for a
 * message that changes nothing (a capture node's status, the simulator's
 * truth calibration while fusion's is heard), -EBADMSG when it was
 * malformed (counted), -ENOENT for another channel.
 */
int webstate_on(struct webstate *w, const char *channel, const uint8_t *buf,
		size_t len, int64_t now_us);

/* Re-render the take's text at now_us (its length grows while recording):
 * returns the mask as webstate_on does. */
int webstate_tick(struct webstate *w, int64_t now_us);

/* The current text of kind: *text (valid until the next webstate_on or
 * tick; WEBSTATE_PRE bytes before it are the caller's), *len, and its
 * sequence (0: none yet). */
uint64_t webstate_text(struct webstate *w, int kind, char **text,
		       size_t *len);

/* Messages dropped as malformed, per kind, since create. */
long webstate_malformed(const struct webstate *w, int kind);

/* JSON string escaping into out (printable ASCII; control and non-ASCII
 * bytes as \u00XX): returns the length written, or -1 when out is too
 * small. Never reads past n bytes of s nor past a NUL. */
int webstate_json_string(const char *s, size_t n, char *out, size_t cap);

#ifdef __cplusplus
}
#endif

#endif
