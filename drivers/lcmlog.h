/*
 * lcmlog.h - a validating reader of LCM log files (LCM's own format).
 *
 * liblcm's lcm_eventlog_read_next_event() trusts the lengths in the file and
 * allocates per event (tests/data/bad-inputs/ crashes it). This reader checks
 * every record's lengths against the bytes left in the file and against a
 * message bound, reads into one buffer allocated at open, and reports the
 * file and byte offset of anything wrong.
 *
 * Format, per event, big-endian: u32 sync 0xEDA1DA01, i64 event number,
 * i64 utime, i32 channel length, i32 data length, channel, data.
 *
 * Ownership: lcmlog_open() returns a reader freed with lcmlog_close(). The
 * event's channel and data point into the reader and stay valid until the
 * next lcmlog_next() or lcmlog_close(). One thread at a time.
 */
#ifndef MOCAP_LCMLOG_H
#define MOCAP_LCMLOG_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define LCMLOG_SYNC 0xEDA1DA01u
#define LCMLOG_MAX_CHANNEL 255

struct lcmlog_event {
	int64_t eventnum;
	int64_t utime;
	const char *channel;	/* NUL-terminated */
	const uint8_t *data;
	size_t len;
	int64_t offset;		/* byte offset of the record in the file */
};

struct lcmlog;

/*
 * Open path for reading with events of at most max_data bytes. Returns NULL
 * with a message in err (naming the file) on failure.
 */
struct lcmlog *lcmlog_open(const char *path, size_t max_data, char *err,
			   size_t errlen);
void lcmlog_close(struct lcmlog *l);	/* accepts NULL */

/*
 * Read the next event. Returns 1 with *ev filled, 0 at a clean end of file,
 * -ENOMSG when the file ends inside a record (a take cut short: everything
 * before it was whole), -EBADMSG for a corrupt record, -EIO on a read
 * error; err then says "FILE: byte offset N: what, expected what".
 */
int lcmlog_next(struct lcmlog *l, struct lcmlog_event *ev, char *err,
		size_t errlen);

/* Go back to the first event. 0 or -errno. */
int lcmlog_rewind(struct lcmlog *l);

/* Size of the file in bytes at open. */
int64_t lcmlog_size(const struct lcmlog *l);

#ifdef __cplusplus
}
#endif

#endif /* MOCAP_LCMLOG_H */
