/*
 * freenect.c - Kinect v1 sensors through libfreenect (freenect.h).
 *
 * Two threads. The frame thread (the caller of read()) only handles USB
 * events without blocking (freenect_process_events_timeout() with a zero
 * timeout on each open sensor's own context), pairs frames and hands them
 * out. Everything that can block on USB runs on the supervisor thread
 * this source starts: opening a sensor by serial (its own libusb and
 * libfreenect contexts, modes, buffers, callbacks, streams started),
 * closing a lost one, the retries once a second, and libusb hotplug
 * (reading a new device's serial). A sensor moves between them through
 * its state, an atomic: IDLE (the supervisor's: closed, retrying) -> READY
 * (opened, handed over) -> OPEN (the frame thread's) -> LOST (handed back
 * to be closed) -> IDLE. Each has a context of its own, so the frame
 * thread's event handling never runs a callback of a device the supervisor
 * is still setting up, and the supervisor never touches a context the
 * frame thread handles. The supervisor's news (a Kinect plugged in or out)
 * waits in a fixed ring for next_event(); its error text under a mutex.
 *
 * Callbacks run inside freenect_process_events_timeout(), in the frame
 * thread. A depth or colour callback marks the buffer libfreenect just
 * filled as complete and registers the other buffer of the pair for the
 * next frame; read() pairs a complete depth frame with the colour frame
 * nearest in time (within half a period) and copies both out.
 *
 * fakenect (one recorded device, no USB) runs on the frame thread alone,
 * as it always did: opened at open(), never reopened.
 */
#include "freenect.h"

#include <dlfcn.h>
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <time.h>
#include <unistd.h>

#include "clock.h"
#include "usb_epoll.h"
#include "usb_hotplug.h"

#include <libfreenect.h>
#include <libusb.h>

#define W 640
#define H 480
#define LOST_PERIODS 3
#define RETRY_US 1000000
#define DRIFT_MAX 1e-3
#define EVENTS 16		/* supervisor news kept for next_event() */
#define EVENT_LEN 192

/* A sensor's state: who owns its device (see the top of this file). */
enum { S_IDLE = 0, S_READY, S_OPEN, S_LOST };

struct kinect_src;

struct sensor {
	struct kinect_src *src;
	int camera;
	char serial[KINECT_SERIAL_LEN];
	_Atomic int state;
	/* the device: the supervisor's in IDLE and LOST, the frame thread's
	 * in OPEN; handed over in READY */
	libusb_context *usb;		/* its own (real hardware) */
	freenect_context *ctx;		/* its own, or the source's (fakenect) */
	freenect_device *dev;
	uint16_t *depth[2];
	uint8_t *video[2];
	int dcur, vcur;		/* buffer registered with libfreenect */
	int d_ready, v_ready;	/* index of a complete frame, -1 none */
	uint32_t d_raw;
	int64_t d_utime, v_utime, d_arrival;
	struct kinect_tsmap dmap, vmap;
	int64_t seq, last_mono;
	int64_t next_retry;		/* the supervisor's */
	atomic_llong attempts;		/* opens by serial that found none */
	int adopted;			/* the frame thread has had it open */
	struct kinect_info info;	/* the frame thread's */
};

struct kinect_src {
	freenect_context *ctx;	/* fakenect's one context */
	int fake;		/* fakenect: one device, 11-bit only, no fds */
	int epfd;		/* the frame thread's: every open sensor's fds */
	int nsensors, next;
	int want_images;
	int registered;
	freenect_frame_mode dmode, vmode;
	uint16_t raw2mm[2048];
	struct sensor s[KINECT_MAX_SENSORS];
	int64_t period_us;
	int ended;
	int errors;		/* consecutive process_events failures */
	/* the supervisor thread */
	pthread_t sup;
	int sup_running;
	atomic_int stop, arrived;
	int wake;		/* eventfd: wake the supervisor */
	struct usb_hotplug *hotplug;
	/* shared, under lock: the error text and the supervisor's news */
	pthread_mutex_t lock;
	char err[256], err_out[256];
	char ev[EVENTS][EVENT_LEN];
	int ev_head, ev_n;
};

/* libfreenect's log callback carries no user pointer: map ctx -> source.
 * Contexts are made and shut down on the supervisor thread. */
#define CTX_SLOTS (4 * KINECT_MAX_SENSORS)
static struct {
	pthread_mutex_t lock;
	freenect_context *ctx[CTX_SLOTS];
	struct kinect_src *src[CTX_SLOTS];
} g_kinect = { .lock = PTHREAD_MUTEX_INITIALIZER };

const char *kinect_no_skeleton_reason(void)
{
	return "Kinect v1 through libfreenect gives depth and colour only: "
	       "its frames bring no skeleton (the Kinect SDK's tracker is "
	       "Windows-only, NiTE2 is not packaged and this build has no "
	       "NiTE2 support)";
}

uint16_t kinect_raw_to_mm(uint16_t raw)
{
	double z;

	if (raw >= FREENECT_DEPTH_RAW_NO_VALUE)
		return 0;
	z = 0.1236 * tan((double)raw / 2842.5 + 1.1863);
	if (!(z >= 0.3 && z <= 10.0))
		return 0;
	return (uint16_t)lround(z * 1000.0);
}

void kinect_tsmap_init(struct kinect_tsmap *m)
{
	memset(m, 0, sizeof(*m));
	m->slope = 1.0;
}

/* Least-squares slope of host on device time over the block minima. */
static void fit_slope(struct kinect_tsmap *m)
{
	double sx = 0, sy = 0, sxx = 0, sxy = 0, x0, y0, den, b;
	int n = m->nb;

	if (n < 3)
		return;
	x0 = (double)m->bdev[0];	/* centred: the sums stay small */
	y0 = (double)m->bhost[0];
	for (int i = 0; i < n; i++) {
		double x = (double)m->bdev[i] - x0, y = (double)m->bhost[i] - y0;

		sx += x;
		sy += y;
		sxx += x * x;
		sxy += x * y;
	}
	den = n * sxx - sx * sx;
	if (!(den > 0))
		return;
	b = (n * sxy - sx * sy) / den;
	if (b > 1 + DRIFT_MAX)
		b = 1 + DRIFT_MAX;
	if (b < 1 - DRIFT_MAX)
		b = 1 - DRIFT_MAX;
	m->slope = b;
}

int64_t kinect_tsmap_add(struct kinect_tsmap *m, uint32_t raw,
			 int64_t host_us)
{
	int64_t dev, t;

	if (clock_offset_samples(&m->win) == 0)
		m->ext = raw;
	else
		m->ext += (uint32_t)(raw - m->last_raw);	/* wraps */
	m->last_raw = raw;
	dev = m->ext / KINECT_TICKS_PER_US;
	/* block minima of host - dev: the lower envelope for the slope */
	if (!m->inblock || host_us - dev < m->cur_host - m->cur_dev) {
		m->cur_dev = dev;
		m->cur_host = host_us;
	}
	if (++m->inblock == KINECT_TS_BLOCK) {
		m->bdev[m->bhead] = m->cur_dev;
		m->bhost[m->bhead] = m->cur_host;
		m->bhead = (m->bhead + 1) % KINECT_TS_BLOCKS;
		if (m->nb < KINECT_TS_BLOCKS)
			m->nb++;
		m->inblock = 0;
		fit_slope(m);
	}
	clock_offset_add(&m->win, dev, host_us);
	clock_offset_estimate(&m->win, m->slope, 0, &m->offset);
	t = clock_offset_to_host(&m->win, m->slope, 0, dev);
	return t;
}


static void ctx_register(freenect_context *ctx, struct kinect_src *k)
{
	pthread_mutex_lock(&g_kinect.lock);
	for (int i = 0; i < CTX_SLOTS; i++) {
		if (!g_kinect.ctx[i]) {
			g_kinect.ctx[i] = ctx;
			g_kinect.src[i] = k;
			break;
		}
	}
	pthread_mutex_unlock(&g_kinect.lock);
}

static void ctx_unregister(freenect_context *ctx)
{
	pthread_mutex_lock(&g_kinect.lock);
	for (int i = 0; i < CTX_SLOTS; i++) {
		if (g_kinect.ctx[i] == ctx) {
			g_kinect.ctx[i] = NULL;
			g_kinect.src[i] = NULL;
		}
	}
	pthread_mutex_unlock(&g_kinect.lock);
}

/* The error text, from either thread. */
static void set_err(struct kinect_src *k, const char *fmt, ...)
	__attribute__((format(printf, 2, 3)));

static void set_err(struct kinect_src *k, const char *fmt, ...)
{
	va_list ap;

	pthread_mutex_lock(&k->lock);
	va_start(ap, fmt);
	vsnprintf(k->err, sizeof(k->err), fmt, ap);
	va_end(ap);
	pthread_mutex_unlock(&k->lock);
}

/* News for next_event(): the oldest goes when the ring is full. */
static void post_event(struct kinect_src *k, const char *fmt, ...)
	__attribute__((format(printf, 2, 3)));

static void post_event(struct kinect_src *k, const char *fmt, ...)
{
	va_list ap;
	int slot;

	pthread_mutex_lock(&k->lock);
	if (k->ev_n == EVENTS) {
		k->ev_head = (k->ev_head + 1) % EVENTS;
		k->ev_n--;
	}
	slot = (k->ev_head + k->ev_n) % EVENTS;
	va_start(ap, fmt);
	vsnprintf(k->ev[slot], EVENT_LEN, fmt, ap);
	va_end(ap);
	k->ev_n++;
	pthread_mutex_unlock(&k->lock);
}

static void log_cb(freenect_context *ctx, freenect_loglevel level,
		   const char *msg)
{
	struct kinect_src *k = NULL;
	size_t n;

	if (level > FREENECT_LOG_WARNING)
		return;
	pthread_mutex_lock(&g_kinect.lock);
	for (int i = 0; i < CTX_SLOTS; i++)
		if (g_kinect.ctx[i] == ctx)
			k = g_kinect.src[i];
	pthread_mutex_unlock(&g_kinect.lock);
	if (!k)
		return;
	pthread_mutex_lock(&k->lock);
	snprintf(k->err, sizeof(k->err), "libfreenect: %s", msg);
	n = strlen(k->err);
	while (n && (k->err[n - 1] == '\n' || k->err[n - 1] == '\r'))
		k->err[--n] = '\0';
	pthread_mutex_unlock(&k->lock);
}

static struct sensor *sensor_of(freenect_device *dev)
{
	return freenect_get_user(dev);
}

static void depth_cb(freenect_device *dev, void *data, uint32_t ts)
{
	struct sensor *s = sensor_of(dev);
	int64_t arrival = real_us();

	if (!s)
		return;
	s->d_ready = s->dcur;
	s->d_raw = ts;
	s->d_arrival = mono_us();
	s->d_utime = kinect_tsmap_add(&s->dmap, ts, arrival);
	s->dcur ^= 1;
	freenect_set_depth_buffer(dev, s->depth[s->dcur]);
	s->last_mono = s->d_arrival;
}

static void video_cb(freenect_device *dev, void *data, uint32_t ts)
{
	struct sensor *s = sensor_of(dev);

	if (!s)
		return;
	s->v_ready = s->vcur;
	s->v_utime = kinect_tsmap_add(&s->vmap, ts, real_us());
	s->vcur ^= 1;
	freenect_set_video_buffer(dev, s->video[s->vcur]);
}

static void epoll_add(int fd, short events, void *user)
{
	usb_epoll_add(((struct kinect_src *)user)->epfd, fd, events);
}

static void epoll_del(int fd, void *user)
{
	usb_epoll_del(((struct kinect_src *)user)->epfd, fd);
}

/* Stop the streams, close the device and its contexts (may block). */
static void sensor_close(struct sensor *s)
{
	if (s->dev) {
		freenect_stop_depth(s->dev);
		freenect_stop_video(s->dev);
		freenect_close_device(s->dev);
		s->dev = NULL;
	}
	if (s->ctx && !s->src->fake) {
		ctx_unregister(s->ctx);
		freenect_shutdown(s->ctx);
		s->ctx = NULL;
	}
	if (s->usb) {
		libusb_set_pollfd_notifiers(s->usb, NULL, NULL, NULL);
		libusb_exit(s->usb);
		s->usb = NULL;
	}
}

/* Modes, buffers, callbacks and streams of a device just opened. */
static int sensor_setup(struct kinect_src *k, struct sensor *s, char *err,
			size_t errlen)
{
	freenect_set_user(s->dev, s);
	s->dcur = s->vcur = 0;
	s->d_ready = s->v_ready = -1;
	kinect_tsmap_init(&s->dmap);
	kinect_tsmap_init(&s->vmap);
	if (freenect_set_depth_mode(s->dev, k->dmode) < 0 ||
	    freenect_set_video_mode(s->dev, k->vmode) < 0) {
		snprintf(err, errlen, "kinect: camera %d (%s): depth or video "
			 "mode refused", s->camera, s->serial);
		return -EIO;
	}
	freenect_set_depth_buffer(s->dev, s->depth[0]);
	freenect_set_video_buffer(s->dev, s->video[0]);
	freenect_set_depth_callback(s->dev, depth_cb);
	freenect_set_video_callback(s->dev, video_cb);
	if (freenect_start_depth(s->dev) < 0 ||
	    (k->want_images && freenect_start_video(s->dev) < 0)) {
		snprintf(err, errlen, "kinect: camera %d (%s): cannot start "
			 "streams", s->camera, s->serial);
		return -EIO;
	}
	s->last_mono = mono_us();
	return 0;
}

/*
 * The supervisor's open of a sensor by serial, on contexts of its own:
 * everything up to streams started. 0, or a negative errno with err (and
 * nothing left open).
 */
static int sensor_open(struct kinect_src *k, struct sensor *s, char *err,
		       size_t errlen)
{
	int rc;

	if (libusb_init(&s->usb) < 0) {
		s->usb = NULL;
		snprintf(err, errlen, "kinect: camera %d: libusb_init failed",
			 s->camera);
		return -EIO;
	}
	if (freenect_init(&s->ctx, s->usb) < 0 || !s->ctx) {
		s->ctx = NULL;
		snprintf(err, errlen, "kinect: camera %d: freenect_init failed",
			 s->camera);
		sensor_close(s);
		return -EIO;
	}
	ctx_register(s->ctx, k);
	freenect_set_log_callback(s->ctx, log_cb);
	freenect_set_log_level(s->ctx, FREENECT_LOG_WARNING);
	freenect_select_subdevices(s->ctx, FREENECT_DEVICE_CAMERA);
	rc = freenect_open_device_by_camera_serial(s->ctx, &s->dev, s->serial);
	if (rc < 0 || !s->dev) {
		s->dev = NULL;
		snprintf(err, errlen, "kinect: camera %d: no Kinect with serial "
			 "'%s' (freenect_open_device_by_camera_serial: %d)",
			 s->camera, s->serial, rc);
		sensor_close(s);
		return -ENODEV;
	}
	if ((rc = sensor_setup(k, s, err, errlen)) < 0) {
		sensor_close(s);
		return rc;
	}
	/* its fds join the frame thread's epoll set (epoll_ctl is safe
	 * across threads); libusb tells us of later changes */
	{
		const struct libusb_pollfd **fds = libusb_get_pollfds(s->usb);

		for (int i = 0; fds && fds[i]; i++)
			epoll_add(fds[i]->fd, fds[i]->events, k);
		libusb_free_pollfds(fds);
		libusb_set_pollfd_notifiers(s->usb, epoll_add, epoll_del, k);
	}
	return 0;
}

static void wake(struct kinect_src *k)
{
	uint64_t one = 1;

	if (k->wake >= 0 && write(k->wake, &one, sizeof(one)) < 0) {
		/* the counter is saturated: it is awake anyway */
	}
}

/* A Kinect came or went: news, and the missing sensors are tried now. */
static void hotplug_events(struct kinect_src *k)
{
	struct usb_hotplug_event e;

	usb_hotplug_handle(k->hotplug);
	while (usb_hotplug_next(k->hotplug, &e) == 1) {
		post_event(k, "usb: Kinect %04x:%04x %s on bus %d address %d%s%s",
			   e.vid, e.pid, e.arrived ? "arrived" : "left", e.bus,
			   e.address, e.serial[0] ? ", serial " : "", e.serial);
		if (e.arrived)
			atomic_store(&k->arrived, 1);
	}
}

/*
 * The supervisor thread: closes what the frame thread gave back, opens
 * what is missing (at once, then once a second, and at once when a
 * Kinect arrives), watches hotplug. Sleeps in poll() on its wake fd and
 * the hotplug fd until the next retry.
 */
static void *supervise(void *arg)
{
	struct kinect_src *k = arg;
	char e[256];

	while (!atomic_load(&k->stop)) {
		int64_t now = mono_us(), due = now + RETRY_US, timeout;
		struct pollfd pfd[2];
		int nfd = 0;
		uint64_t drain;

		if (atomic_exchange(&k->arrived, 0))
			for (int i = 0; i < k->nsensors; i++)
				k->s[i].next_retry = 0;
		for (int i = 0; i < k->nsensors && !atomic_load(&k->stop);
		     i++) {
			struct sensor *s = &k->s[i];
			int st = atomic_load(&s->state);

			if (st == S_LOST) {
				sensor_close(s);
				s->next_retry = mono_us() + RETRY_US;
				atomic_store(&s->state, S_IDLE);
				st = S_IDLE;
			}
			if (st != S_IDLE)
				continue;
			if (mono_us() >= s->next_retry) {
				if (sensor_open(k, s, e, sizeof(e)) == 0) {
					atomic_store(&s->state, S_READY);
					continue;
				}
				if (!atomic_fetch_add(&s->attempts, 1) &&
				    !s->adopted)
					set_err(k, "kinect: camera %d (%s) not "
						"found, retrying every %d s (%s)",
						i, s->serial,
						RETRY_US / 1000000, e);
				s->next_retry = mono_us() + RETRY_US;
			}
			if (s->next_retry < due)
				due = s->next_retry;
		}
		if (k->hotplug)
			hotplug_events(k);
		pfd[nfd].fd = k->wake;
		pfd[nfd++].events = POLLIN;
		if (k->hotplug) {
			pfd[nfd].fd = usb_hotplug_fd(k->hotplug);
			pfd[nfd++].events = POLLIN;
		}
		timeout = (due - mono_us()) / 1000;
		if (atomic_load(&k->arrived))
			timeout = 0;
		if (poll(pfd, (nfds_t)nfd, timeout < 0 ? 0 : (int)timeout) > 0 &&
		    (pfd[0].revents & POLLIN) &&
		    read(k->wake, &drain, sizeof(drain)) < 0) {
			/* nothing to drain */
		}
	}
	return NULL;
}

/* Pick the 640x480 modes; no REGISTERED mode (fakenect): 11-bit + table. */
static int pick_modes(struct kinect_src *k, char *err, size_t errlen)
{
	int n = freenect_get_depth_mode_count(), have = 0, have11 = 0;
	freenect_frame_mode m11 = { 0 };

	for (int i = 0; i < n; i++) {
		freenect_frame_mode m = freenect_get_depth_mode(i);

		if (!m.is_valid || m.width != W || m.height != H)
			continue;
		if (m.depth_format == FREENECT_DEPTH_REGISTERED) {
			k->dmode = m;
			have = 1;
		} else if (m.depth_format == FREENECT_DEPTH_11BIT) {
			m11 = m;
			have11 = 1;
		}
	}
	k->registered = have;
	if (!have && have11)
		k->dmode = m11;
	if (!have && !have11) {
		snprintf(err, errlen, "kinect: libfreenect offers no 640x480 "
			 "registered or 11-bit depth mode");
		return -ENOTSUP;
	}
	n = freenect_get_video_mode_count();
	for (int i = 0; i < n; i++) {
		freenect_frame_mode m = freenect_get_video_mode(i);

		if (m.is_valid && m.width == W && m.height == H &&
		    m.video_format == FREENECT_VIDEO_RGB) {
			k->vmode = m;
			k->period_us = m.framerate > 0 ? 1000000 / m.framerate
						       : 33333;
			return 0;
		}
	}
	snprintf(err, errlen, "kinect: libfreenect offers no 640x480 RGB mode");
	return -ENOTSUP;
}


static void kinect_close(void *impl)
{
	struct kinect_src *k = impl;

	if (!k)
		return;
	if (k->sup_running) {
		atomic_store(&k->stop, 1);
		wake(k);
		pthread_join(k->sup, NULL);
	}
	for (int i = 0; i < k->nsensors; i++)
		sensor_close(&k->s[i]);
	usb_hotplug_close(k->hotplug);
	if (k->ctx) {
		ctx_unregister(k->ctx);
		freenect_shutdown(k->ctx);
	}
	for (int i = 0; i < KINECT_MAX_SENSORS; i++) {
		free(k->s[i].depth[0]);
		free(k->s[i].depth[1]);
		free(k->s[i].video[0]);
		free(k->s[i].video[1]);
	}
	if (k->epfd >= 0)
		close(k->epfd);
	if (k->wake >= 0)
		close(k->wake);
	pthread_mutex_destroy(&k->lock);
	free(k);
}

typedef int (*list_fn)(freenect_context *, struct freenect_device_attributes **);
typedef void (*free_fn)(struct freenect_device_attributes *);

/* "*": every sensor libfreenect lists (fakenect: its one device). */
static int list_all(struct kinect_src *k, char *err, size_t errlen)
{
	list_fn list = (list_fn)dlsym(RTLD_DEFAULT,
				      "freenect_list_device_attributes");
	free_fn fr = (free_fn)dlsym(RTLD_DEFAULT,
				    "freenect_free_device_attributes");
	struct freenect_device_attributes *a = NULL, *p;

	if (!list || !fr) {	/* fakenect 0.5.3 has no attribute list */
		if (freenect_num_devices(k->ctx) > 0) {
			snprintf(k->s[0].serial, KINECT_SERIAL_LEN, "fakenect");
			k->nsensors = 1;
		}
	} else if (list(k->ctx, &a) >= 0) {
		for (p = a; p && k->nsensors < KINECT_MAX_SENSORS; p = p->next)
			snprintf(k->s[k->nsensors++].serial, KINECT_SERIAL_LEN,
				 "%s", p->camera_serial ? p->camera_serial : "");
		fr(a);
	}
	if (!k->nsensors) {
		snprintf(err, errlen, "kinect:*: no Kinect v1 found (libusb "
			 "sees no 045e:02ae / 045e:02bf camera)");
		return -ENODEV;
	}
	return 0;
}

static int parse_serials(struct kinect_src *k, const char *arg, char *err,
			 size_t errlen)
{
	const char *p = arg;

	while (*p) {
		const char *comma = strchr(p, ',');
		size_t n = comma ? (size_t)(comma - p) : strlen(p);

		if (n == 0 || n >= KINECT_SERIAL_LEN) {
			snprintf(err, errlen, "kinect:%s: serial '%.*s', expected"
				 " 1..%d characters", arg, (int)n, p,
				 KINECT_SERIAL_LEN - 1);
			return -EINVAL;
		}
		if (k->nsensors == KINECT_MAX_SENSORS) {
			snprintf(err, errlen, "kinect:%s: more than %d serials, "
				 "expected at most %d sensors per process", arg,
				 KINECT_MAX_SENSORS, KINECT_MAX_SENSORS);
			return -EINVAL;
		}
		memcpy(k->s[k->nsensors].serial, p, n);
		k->s[k->nsensors++].serial[n] = '\0';
		p += n + (comma ? 1 : 0);
		if (comma && !*p) {
			snprintf(err, errlen, "kinect:%s: empty serial after ','",
				 arg);
			return -EINVAL;
		}
	}
	return 0;
}


static int kinect_open(void **impl, const char *arg,
		       const struct source_options *opt, char *err,
		       size_t errlen)
{
	struct kinect_src *k;
	int rc;

	if (!arg || !*arg) {
		snprintf(err, errlen, "kinect: expected kinect:SERIAL[,SERIAL"
			 "...] or kinect:*");
		return -EINVAL;
	}
	k = calloc(1, sizeof(*k));
	if (!k)
		return -ENOMEM;
	pthread_mutex_init(&k->lock, NULL);
	k->epfd = -1;
	k->wake = -1;
	k->want_images = !opt || opt->want_images;
	k->period_us = 33333;
	if (strcmp(arg, "*") && (rc = parse_serials(k, arg, err, errlen)) < 0)
		goto fail;
	k->fake = dlsym(RTLD_DEFAULT, "freenect_list_device_attributes") == NULL;
	if (k->fake && !getenv("FAKENECT_PATH")) {
		snprintf(err, errlen, "kinect: libfreenect is fakenect but "
			 "FAKENECT_PATH is not set");
		rc = -EINVAL;
		goto fail;
	}
	/* The source's own context: fakenect's one, else only to list
	 * "*" at open (each sensor gets contexts of its own). */
	if (k->fake || !strcmp(arg, "*")) {
		if (freenect_init(&k->ctx, NULL) < 0 || !k->ctx) {
			snprintf(err, errlen, "kinect: freenect_init failed");
			k->ctx = NULL;
			rc = -EIO;
			goto fail;
		}
		ctx_register(k->ctx, k);
		freenect_set_log_callback(k->ctx, log_cb);
		freenect_set_log_level(k->ctx, FREENECT_LOG_WARNING);
		freenect_select_subdevices(k->ctx, FREENECT_DEVICE_CAMERA);
	}
	if (!strcmp(arg, "*") && (rc = list_all(k, err, errlen)) < 0)
		goto fail;
	if (k->ctx && !k->fake) {
		ctx_unregister(k->ctx);
		freenect_shutdown(k->ctx);
		k->ctx = NULL;
	}
	if (k->fake && k->nsensors > 1) {
		snprintf(err, errlen, "kinect:%s: fakenect plays one device, "
			 "expected one serial", arg);
		rc = -EINVAL;
		goto fail;
	}
	if ((rc = pick_modes(k, err, errlen)) < 0)
		goto fail;
	for (int i = 0; i < 2048; i++)
		k->raw2mm[i] = kinect_raw_to_mm((uint16_t)i);
	k->epfd = epoll_create1(EPOLL_CLOEXEC);
	if (k->epfd < 0) {
		snprintf(err, errlen, "kinect: epoll_create1: %s",
			 strerror(errno));
		rc = -errno;
		goto fail;
	}
	for (int i = 0; i < k->nsensors; i++) {
		struct sensor *s = &k->s[i];
		size_t n = strnlen(s->serial, sizeof(s->serial));

		s->src = k;
		s->camera = i;
		s->d_ready = s->v_ready = -1;	/* nothing captured yet */
		if (n >= sizeof(s->info.serial))
			n = sizeof(s->info.serial) - 1;
		memcpy(s->info.serial, s->serial, n);
		s->info.serial[n] = '\0';
		for (int b = 0; b < 2; b++) {
			s->depth[b] = malloc((size_t)W * H * 2);
			s->video[b] = malloc((size_t)W * H * 3);
			if (!s->depth[b] || !s->video[b]) {
				snprintf(err, errlen, "kinect: out of memory");
				rc = -ENOMEM;
				goto fail;
			}
		}
	}
	if (k->fake) {
		/* fakenect: the one recorded device, here and now, or not. */
		struct sensor *s = &k->s[0];

		s->ctx = k->ctx;
		rc = freenect_open_device_by_camera_serial(k->ctx, &s->dev,
							   s->serial);
		if (rc < 0 || !s->dev) {
			s->dev = NULL;
			snprintf(err, errlen, "kinect: camera 0: no Kinect with "
				 "serial '%s' (fakenect)", s->serial);
			rc = -ENODEV;
			goto fail;
		}
		if ((rc = sensor_setup(k, s, err, errlen)) < 0)
			goto fail;
		atomic_store(&s->state, S_READY);
		*impl = k;
		return 0;
	}
	/* Real hardware: every open, close and retry on the supervisor. */
	k->wake = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
	{
		char why[256];

		k->hotplug = usb_hotplug_open(NULL, why, sizeof(why));
		if (!k->hotplug)
			post_event(k, "usb hotplug: %s", why);
	}
	if (k->wake < 0 ||
	    pthread_create(&k->sup, NULL, supervise, k) != 0) {
		snprintf(err, errlen, "kinect: cannot start the supervisor "
			 "thread");
		rc = -EAGAIN;
		goto fail;
	}
	k->sup_running = 1;
	*impl = k;
	return 0;
fail:
	kinect_close(k);
	return rc;
}

static int kinect_ncameras(void *impl)
{
	return ((struct kinect_src *)impl)->nsensors;
}

static int64_t kinect_period(void *impl)
{
	return ((struct kinect_src *)impl)->period_us;
}

static int kinect_fd(void *impl)
{
	return ((struct kinect_src *)impl)->epfd;
}

static int open_now(const struct sensor *s)
{
	return atomic_load(&s->state) == S_OPEN;
}

static int ready(const struct kinect_src *k)
{
	for (int i = 0; i < k->nsensors; i++)
		if (open_now(&k->s[i]) && k->s[i].d_ready >= 0)
			return 1;
	return 0;
}

static int64_t kinect_next_due(void *impl)
{
	struct kinect_src *k = impl;

	/* fakenect paces inside process_events; real hardware: the fd, and
	 * a period's timeout for loss detection and handed-over sensors */
	if (k->fake || ready(k))
		return 0;
	return mono_us() + k->period_us;
}

/*
 * The frame thread's side of the handover: adopt what the supervisor
 * opened; give back what went silent (LOST_PERIODS without a frame).
 * Never blocks.
 */
static void handover(struct kinect_src *k, int64_t now)
{
	for (int i = 0; i < k->nsensors; i++) {
		struct sensor *s = &k->s[i];
		int st = atomic_load(&s->state);

		if (st == S_READY) {
			s->last_mono = now;
			if (s->adopted) {
				s->info.reopens++;
				set_err(k, "kinect: camera %d (%s) back", i,
					s->serial);
			}
			s->adopted = 1;
			s->info.open = 1;
			s->info.lost = 0;
			atomic_store(&s->state, S_OPEN);
		} else if (st == S_OPEN &&
			   now - s->last_mono > LOST_PERIODS * k->period_us) {
			s->info.lost = 1;
			set_err(k, "kinect: camera %d (%s) lost: no frame for "
				"%lld ms", i, s->serial,
				(long long)((now - s->last_mono) / 1000));
			if (k->fake)
				continue;	/* nothing to reopen */
			s->info.open = 0;
			s->d_ready = s->v_ready = -1;
			atomic_store(&s->state, S_LOST);
			wake(k);
		}
	}
}

/* Hand out sensor s's complete depth frame (+ colour if paired). */
static int give(struct kinect_src *k, struct sensor *s, struct frame_buf *out)
{
	const uint16_t *d = s->depth[s->d_ready];
	size_t pixels = (size_t)W * H;
	int colour = 0;

	memset(&out->f, 0, sizeof(out->f));
	out->f.utime = s->d_utime;
	out->f.sequence = s->seq++;
	out->f.camera = s->camera;
	out->f.k = kinect_v1_intrinsics(W, H);
	/* no skeleton (layout 0, memset above): the tracker fits one */
	out->f.face = FACE_UNKNOWN;
	if (k->want_images && out->depth_buf && out->depth_cap >= pixels) {
		if (k->registered) {
			memcpy(out->depth_buf, d, pixels * 2);
		} else {
			for (size_t i = 0; i < pixels; i++)
				out->depth_buf[i] = k->raw2mm[d[i] & 2047];
		}
		out->f.depth = out->depth_buf;
	}
	if (k->want_images && s->v_ready >= 0 &&
	    llabs(s->v_utime - s->d_utime) <= k->period_us / 2 &&
	    out->colour_buf && out->colour_cap >= pixels * 3) {
		memcpy(out->colour_buf, s->video[s->v_ready], pixels * 3);
		out->f.colour = out->colour_buf;
		s->v_ready = -1;
		colour = 1;
	}
	if (!colour)
		s->info.colourless++;
	s->d_ready = -1;
	s->info.frames++;
	return 1;
}

/* A depth frame goes out once its colour partner came or cannot come. */
static int can_give(const struct kinect_src *k, const struct sensor *s,
		    int64_t now)
{
	if (s->d_ready < 0)
		return 0;
	if (!k->want_images)
		return 1;
	if (s->v_ready >= 0 && s->v_utime >= s->d_utime - k->period_us / 2)
		return 1;
	return now - s->d_arrival > k->period_us / 2;
}


static int kinect_read(void *impl, struct frame_buf *out)
{
	struct kinect_src *k = impl;
	struct timeval tv = { 0, 0 };
	int64_t now;
	int rc = 0;

	if (k->ended)
		return -ENODATA;
	handover(k, mono_us());
	if (k->fake) {
		rc = freenect_process_events_timeout(k->ctx, &tv);
	} else {
		for (int i = 0; i < k->nsensors; i++) {
			int r;

			if (!open_now(&k->s[i]))
				continue;
			r = freenect_process_events_timeout(k->s[i].ctx, &tv);
			if (r < 0)
				rc = r;
		}
	}
	if (rc < 0) {
		k->errors++;
		if (k->fake && !ready(k)) {	/* the recording ended */
			k->ended = 1;
			return -ENODATA;
		}
		set_err(k, "kinect: freenect_process_events: %d (%s)", rc,
			libusb_strerror(rc));
	} else {
		k->errors = 0;
	}
	now = mono_us();
	handover(k, now);
	for (int n = 0; n < k->nsensors; n++) {
		struct sensor *s = &k->s[(k->next + n) % k->nsensors];

		if (open_now(s) && can_give(k, s, now)) {
			k->next = (s->camera + 1) % k->nsensors;
			return give(k, s, out);
		}
	}
	return 0;
}

static int64_t kinect_malformed(void *impl)
{
	return 0;
}

/* A copy of the error text: the supervisor may be writing the original. */
static const char *kinect_error(void *impl)
{
	struct kinect_src *k = impl;

	pthread_mutex_lock(&k->lock);
	memcpy(k->err_out, k->err, sizeof(k->err_out));
	pthread_mutex_unlock(&k->lock);
	return k->err_out;
}

/* A Kinect was plugged in (the caller's hotplug): look again now. */
static void kinect_device_arrived(void *impl)
{
	struct kinect_src *k = impl;

	atomic_store(&k->arrived, 1);
	wake(k);
}

static int kinect_camera_status(void *impl, int camera,
				struct source_camera_status *out)
{
	struct kinect_src *k = impl;
	const struct sensor *s;

	if (camera < 0 || camera >= k->nsensors)
		return 0;
	s = &k->s[camera];
	if (!open_now(s))
		snprintf(out->error, sizeof(out->error), "Kinect %s %s; %lld "
			 "opens by serial found no device", s->serial,
			 s->adopted ? "lost" : "not found",
			 (long long)atomic_load(&s->attempts));
	return 0;
}

/* The supervisor's news, oldest first. */
static int kinect_next_event(void *impl, char *buf, size_t len)
{
	struct kinect_src *k = impl;
	int got = 0;

	pthread_mutex_lock(&k->lock);
	if (k->ev_n) {
		snprintf(buf, len, "%s", k->ev[k->ev_head]);
		k->ev_head = (k->ev_head + 1) % EVENTS;
		k->ev_n--;
		got = 1;
	}
	pthread_mutex_unlock(&k->lock);
	return got;
}

int kinect_info(void *impl, int camera, struct kinect_info *out)
{
	struct kinect_src *k = impl;
	struct sensor *s;

	if (camera < 0 || camera >= k->nsensors)
		return -EINVAL;
	s = &k->s[camera];
	*out = s->info;
	out->attempts = atomic_load(&s->attempts);
	out->registered = k->registered;
	out->drift_ppm = (s->dmap.slope - 1.0) * 1e6;
	out->offset_us = s->dmap.offset;
	return 0;
}


static const char *kinect_notice(void *impl)
{
	return kinect_no_skeleton_reason();
}

const struct source_ops kinect_source_ops = {
	.scheme = "kinect",
	.open = kinect_open,
	.close = kinect_close,
	.ncameras = kinect_ncameras,
	.period_us = kinect_period,
	.fd = kinect_fd,
	.next_due = kinect_next_due,
	.read = kinect_read,
	.malformed = kinect_malformed,
	.error = kinect_error,
	.camera_status = kinect_camera_status,
	.device_arrived = kinect_device_arrived,
	.notice = kinect_notice,
	.next_event = kinect_next_event,
};
