/*
 * takes.h - take control: what starts and stops a take, and the take's
 * first and last message.
 *
 * A take starts and stops on a trigger: the GPIO line of [trigger]
 * (daemon/trigger.h), a request heard on MOCAP_TRIGGER (mocapctl or any
 * client), start-up (record_at_start) or a signal. Every start and stop is
 * published as a trigger event on MOCAP_TRIGGER and is the first and last
 * message of its take: while a take records, the recorder
 * (daemon/recorder.h) is lcm_out's tap, so the take holds exactly what was
 * published plus the camera frames recorded without being published. A
 * take that ends by itself (full disk, I/O error) is stopped by
 * takes_poll() with its stop event.
 *
 * Requests from the network are untrusted: trigger_t is fixed-size (its
 * generated decoder allocates nothing) and every field is checked; at most
 * TAKES_REQUESTS are kept per turn, the rest are dropped and counted with
 * the malformed ones. A request that would start a take less than
 * TAKES_MIN_START_US after the last one a request started is refused and
 * counted with them too (a toggle flood made hundreds of takes), and the
 * log lines requests cause are at most one a second (issue 13). With a
 * key configured ([mocapd] command_key_file), a request must carry its
 * HMAC with a fresh counter (daemon/cmdauth.h), or it is refused and
 * counted (takes_refused()).
 *
 * Ownership: takes_open() opens the recorder (with record_dir) and the
 * trigger line (with [trigger]) and owns both; takes_close() frees them.
 * `out` is borrowed and must outlive the object (takes_close() before
 * lcm_out_close()). Nothing allocates after takes_open(). Used from the
 * loop's thread only. Logs through daemon/log.h.
 */
#ifndef MOCAP_TAKES_H
#define MOCAP_TAKES_H

#include <stddef.h>
#include <stdint.h>

#include "conf.h"
#include "lcm_out.h"
#include "recorder.h"

#define TAKES_REQUESTS 8	/* MOCAP_TRIGGER requests kept per turn */
/* Takes started by MOCAP_TRIGGER requests: at most one per this, µs */
#define TAKES_MIN_START_US 1000000

struct takes;

/* Returns NULL with a message (recorder, trigger) in err. */
struct takes *takes_open(const struct conf *c, struct lcm_out *out, char *err,
			 size_t errlen);
/* Accepts NULL. A take still running is drained, synced and closed (no
 * stop event: stop it first with takes_action()). */
void takes_close(struct takes *t);

/*
 * Do what a trigger asks (enum trigger_action; source: trigger_t's
 * SOURCE_*): start or stop a take, publishing the event. utime: the
 * trigger's time, µs since the epoch, 0 = now; frame: the frame number the
 * event refers to. Without a recorder it only warns (signals silently).
 */
void takes_action(struct takes *t, int action, int source, int64_t utime,
		  int64_t frame);

/*
 * One turn's work: what LCM has for lcm_out's instance (the trigger
 * requests are its only subscription), the requests, the trigger line's
 * edges, and a take that ended by itself. Never blocks.
 */
void takes_poll(struct takes *t, int64_t frame);

/*
 * A reload: [trigger] and the recorder's keys (record_dir, [recorder]
 * queue_mb, fsync_ms) as in next, where they differ from old. The new
 * trigger line and recorder are opened before the old ones close, so on
 * failure (err says why) nothing changed. The recorder is replaced only
 * between takes: -EBUSY while a take records. 0 when applied (or nothing
 * to do). Allocates (a new recorder's queue): not for the frame path.
 */
int takes_reconfigure(struct takes *t, const struct conf *old,
		      const struct conf *next, char *err, size_t errlen);

/* The fd MOCAP_TRIGGER requests arrive on, for the loop's ppoll()
 * (our own udpm socket, or liblcm's for other URLs). Never fails. */
int takes_net_fd(struct takes *t);

/* The trigger line's fd for the loop's ppoll(), or -1. Never fails. */
int takes_fd(const struct takes *t);

/* 1 while a take records. */
int takes_recording(const struct takes *t);

/* Requests on MOCAP_TRIGGER dropped as malformed or a flood. */
int64_t takes_malformed(const struct takes *t);

/* Requests on MOCAP_TRIGGER refused: not authenticated (with [mocapd]
 * command_key_file: unsigned, bad mac, stale, replayed) or a take start
 * too soon after the last (TAKES_MIN_START_US). */
int64_t takes_refused(const struct takes *t);

/* The recorder's status into *out: 0, or -ENOENT without a recorder. */
int takes_status(struct takes *t, struct recorder_status *out);

#endif /* MOCAP_TAKES_H */
