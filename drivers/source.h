/*
 * source.h - where camera frames come from.
 *
 * Every source (the simulator, a recording, a Kinect, a remote capture node)
 * implements one provider vtable, chosen by the scheme of a URL the way LCM
 * chooses its providers: "sim", "sim:box", "replay:take.lcmlog", ...
 * The frame loop never knows which one it talks to.
 *
 * Error convention (whole project): functions return 0 (or a count) on
 * success and a negative errno value on failure; constructors return NULL and
 * fill a caller-provided message buffer. Nothing here logs: messages go up.
 *
 * Threading: a source object belongs to the thread that opened it.
 */
#ifndef MOCAP_SOURCE_H
#define MOCAP_SOURCE_H

#include <stddef.h>
#include <stdint.h>

#include "../model/frame.h"

#ifdef __cplusplus
extern "C" {
#endif

struct sim_options;

/* The URLs this build knows, for error messages. */
#define SOURCE_SCHEMES                                                      \
	"sim[:SCENARIO], replay:FILE, lcm[:URL][#OPTIONS], "              \
	"faulty:OPTIONS[;URL], kinect:SERIAL[,SERIAL...]|* or "            \
	"openni2:URI|FILE.oni"

/*
 * A caller-owned frame buffer. The caller allocates depth_buf and colour_buf
 * once at start-up (capacities in samples and bytes); read() fills `f` and
 * points f.depth / f.colour into these buffers, or sets them NULL when the
 * source has no such image. The source never keeps pointers into them.
 */
struct frame_buf {
	struct camera_frame f;
	uint16_t *depth_buf;
	size_t depth_cap;	/* uint16 samples */
	uint8_t *colour_buf;
	size_t colour_cap;	/* bytes */
};

/* What a source may need to know; unused fields are ignored. Borrowed. */
struct source_options {
	const struct sim_options *sim;	/* simulator settings, or NULL */
	int realtime;			/* 1: pace frames at capture rate */
	double speed;			/* replay speed factor (realtime=1) */
	int want_images;		/* 0: skeletons only, skip images */
	/* The LCM URL this node publishes on, or NULL: a source that reads
	 * LCM ("lcm" with no URL of its own) listens there. */
	const char *lcm_url;
};

/*
 * What a source needs from the daemon, or says about its data, so that the
 * daemon never has to know which source it runs (caps(), bits):
 *   SOURCE_CAP_TRUTH_EXTRINSICS  extrinsics() are the rig's ground truth (a
 *                                simulator), worth publishing as such;
 *   SOURCE_CAP_USB_HOTPLUG       the source owns USB devices: the daemon
 *                                watches libusb hotplug and calls
 *                                device_arrived() when one is plugged in.
 *                                (No source sets it any more: the kinect
 *                                source watches hotplug on its own
 *                                supervisor thread; kept for others.)
 */
#define SOURCE_CAP_TRUTH_EXTRINSICS (1u << 0)
#define SOURCE_CAP_USB_HOTPLUG (1u << 1)

/* What a source knows of one of its cameras, for status. */
struct source_camera_status {
	int have_offset;		/* clock_offset_us is an estimate */
	int64_t clock_offset_us;	/* arrival minus sender time, µs */
	int64_t dropped;		/* frames the source dropped */
	char error[128];		/* last problem, "" if none */
};

/* What a source knows of one sender of remote frames (the lcm source's
 * channels), for status and logs. Senders are numbered 0..; at most
 * SOURCE_MAX_SENDERS. */
#define SOURCE_MAX_SENDERS 32
struct source_sender_status {
	char name[64];			/* the sender's channel */
	int64_t received, accepted, dropped;
	char why[256];			/* dropped by reason, in words */
};

struct source_ops {
	const char *scheme;
	/* Open with the URL's argument (after "scheme:", "" if none). */
	int (*open)(void **impl, const char *arg,
		    const struct source_options *opt, char *err, size_t errlen);
	void (*close)(void *impl);
	/* Cameras in the rig (known after open). */
	int (*ncameras)(void *impl);
	/* Nominal frame period in µs (33333 for 30 fps). */
	int64_t (*period_us)(void *impl);
	/* fd to poll for input, or -1 when paced by next_due only. */
	int (*fd)(void *impl);
	/* CLOCK_MONOTONIC µs at which read() next has data; 0 = now; -1 = fd. */
	int64_t (*next_due)(void *impl);
	/* One frame into *out: 1 read, 0 nothing now, -ENODATA end (error()
	 * may then say why it ended early), other <0 a fatal error that ends
	 * the stream. Transient faults return 0 and say why in error(). */
	int (*read)(void *impl, struct frame_buf *out);
	/* Ground truth (world frame) at capture time utime, or -ENOENT. */
	int (*truth)(void *impl, int64_t utime, struct skeleton *out);
	/* Extrinsics the source knows for a camera, or -ENOENT. */
	int (*extrinsics)(void *impl, int camera, struct pose *out);
	/* Frames this source counted as malformed or dropped (>= 0). */
	int64_t (*malformed)(void *impl);
	/* Why the stream ended or failed ("" if it did not); may be NULL. */
	const char *(*error)(void *impl);
	/* Per-camera status (clock offset of remote senders...); may be NULL. */
	int (*camera_status)(void *impl, int camera,
			     struct source_camera_status *out);
	/* Sender i (0..): 0, or -ENOENT past the last; may be NULL. */
	int (*sender_status)(void *impl, int i,
			     struct source_sender_status *out);
	/* A device this source may own arrived (USB hotplug): look for
	 * missing sensors now rather than at the next retry; may be NULL. */
	void (*device_arrived)(void *impl);
	/* SOURCE_CAP_* bits (above); may be NULL (none). */
	unsigned (*caps)(void *impl);
	/* Something the operator should know once, at start-up (e.g. why
	 * frames carry no skeleton): static text, or NULL / "" for nothing;
	 * may be NULL. */
	const char *(*notice)(void *impl);
	/* The joint layout of the skeletons in its frames (20 or 25) when the
	 * source knows it (a recording), 0 when not; may be NULL. */
	int (*layout)(void *impl);
	/* News for the log that came up since the last call (a device
	 * plugged in or out, seen by a thread of the source's): 1 with one
	 * line in buf, 0 for none; may be NULL. Never blocks. */
	int (*next_event)(void *impl, char *buf, size_t len);
};

struct source;

/*
 * Open the source named by url ("sim", "sim:walk", "replay:FILE", ...).
 * Returns a new source, freed with source_close(), or NULL with a message
 * naming the URL and the reason in err (err may be NULL).
 */
struct source *source_open(const char *url, const struct source_options *opt,
			   char *err, size_t errlen);
void source_close(struct source *s);	/* accepts NULL */

int source_ncameras(struct source *s);
int64_t source_period_us(struct source *s);
int source_fd(struct source *s);
int64_t source_next_due(struct source *s);
int source_read(struct source *s, struct frame_buf *out);
int source_truth(struct source *s, int64_t utime, struct skeleton *out);
int source_extrinsics(struct source *s, int camera, struct pose *out);
int64_t source_malformed(struct source *s);
const char *source_scheme(const struct source *s);
const char *source_error(struct source *s);	/* never NULL */
/* 0 with *out filled (zeroed when the source knows nothing), -EINVAL. */
int source_get_camera_status(struct source *s, int camera,
			 struct source_camera_status *out);
/* A device arrived: the source retries its missing sensors at once. */
void source_device_arrived(struct source *s);
/* SOURCE_CAP_* bits. Never fails. */
unsigned source_caps(struct source *s);
/* The start-up notice, "" for none. Never fails, never NULL. */
const char *source_notice(struct source *s);
/* The layout of the skeletons the source brings (20, 25), 0 unknown. */
int source_layout(struct source *s);
/* The next line of news for the log: 1 with it in buf, 0 none. */
int source_next_event(struct source *s, char *buf, size_t len);
/* Sender i: 0 with *out, -ENOENT past the last (or no senders). */
int source_get_sender_status(struct source *s, int i,
			     struct source_sender_status *out);

/* 1 if url names a scheme this build knows. Never fails. */
int source_known(const char *url);

#ifdef __cplusplus
}
#endif

#endif /* MOCAP_SOURCE_H */
