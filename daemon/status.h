/*
 * status.h - what the box says about itself: MOCAP_STATUS and
 * MOCAP_CALIBRATION at 1 Hz, the systemd STATUS= line, and the log lines
 * of cameras lost and back, camera problems and remote senders' drops.
 *
 * MOCAP_STATUS (status_t, docs/lcm.md): frame and publish counters, the
 * fusion latency percentiles (frameset complete -> published, over the last
 * STATUS_LAT_RING framesets), per camera its state (absent, streaming,
 * lost: nothing for 2.5 frame periods), fps, drops, clock offset and last
 * error, its tracker's state, confidence and cost (daemon/tracking.h), and
 * the take. A camera lost or back is published at once, not at
 * the next tick. MOCAP_CALIBRATION: the extrinsics fusion works with, and
 * before them the source's own when they are the rig's ground truth
 * (SOURCE_CAP_TRUTH_EXTRINSICS, drivers/source.h).
 *
 * Ownership: status_create() borrows everything in struct status_deps; all
 * of it must outlive the object, which status_destroy() frees. Every
 * string status_t points to lives in the object. Nothing allocates after
 * status_create(). Used from the loop's thread only. Logs through
 * daemon/log.h.
 */
#ifndef MOCAP_STATUS_H
#define MOCAP_STATUS_H

#include <stdint.h>

#include "../drivers/source.h"
#include "../fusion/fusion.h"
#include "conf.h"
#include "gate.h"
#include "lcm_out.h"
#include "notify.h"
#include "sync.h"
#include "takes.h"
#include "tracking.h"

#define STATUS_LAT_RING 64	/* latencies kept for the percentiles */
#define STATUS_PERIOD_US 1000000

/* What status reads from, borrowed. conf: the running configuration
 * (fusion's calibration mode and reference camera). */
struct status_deps {
	struct lcm_out *out;
	struct notify *notify;
	struct source *src;
	struct sync *sync;
	struct fusion *fusion;
	struct takes *takes;
	struct tracking *tracking;	/* NULL: [tracker] enable = no */
	const struct gate *gate;	/* NULL: none */
	const struct conf *conf;
};

/* The loop's counters at the time of a status. */
struct status_input {
	int64_t framesets;	/* framesets completed */
	int64_t published;	/* unified skeletons published */
	int64_t fusion_errors;
	int64_t unfused;	/* framesets with nobody tracked: not published */
	int unfused_now;	/* the last frameset was one of them */
	int ended;		/* the source has no more frames */
};

struct status;

/* NULL when out of memory. Never logs. */
struct status *status_create(const struct status_deps *d);
void status_destroy(struct status *s);	/* accepts NULL */

/* The loop starts at start_mono (CLOCK_MONOTONIC µs): uptime counts from
 * it and the first tick is due then. */
void status_start(struct status *s, int64_t start_mono);

/* One frameset's latency, µs, for the percentiles. Never fails. */
void status_latency(struct status *s, int64_t us);

/* A camera lost or back is news: log it and publish status now. */
void status_watch(struct status *s, const struct status_input *in,
		  int64_t now_mono);

/* When the 1 Hz tick is due (now_mono): MOCAP_STATUS, MOCAP_CALIBRATION. */
void status_tick(struct status *s, const struct status_input *in,
		 int64_t now_mono);

/* When the next tick is due, CLOCK_MONOTONIC µs. */
int64_t status_next_due(const struct status *s);

/* Log the remote senders whose frames were dropped since the last call,
 * with the counts by reason (1 Hz, and once more at stop). */
void status_log_sender_drops(struct status *s);

#endif /* MOCAP_STATUS_H */
