/*
 * loop.h - the fixed-memory frame loop: source -> tracker -> sync -> fusion
 * -> LCM.
 *
 * loop_create() opens the source, the trackers (one per camera unless
 * [tracker] enable = no, daemon/tracking.h), the fusion core, LCM and every
 * buffer the loop will ever use; after it returns, processing a frameset allocates
 * nothing (tests/daemon/test_no_alloc.c proves it). One thread, one ppoll()
 * that owns every fd and sleeps until the nearest deadline (next frame due,
 * frameset deadline, status tick, watchdog ping, end of --duration).
 *
 * Ownership: the caller owns the loop and frees it with loop_destroy(). The
 * configuration passed in is copied: the loop's copy is the running
 * configuration (loop_conf()), changed only by loop_reload().
 */
#ifndef MOCAP_LOOP_H
#define MOCAP_LOOP_H

#include <signal.h>
#include <stddef.h>
#include <stdint.h>

#include "conf.h"

struct loop;

struct loop_stats {
	int64_t framesets;	/* framesets completed */
	int64_t published;	/* unified skeletons published */
	int64_t fusion_errors;
	/* framesets in which no calibrated camera tracked anyone: nothing
	 * was published for them (fusion_step() -ENODATA) */
	int64_t unfused;
	int64_t malformed;	/* input frames dropped as malformed */
	/* joints, skeletons and frames the plausibility gate refused
	 * (daemon/gate.h) */
	int64_t refused;
	/* the tracker stage, over every camera (0 with enable = no) */
	int64_t tracked_frames;	/* frames the tracker wrote a skeleton in */
	int64_t tracker_acquisitions;
	int64_t tracker_losses;
};

enum loop_result {
	LOOP_STOPPED = 0,	/* signal, --duration, or the source ended */
	LOOP_RELOAD = 1,	/* SIGHUP: the caller reloads and runs again */
};

struct loop *loop_create(const struct conf *c, char *err, size_t errlen);
void loop_destroy(struct loop *l);	/* accepts NULL */

/*
 * Run until a signal in *sig (SIGTERM, SIGINT: stop; SIGHUP: reload), the
 * configured duration passes, or the source ends. The caller blocks those
 * signals; the loop unblocks them only inside ppoll(). Returns an enum
 * loop_result, or a negative errno value after logging why.
 */
int loop_run(struct loop *l, volatile sig_atomic_t *sig);

/*
 * Process exactly n framesets, as fast as the source allows, then return
 * how many were processed (fewer if the source ended) or a negative errno.
 * For tests and benchmarks.
 */
int64_t loop_run_framesets(struct loop *l, int64_t n);

/*
 * SIGHUP: take the configuration c (after conf_load() validated it). The
 * keys that differ from the running configuration (conf_diff()) are either
 * all applied — the fusion parameters, [trigger], the recorder's keys
 * between takes, log_level, sync_deadline_ms, duration (counted from the
 * start), publish_camera, publish_truth, capture_cameras, node, the
 * tracker's per-frame keys (new trackers are made: each camera starts
 * over) — and
 * logged by name ("reload: applied ..."), or, when any of them needs a
 * restart (source, role, lcm_url, cameras, image size, ...), none is:
 * -EPERM with err naming those keys. Applying is all or nothing: a new
 * trigger line or recorder that cannot be opened refuses the reload with
 * why, the running configuration unchanged. After 0 the loop's
 * configuration is c (loop_conf()): there is one, not copies. Not on the
 * frame path: may allocate (a new recorder's queue).
 */
int loop_reload(struct loop *l, const struct conf *c, char *err,
		size_t errlen);

/* The running configuration (borrowed; valid until the next reload). */
const struct conf *loop_conf(const struct loop *l);

void loop_get_stats(const struct loop *l, struct loop_stats *out);

#endif /* MOCAP_LOOP_H */
