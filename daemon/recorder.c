/*
 * recorder.c - takes as LCM log files, written by a thread behind a
 * lock-free single-producer/single-consumer byte ring. See recorder.h.
 *
 * Ring protocol: the producer (main loop) owns `head`, the writer owns
 * `tail`; both are byte counts that only grow (position = count % cap).
 * A record is a rec_hdr, the channel, the data, padded to 8 bytes, and is
 * never split across the ring's end: when it would not fit before the
 * end, the producer fills the rest with a PAD record (or leaves fewer
 * than sizeof(rec_hdr) bytes, which the writer skips by the same rule).
 * The producer publishes with a release store of head; the writer reads
 * head with acquire, writes the records straight from the ring with
 * writev(), and only then releases their room by storing tail.
 *
 * Wake-up: the writer sets `sleeping`, re-checks head, and polls an
 * eventfd; the producer, after storing head, writes the eventfd only if
 * `sleeping` is set, and for data only once WAKE_BYTES are queued: a
 * wake-up is a syscall (and an IPI) per message otherwise, which costs
 * the frame loop more than the copy itself. While a take is open the
 * writer polls at most WRITER_TICK_MS, so queued data reaches the file
 * within that even when no wake-up is sent. Both sides use sequentially
 * consistent accesses on head and `sleeping`, so at least one of them sees
 * the other's store (no lost wake-up).
 */
#include "recorder.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <sys/uio.h>
#include <time.h>
#include <unistd.h>

#define LCM_LOG_MAGIC 0xEDA1DA01u
#define LCM_EV_HDR 28			/* magic, eventnum, utime, 2 lengths */
#define BATCH_EVENTS 256		/* events per writev (3 iovecs each) */
#define RESERVE_SLOTS 8			/* kept free for start/stop/quit */
#define MIN_QUEUE_BYTES (64u << 10)
#define STATVFS_MS 1000
#define WRITER_TICK_MS 20		/* longest sleep with a take open */
#define WAKE_BYTES_MAX (1u << 20)	/* queued data that wakes the writer */

enum rec_type { REC_EVENT = 1, REC_START, REC_STOP, REC_QUIT, REC_PAD };

struct rec_hdr {
	uint32_t size;		/* whole record, multiple of 8 */
	uint8_t type;		/* enum rec_type */
	uint8_t chanlen;
	uint16_t unused;
	uint32_t datalen;
	int32_t take;
	int64_t utime;
};

#define ALIGN8(x) (((x) + 7u) & ~(size_t)7u)
#define CTRL_MAX ALIGN8(sizeof(struct rec_hdr) + RECORDER_PATH_MAX)
/* Worst case per control record: itself plus a PAD just short of it. */
#define RESERVE_BYTES (RESERVE_SLOTS * 2 * CTRL_MAX)

struct recorder {
	/* Fixed at open. */
	uint8_t *ring;
	size_t cap;
	unsigned max_slots;
	size_t max_event;
	size_t wake_bytes;
	unsigned fsync_ms;
	int efd;
	int dirfd;
	char dir[RECORDER_PATH_MAX];
	char prefix[64];
	pthread_t thread;
	int thread_started;

	/* Shared indices (see the protocol above). */
	_Atomic uint64_t head;
	_Atomic uint64_t tail;
	_Atomic uint64_t rec_in;	/* records produced */
	_Atomic uint64_t rec_out;	/* records consumed */
	_Atomic int sleeping;
	_Atomic int failed_take;	/* take that ended on an error, 0 */
	_Atomic int failed_errno;
	_Atomic uint64_t used_high;

	/* Producer (main loop) only. */
	int recording;
	int cur_take;
	int next_take;
	char cur_file[RECORDER_PATH_MAX];
	int64_t p_drops;		/* this take */
	int64_t p_drops_total;

	/* Writer thread only. */
	char w_file[RECORDER_PATH_MAX];
	int fd;
	int64_t w_eventnum;
	int64_t w_bytes_synced_ms;	/* CLOCK_MONOTONIC ms of last sync */
	int w_dirty;
	int64_t w_statvfs_ms;
	uint8_t evhdr[BATCH_EVENTS][LCM_EV_HDR];
	int64_t evend[BATCH_EVENTS];	/* file offset after each event */
	struct iovec iov[BATCH_EVENTS * 3];

	/* Writer-published state, under mu (held for copies only). */
	pthread_mutex_t mu;
	int w_take;
	int64_t w_bytes;
	int64_t w_events;
	int64_t w_drops;
	int64_t w_drops_total;
	int w_errno;
	char w_error[192];
	int64_t w_disk_free;
};

static int64_t now_ms(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

static void put_be32(uint8_t *p, uint32_t v)
{
	p[0] = (uint8_t)(v >> 24);
	p[1] = (uint8_t)(v >> 16);
	p[2] = (uint8_t)(v >> 8);
	p[3] = (uint8_t)v;
}

static void put_be64(uint8_t *p, uint64_t v)
{
	put_be32(p, (uint32_t)(v >> 32));
	put_be32(p + 4, (uint32_t)v);
}

/* ---- producer side ---- */

static void wake_writer(struct recorder *r, int force)
{
	uint64_t one = 1;
	ssize_t n;

	if (atomic_load(&r->sleeping) || force) {
		atomic_store(&r->sleeping, 0);
		n = write(r->efd, &one, sizeof(one));
		(void)n;	/* EAGAIN: a wake-up is pending anyway */
	}
}

/*
 * Append one record. Control records may use the reserved room; data
 * records leave it free. Returns 0 or -EAGAIN (no room).
 */
static int enqueue(struct recorder *r, int type, const char *chan,
		   size_t chanlen, const void *data, size_t len, int take,
		   int64_t utime)
{
	int control = type != REC_EVENT;
	size_t need = ALIGN8(sizeof(struct rec_hdr) + chanlen + len);
	uint64_t head = atomic_load_explicit(&r->head, memory_order_relaxed);
	uint64_t tail = atomic_load_explicit(&r->tail, memory_order_acquire);
	uint64_t in = atomic_load_explicit(&r->rec_in, memory_order_relaxed);
	uint64_t out = atomic_load_explicit(&r->rec_out, memory_order_acquire);
	size_t used = (size_t)(head - tail);
	size_t pos = (size_t)(head % r->cap);
	size_t padn = r->cap - pos < need ? r->cap - pos : 0;
	size_t reserve = control ? 0 : RESERVE_BYTES;
	unsigned slots = control ? r->max_slots + RESERVE_SLOTS : r->max_slots;
	struct rec_hdr h;

	if (padn + need + reserve > r->cap - used ||
	    in - out + (padn ? 2 : 1) > slots)
		return -EAGAIN;
	if (padn) {
		if (padn >= sizeof(h)) {
			memset(&h, 0, sizeof(h));
			h.size = (uint32_t)padn;
			h.type = REC_PAD;
			memcpy(r->ring + pos, &h, sizeof(h));
		}
		pos = 0;
		in++;	/* the PAD counts as a record either way */
	}
	memset(&h, 0, sizeof(h));
	h.size = (uint32_t)need;
	h.type = (uint8_t)type;
	h.chanlen = (uint8_t)chanlen;
	h.datalen = (uint32_t)len;
	h.take = take;
	h.utime = utime;
	memcpy(r->ring + pos, &h, sizeof(h));
	if (chanlen)
		memcpy(r->ring + pos + sizeof(h), chan, chanlen);
	if (len)
		memcpy(r->ring + pos + sizeof(h) + chanlen, data, len);
	used += padn + need;
	if (used > atomic_load_explicit(&r->used_high, memory_order_relaxed))
		atomic_store_explicit(&r->used_high, used,
				      memory_order_relaxed);
	atomic_store_explicit(&r->rec_in, in + 1, memory_order_release);
	atomic_store(&r->head, head + padn + need);
	if (control || used >= r->wake_bytes ||
	    in + 1 - out >= r->max_slots / 4)
		wake_writer(r, control);
	return 0;
}

int recorder_write(struct recorder *r, const char *channel, int64_t utime,
		   const void *data, size_t len)
{
	size_t chanlen;

	if (!r->recording)
		return -ENOTCONN;
	if (atomic_load_explicit(&r->failed_take, memory_order_acquire) ==
	    r->cur_take)
		return -atomic_load(&r->failed_errno);
	chanlen = channel ? strnlen(channel, RECORDER_MAX_CHANNEL + 1) : 0;
	if (chanlen == 0 || chanlen > RECORDER_MAX_CHANNEL)
		return -EINVAL;
	if (len > r->max_event) {
		r->p_drops++;
		r->p_drops_total++;
		return -EMSGSIZE;
	}
	if (enqueue(r, REC_EVENT, channel, chanlen, data, len, r->cur_take,
		    utime) < 0) {
		r->p_drops++;
		r->p_drops_total++;
		return -EAGAIN;
	}
	return 0;
}

void recorder_tap(void *ctx, const char *channel, int64_t utime,
		  const void *data, size_t len)
{
	(void)recorder_write(ctx, channel, utime, data, len);
}

int recorder_start(struct recorder *r, int64_t utime, int *take)
{
	char stamp[32];
	struct tm tm;
	time_t secs = (time_t)(utime / 1000000);
	int n;

	if (r->recording &&
	    atomic_load(&r->failed_take) != r->cur_take)
		return -EALREADY;
	if (!gmtime_r(&secs, &tm))
		return -EINVAL;
	strftime(stamp, sizeof(stamp), "%Y%m%d-%H%M%SZ", &tm);
	n = snprintf(r->cur_file, sizeof(r->cur_file), "%s/%s-%s-take%04d.lcmlog",
		     r->dir, r->prefix, stamp, r->next_take);
	if (n < 0 || (size_t)n >= sizeof(r->cur_file))
		return -ENAMETOOLONG;	/* ruled out by recorder_open() */
	if (enqueue(r, REC_START, NULL, 0, r->cur_file, (size_t)n + 1,
		    r->next_take, utime) < 0)
		return -EBUSY;
	r->recording = 1;
	r->cur_take = r->next_take++;
	r->p_drops = 0;
	if (take)
		*take = r->cur_take;
	return 0;
}

int recorder_stop(struct recorder *r)
{
	if (!r->recording)
		return -ENOTCONN;
	if (enqueue(r, REC_STOP, NULL, 0, NULL, 0, r->cur_take, 0) < 0)
		return -EBUSY;
	r->recording = 0;
	return 0;
}

int recorder_recording(const struct recorder *r)
{
	return r->recording &&
	       atomic_load(&r->failed_take) != r->cur_take;
}

int recorder_status(struct recorder *r, struct recorder_status *st)
{
	uint64_t head = atomic_load(&r->head);
	uint64_t tail = atomic_load(&r->tail);
	int failed = atomic_load(&r->failed_take);

	memset(st, 0, sizeof(*st));
	st->take = r->cur_take;
	if (r->cur_take)
		snprintf(st->file, sizeof(st->file), "%s", r->cur_file);
	if (r->cur_take && failed == r->cur_take)
		st->state = RECORDER_ERROR;
	else
		st->state = r->recording ? RECORDER_RECORDING : RECORDER_IDLE;
	st->drops = r->p_drops;
	st->drops_total = r->p_drops_total;
	st->queue_used = (size_t)(head - tail);
	st->queue_high = (size_t)atomic_load(&r->used_high);
	st->queue_bytes = r->cap;
	st->next_take = r->next_take;
	pthread_mutex_lock(&r->mu);
	if (r->w_take == r->cur_take) {
		st->bytes = r->w_bytes;
		st->events = r->w_events;
		st->drops += r->w_drops;
	}
	st->drops_total += r->w_drops_total;
	st->last_errno = r->w_errno;
	snprintf(st->error, sizeof(st->error), "%s", r->w_error);
	st->disk_free = r->w_disk_free;
	pthread_mutex_unlock(&r->mu);
	return 0;
}

/* ---- writer thread ---- */

static void refresh_disk_free(struct recorder *r)
{
	struct statvfs sv;
	int64_t v = -1;

	if (fstatvfs(r->dirfd, &sv) == 0)
		v = (int64_t)sv.f_bavail * (int64_t)sv.f_frsize;
	pthread_mutex_lock(&r->mu);
	r->w_disk_free = v;
	pthread_mutex_unlock(&r->mu);
	r->w_statvfs_ms = now_ms();
}

static void set_error(struct recorder *r, int take, int err, const char *fmt,
		      const char *file)
{
	pthread_mutex_lock(&r->mu);
	r->w_errno = err;
	snprintf(r->w_error, sizeof(r->w_error), fmt, file, strerror(err));
	pthread_mutex_unlock(&r->mu);
	atomic_store(&r->failed_errno, err);
	atomic_store_explicit(&r->failed_take, take, memory_order_release);
}

static void count_writer_drops(struct recorder *r, int64_t n)
{
	pthread_mutex_lock(&r->mu);
	r->w_drops += n;
	r->w_drops_total += n;
	pthread_mutex_unlock(&r->mu);
}

static void close_take(struct recorder *r)
{
	if (r->fd < 0)
		return;
	if (fdatasync(r->fd) < 0 && errno != EINVAL) {
		/* Data written may not be on the disk: say so. */
		set_error(r, r->w_take, errno, "sync of %s failed: %s",
			  r->w_file);
	}
	close(r->fd);
	r->fd = -1;
	r->w_dirty = 0;
	refresh_disk_free(r);
}

/*
 * A write failed: keep the whole events (truncate any partial tail),
 * sync, close, report. good = file size after the last whole event.
 */
static void fail_take(struct recorder *r, int err, int64_t good,
		      int64_t whole_events)
{
	pthread_mutex_lock(&r->mu);
	r->w_bytes = good;
	r->w_events = whole_events;
	pthread_mutex_unlock(&r->mu);
	if (ftruncate(r->fd, good) < 0)
		err = err ? err : errno;
	fdatasync(r->fd);
	close(r->fd);
	r->fd = -1;
	r->w_dirty = 0;
	set_error(r, r->w_take, err ? err : EIO,
		  "take ended: writing %s failed: %s", r->w_file);
	refresh_disk_free(r);
}

/* Write the n events gathered in r->iov (niov entries). */
static void flush_batch(struct recorder *r, int n, int niov)
{
	struct iovec *iov = r->iov;
	int64_t start, done = 0;
	int64_t total;
	int whole;

	if (n == 0 || r->fd < 0)
		return;
	pthread_mutex_lock(&r->mu);
	start = r->w_bytes;
	pthread_mutex_unlock(&r->mu);
	total = r->evend[n - 1] - start;
	while (done < total) {
		ssize_t w = writev(r->fd, iov, niov);

		if (w < 0 && errno == EINTR)
			continue;
		if (w <= 0) {
			int err = w < 0 ? errno : ENOSPC;

			for (whole = 0; whole < n &&
			     r->evend[whole] <= start + done; whole++)
				;
			fail_take(r, err, whole ? r->evend[whole - 1] : start,
				  r->w_eventnum - n + whole);
			count_writer_drops(r, n - whole);
			return;
		}
		done += w;
		/* Advance past what was written (short writes). */
		while (niov > 0 && (size_t)w >= iov->iov_len) {
			w -= (ssize_t)iov->iov_len;
			iov++;
			niov--;
		}
		if (niov > 0 && w > 0) {
			iov->iov_base = (uint8_t *)iov->iov_base + w;
			iov->iov_len -= (size_t)w;
		}
	}
	pthread_mutex_lock(&r->mu);
	r->w_bytes = start + total;
	r->w_events = r->w_eventnum;
	pthread_mutex_unlock(&r->mu);
	r->w_dirty = 1;
}

static void open_take(struct recorder *r, int take, const char *path)
{
	snprintf(r->w_file, sizeof(r->w_file), "%s", path);
	pthread_mutex_lock(&r->mu);
	r->w_take = take;
	r->w_bytes = 0;
	r->w_events = 0;
	r->w_drops = 0;
	r->w_errno = 0;
	r->w_error[0] = '\0';
	pthread_mutex_unlock(&r->mu);
	r->w_eventnum = 0;
	r->fd = open(path, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0640);
	if (r->fd < 0) {
		set_error(r, take, errno, "cannot create take %s: %s", path);
		return;
	}
	/* The directory entry must survive a power cut too. */
	fsync(r->dirfd);
	r->w_bytes_synced_ms = now_ms();
}

/* Sync if due; refresh free space if due. Returns ms to the next duty. */
static int housekeeping(struct recorder *r)
{
	int64_t now = now_ms();
	int64_t next = STATVFS_MS;

	if (r->fd >= 0 && r->w_dirty) {
		int64_t due = r->w_bytes_synced_ms + r->fsync_ms;

		if (now >= due) {
			if (fdatasync(r->fd) < 0 && errno != EINVAL) {
				int64_t good, ev;

				pthread_mutex_lock(&r->mu);
				good = r->w_bytes;
				ev = r->w_events;
				pthread_mutex_unlock(&r->mu);
				fail_take(r, errno, good, ev);
			} else {
				r->w_dirty = 0;
				r->w_bytes_synced_ms = now;
			}
		} else if (due - now < next) {
			next = due - now;
		}
	}
	if (now - r->w_statvfs_ms >= STATVFS_MS)
		refresh_disk_free(r);
	else if (r->w_statvfs_ms + STATVFS_MS - now < next)
		next = r->w_statvfs_ms + STATVFS_MS - now;
	return next < 1 ? 1 : (int)next;
}

static void *writer_main(void *arg)
{
	struct recorder *r = arg;
	uint64_t tail = atomic_load(&r->tail);
	int quit = 0;

	refresh_disk_free(r);
	while (!quit) {
		uint64_t head = atomic_load(&r->head);
		uint64_t consumed = 0;
		int n = 0, niov = 0;
		int64_t off;

		if (head == tail) {
			int timeout = housekeeping(r);

			if (r->fd >= 0 && timeout > WRITER_TICK_MS)
				timeout = WRITER_TICK_MS;
			struct pollfd pfd = { .fd = r->efd, .events = POLLIN };
			uint64_t v;

			atomic_store(&r->sleeping, 1);
			if (atomic_load(&r->head) == tail) {
				if (poll(&pfd, 1, timeout) > 0 &&
				    read(r->efd, &v, sizeof(v)) < 0)
					v = 0;
			}
			atomic_store(&r->sleeping, 0);
			continue;
		}
		pthread_mutex_lock(&r->mu);
		off = r->w_bytes;
		pthread_mutex_unlock(&r->mu);
		/* Gather records from tail towards head. */
		while (tail != head && n < BATCH_EVENTS) {
			size_t pos = (size_t)(tail % r->cap);
			struct rec_hdr h;
			uint8_t *p;

			if (r->cap - pos < sizeof(h)) {
				tail += r->cap - pos;	/* implicit pad */
				consumed++;
				continue;
			}
			memcpy(&h, r->ring + pos, sizeof(h));
			if (h.type == REC_PAD) {
				tail += h.size;
				consumed++;
				continue;
			}
			p = r->ring + pos + sizeof(h);
			if (h.type == REC_EVENT) {
				if (r->fd < 0) {
					/* Take failed or never opened. */
					count_writer_drops(r, 1);
				} else {
					uint8_t *e = r->evhdr[n];

					put_be32(e, LCM_LOG_MAGIC);
					put_be64(e + 4, (uint64_t)r->w_eventnum++);
					put_be64(e + 12, (uint64_t)h.utime);
					put_be32(e + 20, h.chanlen);
					put_be32(e + 24, h.datalen);
					off += LCM_EV_HDR + h.chanlen + h.datalen;
					r->evend[n] = off;
					r->iov[niov].iov_base = e;
					r->iov[niov++].iov_len = LCM_EV_HDR;
					r->iov[niov].iov_base = p;
					r->iov[niov++].iov_len = h.chanlen;
					r->iov[niov].iov_base = p + h.chanlen;
					r->iov[niov++].iov_len = h.datalen;
					n++;
				}
				tail += h.size;
				consumed++;
				continue;
			}
			/* A control record: write what came before it. */
			flush_batch(r, n, niov);
			n = niov = 0;
			if (h.type == REC_START) {
				close_take(r);
				open_take(r, h.take, (const char *)p);
			} else if (h.type == REC_STOP) {
				close_take(r);
			} else if (h.type == REC_QUIT) {
				close_take(r);
				quit = 1;
			}
			tail += h.size;
			consumed++;
			break;
		}
		flush_batch(r, n, niov);
		atomic_fetch_add_explicit(&r->rec_out, consumed,
					  memory_order_release);
		atomic_store_explicit(&r->tail, tail, memory_order_release);
		housekeeping(r);
	}
	return NULL;
}

/* ---- open / close ---- */

/* Highest take number among DIR/PREFIX-*-takeNNNN.lcmlog, 0 if none. */
static int scan_takes(const char *dir, const char *prefix)
{
	DIR *d = opendir(dir);
	struct dirent *de;
	size_t plen = strlen(prefix);
	int best = 0;

	if (!d)
		return 0;
	while ((de = readdir(d))) {
		const char *s = de->d_name, *t;
		char *end;
		long v;

		if (strncmp(s, prefix, plen) || s[plen] != '-')
			continue;
		t = strstr(s + plen, "-take");
		if (!t)
			continue;
		v = strtol(t + 5, &end, 10);
		if (end == t + 5 || strcmp(end, ".lcmlog") || v < 0 ||
		    v >= INT_MAX - 1)
			continue;
		if (v > best)
			best = (int)v;
	}
	closedir(d);
	return best;
}

struct recorder *recorder_open(const struct recorder_config *cfg, char *err,
			       size_t errlen)
{
	char dummy[8];
	struct recorder *r;
	struct stat st;
	const char *prefix = cfg->prefix && *cfg->prefix ? cfg->prefix : "mocap";
	size_t qb = cfg->queue_bytes ? cfg->queue_bytes :
		    RECORDER_DEFAULT_QUEUE_BYTES;
	sigset_t all, old;
	size_t i;

	/* recorder_start() names files with gmtime_r(), whose first call in
	 * glibc loads the time zone (fopen, fread, strdup of /etc/localtime):
	 * done here, at open, so that starting a take allocates nothing. */
	tzset();
	if (!err) {
		err = dummy;
		errlen = sizeof(dummy);
	}
	if (!cfg->dir || !*cfg->dir) {
		snprintf(err, errlen, "recorder: take directory is empty: "
			 "expected a directory path");
		return NULL;
	}
	/* Longest name: DIR/PREFIX-YYYYMMDD-HHMMSSZ-takeNNNNNNNNNN.lcmlog */
	if (strlen(cfg->dir) + strlen(prefix) + 40 >= RECORDER_PATH_MAX ||
	    strlen(prefix) >= 64) {
		snprintf(err, errlen, "recorder: take directory '%s' with "
			 "prefix '%s' is too long: expected at most %d bytes "
			 "together", cfg->dir, prefix, RECORDER_PATH_MAX - 41);
		return NULL;
	}
	for (i = 0; prefix[i]; i++) {
		if (prefix[i] == '/') {
			snprintf(err, errlen, "recorder: take prefix '%s' "
				 "contains '/': expected a file-name prefix",
				 prefix);
			return NULL;
		}
	}
	if (qb < MIN_QUEUE_BYTES || qb > ((size_t)1 << 34)) {
		snprintf(err, errlen, "recorder: queue_bytes %zu out of "
			 "range: expected %u..%zu", qb, MIN_QUEUE_BYTES,
			 (size_t)1 << 34);
		return NULL;
	}
	qb &= ~(size_t)7;
	if (cfg->max_event_bytes > qb / 4) {
		snprintf(err, errlen, "recorder: max_event_bytes %zu too "
			 "large: expected at most queue_bytes/4 = %zu",
			 cfg->max_event_bytes, qb / 4);
		return NULL;
	}
	if (mkdir(cfg->dir, 0750) < 0 && errno != EEXIST) {
		snprintf(err, errlen, "recorder: cannot create take directory "
			 "'%s': %s", cfg->dir, strerror(errno));
		return NULL;
	}
	if (stat(cfg->dir, &st) < 0 || !S_ISDIR(st.st_mode)) {
		snprintf(err, errlen, "recorder: take directory '%s': %s",
			 cfg->dir, errno ? strerror(errno) : "not a directory");
		return NULL;
	}
	if (access(cfg->dir, W_OK | X_OK) < 0) {
		snprintf(err, errlen, "recorder: take directory '%s' is not "
			 "writable: %s", cfg->dir, strerror(errno));
		return NULL;
	}
	r = calloc(1, sizeof(*r));
	if (!r) {
		snprintf(err, errlen, "recorder: out of memory");
		return NULL;
	}
	r->fd = -1;
	r->efd = -1;
	r->dirfd = -1;
	r->w_disk_free = -1;
	pthread_mutex_init(&r->mu, NULL);
	snprintf(r->dir, sizeof(r->dir), "%s", cfg->dir);
	snprintf(r->prefix, sizeof(r->prefix), "%s", prefix);
	r->cap = qb;
	r->max_slots = cfg->queue_events ? cfg->queue_events :
		       RECORDER_DEFAULT_QUEUE_EVENTS;
	r->max_event = cfg->max_event_bytes ? cfg->max_event_bytes : qb / 4;
	r->fsync_ms = cfg->fsync_ms ? cfg->fsync_ms : RECORDER_DEFAULT_FSYNC_MS;
	r->wake_bytes = qb / 8 < WAKE_BYTES_MAX ? qb / 8 : WAKE_BYTES_MAX;
	r->next_take = scan_takes(cfg->dir, prefix) + 1;
	r->ring = malloc(qb);
	if (!r->ring) {
		snprintf(err, errlen, "recorder: cannot allocate a %zu-byte "
			 "queue: %s", qb, strerror(errno));
		goto fail;
	}
	/* Fault every page in now, not in the frame loop. Not with zeros:
	 * the compiler turns malloc + memset(0) into calloc, which leaves
	 * fresh mmap()ed pages untouched (measured: a 64 KiB recorder_write
	 * took 25 us of page faults instead of 5 us of copying). */
	memset(r->ring, 0xa5, qb);
	r->dirfd = open(cfg->dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
	r->efd = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
	if (r->dirfd < 0 || r->efd < 0) {
		snprintf(err, errlen, "recorder: %s '%s': %s",
			 r->dirfd < 0 ? "cannot open" : "eventfd for",
			 cfg->dir, strerror(errno));
		goto fail;
	}
	refresh_disk_free(r);
	/* The writer takes no signals: they belong to the main loop. */
	sigfillset(&all);
	pthread_sigmask(SIG_SETMASK, &all, &old);
	i = (size_t)pthread_create(&r->thread, NULL, writer_main, r);
	pthread_sigmask(SIG_SETMASK, &old, NULL);
	if (i) {
		snprintf(err, errlen, "recorder: cannot start writer thread: %s",
			 strerror((int)i));
		goto fail;
	}
	r->thread_started = 1;
	return r;
fail:
	recorder_close(r);
	return NULL;
}

void recorder_close(struct recorder *r)
{
	if (!r)
		return;
	if (r->thread_started) {
		if (r->recording)
			recorder_stop(r);
		/* QUIT has reserved room unless the writer is wedged with
		 * more than RESERVE_SLOTS controls queued: then wait. */
		while (enqueue(r, REC_QUIT, NULL, 0, NULL, 0, 0, 0) < 0) {
			wake_writer(r, 1);
			usleep(1000);
		}
		pthread_join(r->thread, NULL);
	}
	if (r->efd >= 0)
		close(r->efd);
	if (r->dirfd >= 0)
		close(r->dirfd);
	if (r->fd >= 0)
		close(r->fd);
	pthread_mutex_destroy(&r->mu);
	free(r->ring);
	free(r);
}
