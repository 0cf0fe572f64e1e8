/*
 * notify.h - the systemd notify protocol (libsystemd's sd_notify).
 *
 * READY=1 when frames flow, STATUS= lines, RELOADING=1 with MONOTONIC_USEC
 * on SIGHUP, STOPPING=1 on exit, and WATCHDOG=1 every half watchdog period
 * but only when a fused frame was published since the last ping, so the
 * watchdog catches a stuck pipeline and not just a live process.
 * Without NOTIFY_SOCKET every call is a cheap no-op returning 0.
 * Owned by the loop's thread; notify_close() frees it (accepts NULL).
 */
#ifndef MOCAP_NOTIFY_H
#define MOCAP_NOTIFY_H

#include <stdint.h>

struct notify;

struct notify *notify_open(void);
void notify_close(struct notify *n);

int notify_ready(struct notify *n, const char *status);
int notify_status(struct notify *n, const char *status);
int notify_reloading(struct notify *n);
int notify_stopping(struct notify *n);

/* A fused frame was published: the pipeline made progress. */
void notify_progress(struct notify *n);

/* Watchdog interval to ping at (half of WATCHDOG_USEC), µs, 0 if off. */
int64_t notify_ping_interval(const struct notify *n);

/*
 * Call from the loop: sends WATCHDOG=1 when a ping is due (now_mono, µs)
 * and progress was made since the last one. Returns 1 if it pinged.
 */
int notify_tick(struct notify *n, int64_t now_mono);

/* When notify_tick() next wants to run, CLOCK_MONOTONIC µs, -1 never. */
int64_t notify_next_due(const struct notify *n);

/* Pings sent so far (tests). */
int64_t notify_pings(const struct notify *n);

#endif /* MOCAP_NOTIFY_H */
