/*
 * lcm_source.h - the "lcm" source: camera frames from capture nodes over LCM.
 *
 * Any program that publishes camera_frame_t on MOCAP_CAMERA or
 * MOCAP_CAMERA/<node> (a mocapd
 * capture node, a Kinect SDK program on Windows, a replay) feeds a fusion
 * node through this source. Remote input is untrusted: each message is
 * validated by camera_msg_decode() (lengths against their bounds, NaN,
 * layout, intrinsics) straight from the raw bytes (never the generated
 * _decode), then against this rig: camera id below `cameras`, capture time
 * within [-stale, +future] of the host clock, the expected layout. A frame
 * that fails is dropped and counted per camera id and reason.
 *
 * Per sender: on udpm:// the source reads the group itself
 * (drivers/lcm_rx.h: LCM's wire, a budget per source address and port,
 * floods dropped in the kernel) and a sender is the channel it publishes
 * on *and* the address it comes from (a second address on a known channel
 * is named CHANNEL@ADDR:PORT); through liblcm (other URLs), whose
 * lcm_recv_buf_t carries no sender address, the channel alone. What a
 * message claims about itself cannot be trusted. Channels: a capture node with `node = NAME` publishes on
 * MOCAP_CAMERA/NAME, and the default subscription (an LCM channel regex,
 * MOCAP_CAMERA(/.+)?) hears every node. Counters are kept per channel (the
 * first LCM_SOURCE_MAX_SENDERS channels heard; later ones share the last
 * bucket, named "(other)"), per camera id the message claims (bucket
 * MOCAP_MAX_CAMERAS = no usable id) and per reason. A ring overflow is
 * counted against the sender of the frame it pushed out.
 *
 * Floods and impersonation (issue 13), checked on the camera id a message
 * claims, before it is decoded: each sender may send each camera id at
 * most LCM_SOURCE_RATE_SLACK times `fps` frames a second, with a burst of
 * LCM_SOURCE_RATE_BURST (a token bucket; more is dropped as "rate"), and
 * each camera id is bound to the first named sender (channel) whose frame
 * of it is accepted: frames of that id from any other channel are dropped
 * as "impostor" while the owner keeps sending, until it has been silent
 * for LCM_SOURCE_REBIND_US (a capture node moved or renamed). The shared
 * "(other)" bucket never owns a camera. The channel name is all that
 * tells senders apart: a sender that forges the owner's channel is only
 * held to the rate (authenticated frames: docs/operations.md).
 *
 * URL form:  lcm[:LCM_URL][#KEY=VALUE,...]
 *   "lcm" listens on the URL the caller's source_options.lcm_url names
 *   (mocapd: its own [mocapd] lcm_url), else on LCM's default URL
 *   ($LCM_DEFAULT_URL or udpm default).
 *   Keys: cameras (1..8, default 4), fps (default 30), stale_ms (default
 *   500), future_ms (default 100), layout (0 = any, 20 or 25; default 0;
 *   a frame without a skeleton, layout 0, passes either),
 *   ring (frames buffered, 2..64, default 16), rate (frames a second
 *   each sender may send of each camera, 0 = no limit, default fps x
 *   LCM_SOURCE_RATE_SLACK), channel (an LCM
 *   channel regex, default MOCAP_CAMERA(/.+)?: the plain channel and every
 *   node's).
 *
 * Clock offsets (drivers/clock_offset.h): for every camera the source keeps
 * the last LCM_SOURCE_OFFSET_WINDOW samples of (arrival time - sender utime) and
 * reports a low order statistic of them, the (n/16)-th smallest: the sample
 * with the least network and scheduling delay is the best estimate of the
 * sender's clock error (the min filter of NTP's clock filter), and skipping
 * the lowest n/16 keeps a few bogus (future) timestamps from dragging it.
 * Samples are taken from every frame that decodes, before the time-window
 * check, so a sender whose clock is off shows by how much while its frames
 * drop. Positive: the sender's clock is behind the host's (or the delay).
 *
 * Memory: the ring of `ring` frame buffers (with images when the caller
 * wants them) is allocated at open; the LCM handler decodes into it, read()
 * copies out. On udpm nothing is kept per channel name heard (lcm_rx.h);
 * through liblcm, LCM allocates once per new channel name heard. One thread: the one that opened it.
 * Error convention: 0 or a negative errno; constructors NULL + message.
 */
#ifndef MOCAP_LCM_SOURCE_H
#define MOCAP_LCM_SOURCE_H

#include <stddef.h>
#include <stdint.h>

#include "clock_offset.h"
#include "source.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LCM_SOURCE_URL_LEN 256
#define LCM_SOURCE_CHANNEL_LEN 64
#define LCM_SOURCE_MAX_RING 64
#define LCM_SOURCE_OFFSET_WINDOW CLOCK_OFFSET_WINDOW
#define LCM_SOURCE_OFFSET_REJECT 16	/* skip the lowest n/16 samples */
#define LCM_SOURCE_MAX_SENDERS 16	/* channels with their own counters */
#define LCM_SOURCE_RATE_SLACK 1.25	/* frames per camera: fps x this */
#define LCM_SOURCE_RATE_BURST 8.0	/* frames of one camera at once */
#define LCM_SOURCE_REBIND_US 2000000	/* owner silent this long: rebind */

struct lcm_source_options {
	char url[LCM_SOURCE_URL_LEN];	/* "" = LCM's default */
	char channel[LCM_SOURCE_CHANNEL_LEN];
	int cameras;			/* cameras in the rig, 1..8 */
	double fps;
	int64_t stale_us, future_us;	/* accepted window vs host clock */
	int layout;			/* 0 any, 20, 25 */
	int ring;			/* frames buffered */
	double rate;			/* frames a second per sender and
					   camera; 0 no limit, < 0 (default)
					   fps x LCM_SOURCE_RATE_SLACK */
};

/* Why a frame was dropped. */
enum lcm_drop_reason {
	LCM_DROP_MALFORMED = 0,	/* fails camera_msg_decode (lengths, bounds) */
	LCM_DROP_NONFINITE,	/* NaN/inf position, score or intrinsics */
	LCM_DROP_CAMERA,	/* camera id >= cameras */
	LCM_DROP_STALE,		/* capture time older than stale_us */
	LCM_DROP_FUTURE,	/* capture time more than future_us ahead */
	LCM_DROP_LAYOUT,	/* layout differs from the configured one */
	LCM_DROP_OVERFLOW,	/* ring full: reader too slow */
	LCM_DROP_RATE,		/* the sender sends this camera too often */
	LCM_DROP_IMPOSTOR,	/* the camera is bound to another sender */
	LCM_DROP_NREASONS
};

/* Name of a drop reason ("malformed", ...). Never fails. */
const char *lcm_drop_reason_name(int reason);

/* One sender (channel). */
struct lcm_sender_stats {
	char channel[LCM_SOURCE_CHANNEL_LEN];	/* "(other)": the overflow */
	int64_t received, accepted, dropped;
	int64_t drops[LCM_DROP_NREASONS];
};

struct lcm_source_stats {
	int64_t received;		/* messages handled */
	int64_t accepted;		/* frames put in the ring */
	/* drops[camera][reason]; camera MOCAP_MAX_CAMERAS = id unknown */
	int64_t drops[MOCAP_MAX_CAMERAS + 1][LCM_DROP_NREASONS];
	int64_t dropped;		/* sum of drops */
	char last_why[256];		/* the last drop's reason, in words */
	int nsenders;			/* entries used in sender[] */
	struct lcm_sender_stats sender[LCM_SOURCE_MAX_SENDERS + 1];
};

/* Defaults (see above). Never fails. */
void lcm_source_options_default(struct lcm_source_options *o);

/*
 * Set one option from text (as the config or a URL fragment gives it).
 * Returns 0, -ENOENT for an unknown key, -EINVAL with why naming the key,
 * the value and what was expected.
 */
int lcm_source_options_set(struct lcm_source_options *o, const char *key,
			   const char *value, char *why, size_t whylen);

/* Parse the argument of an "lcm:" URL into *o (defaults first). */
int lcm_source_options_parse(struct lcm_source_options *o, const char *arg,
			     char *why, size_t whylen);

struct lcm_source;

/*
 * Create the LCM instance, subscribe to the channel and allocate the ring.
 * want_images: 0 drops images at decode (skeleton + patches only).
 * Returns NULL with a message in err.
 */
struct lcm_source *lcm_source_open(const struct lcm_source_options *o,
				   int want_images, char *err, size_t errlen);
void lcm_source_close(struct lcm_source *s);	/* accepts NULL */

/* LCM's fd: readable when a message waits. Never fails. */
int lcm_source_fileno(struct lcm_source *s);

/*
 * Handle what LCM has ready without blocking, then hand out the oldest
 * frame. Returns 1 (frame in *out), 0 (nothing now), -ENOSPC (out's
 * buffers too small: frame dropped). Never returns an error for bad input.
 */
int lcm_source_read(struct lcm_source *s, struct frame_buf *out);

/*
 * Handle one raw message as if LCM had delivered it on `channel` (the same
 * path the subscription handler takes): for tests and the fuzz target.
 * lcm_source_inject() uses the channel MOCAP_CAMERA. recv_utime: arrival,
 * µs since the epoch. Never fails.
 */
void lcm_source_inject_channel(struct lcm_source *s, const char *channel,
			       const void *data, size_t len,
			       int64_t recv_utime);
void lcm_source_inject(struct lcm_source *s, const void *data, size_t len,
		       int64_t recv_utime);
/* The same from a sender's address (IPv4 and UDP port, network order). */
void lcm_source_inject_from(struct lcm_source *s, const char *channel,
			    uint32_t addr, uint16_t port, const void *data,
			    size_t len, int64_t recv_utime);

void lcm_source_get_stats(const struct lcm_source *s,
			  struct lcm_source_stats *out);

/*
 * Estimated clock offset of a camera's sender (µs; arrival - sender utime,
 * low order statistic of the last LCM_SOURCE_OFFSET_WINDOW frames, see
 * above) and the number of
 * samples behind it. Returns 0, -ENOENT (no frame from it yet) or -EINVAL.
 */
int lcm_source_clock_offset(const struct lcm_source *s, int camera,
			    int64_t *offset_us, int *samples);

/* The sender (index into lcm_source_stats.sender) a camera is bound to,
 * or -1 (none yet, or camera out of range). */
int lcm_source_camera_owner(const struct lcm_source *s, int camera);

/* CLOCK_REALTIME µs of the last accepted frame of a camera, 0 if none. */
int64_t lcm_source_last_arrival(const struct lcm_source *s, int camera);

/* The source provider ("lcm"); its impl is a struct lcm_source *. */
extern const struct source_ops lcm_source_ops;

#ifdef __cplusplus
}
#endif

#endif /* MOCAP_LCM_SOURCE_H */
