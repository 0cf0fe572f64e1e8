/*
 * fake_freenect.c - an LD_PRELOAD stand-in for libfreenect with several
 * Kinects, for tests on a machine without a USB bus (fakenect plays one
 * recorded device). It implements what drivers/freenect.c calls; each open
 * device streams 640x480 depth and RGB at 30 fps from
 * freenect_process_events_timeout() on its context, frames stamped with a
 * 60 MHz device counter, depth pixel (0,0) the frame number.
 *
 * Environment:
 *   FAKE_FREENECT_SERIALS  the devices plugged in, "A,B,C"
 *   FAKE_FREENECT_SILENT   "B:1000": device B stops streaming 1000 ms
 *                          after its first open (pulled out: the handle
 *                          is dead), until it is closed and opened again
 *   FAKE_FREENECT_STALL    "B:2000": every open of B but the first sleeps
 *                          2000 ms in freenect_open_device_by_camera_serial
 *                          (a slow USB enumeration), then succeeds
 * Counters for the test, found with dlsym(): fake_freenect_opens(serial).
 * Thread-safe where libfreenect is used from two threads (one context per
 * thread): a mutex guards the device table.
 */
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <libfreenect.h>

#define MAXDEV 8

struct _freenect_context {
	int used;
};

struct _freenect_device {
	freenect_context *ctx;
	int slot;
	void *user;
	void *dbuf, *vbuf;
	freenect_depth_cb dcb;
	freenect_video_cb vcb;
	int depth_on, video_on;
	int64_t opened, next, frame;
	int64_t silent_at;	/* mono µs from which it sends nothing, 0 */
};

static struct {
	pthread_mutex_t lock;
	char serial[MAXDEV][32];
	int n, parsed;
	int opens[MAXDEV];
	freenect_device *dev[MAXDEV];
} g = { .lock = PTHREAD_MUTEX_INITIALIZER };

int fake_freenect_opens(const char *serial);

static int64_t now_us(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static void parse(void)
{
	const char *s = getenv("FAKE_FREENECT_SERIALS");

	if (g.parsed)
		return;
	g.parsed = 1;
	while (s && *s && g.n < MAXDEV) {
		size_t n = strcspn(s, ",");

		if (n && n < sizeof(g.serial[0])) {
			memcpy(g.serial[g.n], s, n);
			g.serial[g.n++][n] = '\0';
		}
		s += n + (s[n] == ',');
	}
}

/* The ms of an env rule "SERIAL:MS" for serial, or -1. */
static long rule(const char *env, const char *serial)
{
	const char *s = getenv(env);
	size_t n = strlen(serial);

	if (s && !strncmp(s, serial, n) && s[n] == ':')
		return strtol(s + n + 1, NULL, 10);
	return -1;
}

int fake_freenect_opens(const char *serial)
{
	int r = 0;

	pthread_mutex_lock(&g.lock);
	parse();
	for (int i = 0; i < g.n; i++)
		if (!strcmp(g.serial[i], serial))
			r = g.opens[i];
	pthread_mutex_unlock(&g.lock);
	return r;
}

int freenect_init(freenect_context **ctx, freenect_usb_context *usb)
{
	*ctx = calloc(1, sizeof(**ctx));
	return *ctx ? 0 : -1;
}

int freenect_shutdown(freenect_context *ctx)
{
	free(ctx);
	return 0;
}

void freenect_set_log_level(freenect_context *ctx, freenect_loglevel level)
{
}

void freenect_set_log_callback(freenect_context *ctx, freenect_log_cb cb)
{
}

void freenect_select_subdevices(freenect_context *ctx,
				freenect_device_flags subdevs)
{
}

int freenect_num_devices(freenect_context *ctx)
{
	pthread_mutex_lock(&g.lock);
	parse();
	pthread_mutex_unlock(&g.lock);
	return g.n;
}

int freenect_list_device_attributes(freenect_context *ctx,
				    struct freenect_device_attributes **list)
{
	struct freenect_device_attributes *head = NULL;

	pthread_mutex_lock(&g.lock);
	parse();
	for (int i = g.n - 1; i >= 0; i--) {
		struct freenect_device_attributes *a = calloc(1, sizeof(*a));

		a->camera_serial = g.serial[i];
		a->next = head;
		head = a;
	}
	pthread_mutex_unlock(&g.lock);
	*list = head;
	return g.n;
}

void freenect_free_device_attributes(struct freenect_device_attributes *a)
{
	while (a) {
		struct freenect_device_attributes *n = a->next;

		free(a);
		a = n;
	}
}

int freenect_open_device_by_camera_serial(freenect_context *ctx,
					  freenect_device **dev,
					  const char *serial)
{
	int slot = -1, opens = 0;
	long silent, stall;

	pthread_mutex_lock(&g.lock);
	parse();
	for (int i = 0; i < g.n; i++)
		if (!strcmp(g.serial[i], serial) && !g.dev[i])
			slot = i;
	if (slot >= 0)
		opens = g.opens[slot]++;
	pthread_mutex_unlock(&g.lock);
	*dev = NULL;
	if (slot < 0)
		return -1;
	stall = rule("FAKE_FREENECT_STALL", serial);
	if (opens > 0 && stall > 0)
		usleep((useconds_t)stall * 1000);
	*dev = calloc(1, sizeof(**dev));
	(*dev)->ctx = ctx;
	(*dev)->slot = slot;
	(*dev)->opened = now_us();
	silent = rule("FAKE_FREENECT_SILENT", serial);
	if (opens == 0 && silent >= 0)
		(*dev)->silent_at = (*dev)->opened + silent * 1000;
	pthread_mutex_lock(&g.lock);
	g.dev[slot] = *dev;
	pthread_mutex_unlock(&g.lock);
	return 0;
}

int freenect_close_device(freenect_device *dev)
{
	pthread_mutex_lock(&g.lock);
	if (g.dev[dev->slot] == dev)
		g.dev[dev->slot] = NULL;
	pthread_mutex_unlock(&g.lock);
	free(dev);
	return 0;
}

void freenect_set_user(freenect_device *dev, void *user)
{
	dev->user = user;
}

void *freenect_get_user(freenect_device *dev)
{
	return dev->user;
}

static freenect_frame_mode mode(int depth, int fmt)
{
	freenect_frame_mode m;

	memset(&m, 0, sizeof(m));
	m.resolution = FREENECT_RESOLUTION_MEDIUM;
	if (depth)
		m.depth_format = (freenect_depth_format)fmt;
	else
		m.video_format = (freenect_video_format)fmt;
	m.width = 640;
	m.height = 480;
	m.data_bits_per_pixel = depth ? 16 : 24;
	m.bytes = 640 * 480 * (depth ? 2 : 3);
	m.framerate = 30;
	m.is_valid = 1;
	return m;
}

int freenect_get_depth_mode_count(void)
{
	return 2;
}

freenect_frame_mode freenect_get_depth_mode(int i)
{
	return mode(1, i == 0 ? FREENECT_DEPTH_REGISTERED : FREENECT_DEPTH_11BIT);
}

int freenect_get_video_mode_count(void)
{
	return 1;
}

freenect_frame_mode freenect_get_video_mode(int i)
{
	return mode(0, FREENECT_VIDEO_RGB);
}

int freenect_set_depth_mode(freenect_device *dev, const freenect_frame_mode m)
{
	return 0;
}

int freenect_set_video_mode(freenect_device *dev, freenect_frame_mode m)
{
	return 0;
}

int freenect_set_depth_buffer(freenect_device *dev, void *buf)
{
	dev->dbuf = buf;
	return 0;
}

int freenect_set_video_buffer(freenect_device *dev, void *buf)
{
	dev->vbuf = buf;
	return 0;
}

void freenect_set_depth_callback(freenect_device *dev, freenect_depth_cb cb)
{
	dev->dcb = cb;
}

void freenect_set_video_callback(freenect_device *dev, freenect_video_cb cb)
{
	dev->vcb = cb;
}

int freenect_start_depth(freenect_device *dev)
{
	dev->depth_on = 1;
	dev->next = now_us() + 33333;
	return 0;
}

int freenect_start_video(freenect_device *dev)
{
	dev->video_on = 1;
	return 0;
}

int freenect_stop_depth(freenect_device *dev)
{
	dev->depth_on = 0;
	return 0;
}

int freenect_stop_video(freenect_device *dev)
{
	dev->video_on = 0;
	return 0;
}

/* Every device of ctx whose next frame is due: depth, then colour. */
int freenect_process_events_timeout(freenect_context *ctx,
				    struct timeval *timeout)
{
	int64_t now = now_us();

	for (int i = 0; i < MAXDEV; i++) {
		freenect_device *d;

		/* a device of another context may be closed meanwhile: only
		 * ours are looked at outside the lock */
		pthread_mutex_lock(&g.lock);
		d = g.dev[i] && g.dev[i]->ctx == ctx ? g.dev[i] : NULL;
		pthread_mutex_unlock(&g.lock);
		if (!d || !d->depth_on)
			continue;
		while (now >= d->next) {
			uint32_t ts = (uint32_t)(d->next * 60);

			d->next += 33333;
			if (d->silent_at && d->next >= d->silent_at)
				continue;
			d->frame++;
			if (d->dbuf) {
				((uint16_t *)d->dbuf)[0] = (uint16_t)d->frame;
				if (d->dcb)
					d->dcb(d, d->dbuf, ts);
			}
			if (d->video_on && d->vbuf && d->vcb)
				d->vcb(d, d->vbuf, ts);
		}
	}
	return 0;
}
