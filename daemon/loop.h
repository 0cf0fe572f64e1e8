/*
 * loop.h - the fixed-memory frame loop: source -> sync -> fusion -> LCM.
 *
 * loop_create() opens the source, the fusion core, LCM and every buffer the
 * loop will ever use; after it returns, processing a frameset allocates
 * nothing (tests/daemon/test_no_alloc.c proves it). One thread, one ppoll()
 * that owns every fd and sleeps until the nearest deadline (next frame due,
 * frameset deadline, status tick, watchdog ping, end of --duration).
 *
 * Ownership: the caller owns the loop and frees it with loop_destroy(). The
 * configuration passed in is copied.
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
	int64_t malformed;	/* input frames dropped as malformed */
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
 * Swap in a new configuration (after conf_load() validated it). Settings
 * that change what was allocated at start (source, cameras, image sizes,
 * LCM URL) are refused with -EPERM and a message; the old configuration
 * stays. 0 on success.
 */
int loop_reload(struct loop *l, const struct conf *c, char *err,
		size_t errlen);

void loop_get_stats(const struct loop *l, struct loop_stats *out);

#endif /* MOCAP_LOOP_H */
