/*
 * recorder.h - takes: each take is one LCM log file, written by a thread
 * of its own so that the frame loop never waits on the disk.
 *
 * File format: LCM's own log format, as lcm-logger writes it and
 * lcm-logplayer, lcm-spy and the Python lcm.EventLog read it. Each event
 * is, big-endian: u32 magic 0xEDA1DA01, i64 event number (0, 1, ...),
 * i64 utime, u32 channel length, u32 data length, the channel (no NUL),
 * the data. Files are named
 *     DIR/PREFIX-YYYYMMDD-HHMMSSZ-takeNNNN.lcmlog
 * (UTC at take start, take number), so a directory listing sorts by time.
 * Take numbers go on from the highest found in DIR at recorder_open().
 *
 * The queue: recorder_open() allocates a byte ring of queue_bytes and at
 * most queue_events slots. recorder_write() (the frame loop) copies one
 * message into it without blocking, locking or allocating, and returns
 * at once; the writer thread drains it with writev(). When the ring is
 * full, the message is dropped and counted (status: drops), never lost
 * silently. Start and stop travel through the same queue, so every
 * message written between them lands in that take, in order; room for
 * them is reserved, so they never fail because data filled the ring.
 *
 * Durability: the writer fdatasync()s a take at least every fsync_ms
 * while it is being written, on stop, and fsyncs the directory when a
 * take file is created. Each event goes to the file in whole with the
 * events before it, so after kill -9 (page cache kept) the file holds
 * every event written so far, and after a power cut every event up to
 * the last sync; a reader sees, at worst, a truncated last event, which
 * lcm's readers treat as the end of the log.
 *
 * Errors: a failed write (ENOSPC: full disk, EIO, EFBIG...) ends the take
 * cleanly: the file is truncated back to the end of its last whole event,
 * synced and closed; status shows state RECORDER_ERROR with the errno and
 * a message naming the file, until the next recorder_start(). Messages
 * queued for the take after the failure are counted as drops.
 *
 * Error convention (whole project): 0 or a negative errno value;
 * recorder_open() returns NULL with a message in err. Nothing here logs.
 *
 * Threading: recorder_open/close/start/stop/write/status are called from
 * one thread (the main loop), the "producer". The writer thread is
 * internal. recorder_status() copies under a mutex the writer holds only
 * for memcpy-sized updates, never across I/O.
 */
#ifndef MOCAP_RECORDER_H
#define MOCAP_RECORDER_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define RECORDER_DEFAULT_QUEUE_BYTES (64u << 20)	/* 64 MiB */
#define RECORDER_DEFAULT_QUEUE_EVENTS 8192u
#define RECORDER_DEFAULT_FSYNC_MS 1000u
#define RECORDER_MAX_CHANNEL 63		/* LCM's channel-name limit */
#define RECORDER_PATH_MAX 256		/* take file path, with NUL */

/* Take states; the values are status_t.take_state. */
enum recorder_state {
	RECORDER_IDLE = 0,
	RECORDER_RECORDING = 1,
	RECORDER_ERROR = 2,	/* last take ended on an error */
};

/*
 * Configuration. Strings are borrowed during recorder_open() only; 0 for
 * a number means its default.
 */
struct recorder_config {
	const char *dir;	/* where takes go; created (0750) if absent */
	const char *prefix;	/* file name prefix; default "mocap" */
	size_t queue_bytes;	/* ring size, bytes (>= 64 KiB) */
	unsigned queue_events;	/* most messages queued at once */
	size_t max_event_bytes;	/* largest message accepted; default and
				   maximum: queue_bytes / 4 */
	unsigned fsync_ms;	/* sync at least this often, ms */
};

/* What recorder_status() reports. */
struct recorder_status {
	int state;		/* enum recorder_state */
	int take;		/* current or last take number, 0 if none */
	char file[RECORDER_PATH_MAX];	/* its path, "" if none */
	int64_t bytes;		/* bytes of whole events in that file */
	int64_t events;		/* events in that file */
	int64_t drops;		/* messages lost from that take */
	int64_t drops_total;	/* since recorder_open() */
	int last_errno;		/* errno of the last failure, 0 none */
	char error[192];	/* the failure, naming file and call, or "" */
	int64_t disk_free;	/* bytes free to us in dir (statvfs
				   f_bavail * f_frsize), -1 unknown */
	size_t queue_used;	/* bytes queued now */
	size_t queue_high;	/* most bytes queued at once since open */
	size_t queue_bytes;	/* ring size */
	int64_t next_take;	/* number the next recorder_start() uses */
};

/*
 * Check dir (create it if absent; it must be a writable directory), find
 * the next take number there, allocate the queue, start the writer
 * thread. Returns the recorder, freed with recorder_close(), or NULL with
 * a message naming the directory or key and the reason in err.
 */
struct recorder *recorder_open(const struct recorder_config *cfg, char *err,
			       size_t errlen);

/*
 * Stop a running take (as recorder_stop()), let the writer drain, sync
 * and close it, end the thread and free everything. May wait on the disk:
 * call at shutdown only. Accepts NULL.
 */
void recorder_close(struct recorder *r);

/*
 * Start a take at utime (µs since the epoch; names the file). Stores the
 * take number in *take (may be NULL). The file is created by the writer
 * thread; a failure to create it shows in status as RECORDER_ERROR.
 * Returns 0, -EALREADY if a take is recording, or -EBUSY if the writer
 * is so far behind that the reserved room for start/stop is used up.
 */
int recorder_start(struct recorder *r, int64_t utime, int *take);

/*
 * Stop the take: everything written before this call goes into it, then
 * it is synced and closed (by the writer, after this returns). Returns 0,
 * -ENOTCONN if no take is running (an ended-on-error take counts as
 * stopped: 0), or -EBUSY as for recorder_start().
 */
int recorder_stop(struct recorder *r);

/* 1 while a take is recording (started, not stopped, not failed). */
int recorder_recording(const struct recorder *r);

/*
 * Queue one message (channel, utime in µs, len bytes at data) for the
 * current take. Copies; never blocks, locks or allocates. Returns 0;
 * -ENOTCONN when no take is recording (not a drop); the take's errno
 * (e.g. -ENOSPC) once it ended on an error (not a drop: the take is
 * over, the caller should stop it); -EAGAIN when the queue is full or
 * -EMSGSIZE when len exceeds max_event_bytes (both counted as drops);
 * -EINVAL for a channel that is empty or longer than 63 bytes.
 */
int recorder_write(struct recorder *r, const char *channel, int64_t utime,
		   const void *data, size_t len);

/*
 * recorder_write() with the shape of lcm_out_tap_fn (daemon/lcm_out.h),
 * so the recorder can be set as lcm_out's tap directly:
 *     lcm_out_set_tap(out, recorder_tap, recorder);
 * ctx is the struct recorder. Results show in status (drops, error).
 */
void recorder_tap(void *ctx, const char *channel, int64_t utime,
		  const void *data, size_t len);

/* Fill *st. Never waits on the disk. Returns 0. */
int recorder_status(struct recorder *r, struct recorder_status *st);

#ifdef __cplusplus
}
#endif

#endif /* MOCAP_RECORDER_H */
