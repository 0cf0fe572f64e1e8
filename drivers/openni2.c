/*
 * openni2.c - OpenNI2 devices and .oni recordings (openni2.h).
 */
#include "openni2.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <time.h>
#include <unistd.h>

#include "clock.h"
#include "clock_offset.h"

/* OniCTypes.h declares handles the C++ way ("_OniDevice*"): name them. */
typedef struct _OniDevice _OniDevice;
typedef struct _OniStream _OniStream;
typedef struct _OniRecorder _OniRecorder;
#include <OniCAPI.h>

#define LOST_PERIODS 3

struct stream {
	OniStreamHandle h;
	OniCallbackHandle cb;
	OniVideoMode mode;
	int have;		/* a complete frame is in buf */
	int64_t utime;
	struct clock_offset off;	/* device time -> host, min filter */
};

struct oni_src {
	OniDeviceHandle dev;
	int playback;
	int registered;
	int evfd;
	int want_images;
	struct stream depth, colour;
	int has_colour;
	struct intrinsics k;
	uint16_t *dbuf;
	uint8_t *cbuf;
	int64_t period_us, opened_mono, last_mono, seq, frames;
	int inited, ended;
	char uri[256];
	char err[512];
};

/* On OpenNI2's thread: only wake the loop. */
static void ONI_CALLBACK_TYPE on_frame(OniStreamHandle s, void *cookie)
{
	struct oni_src *o = cookie;
	uint64_t one = 1;

	if (write(o->evfd, &one, sizeof(one)) < 0) {
		/* the counter is saturated: the loop is awake anyway */
	}
}

static int64_t map_time(struct stream *s, int64_t dev_us, int64_t host)
{
	clock_offset_add(&s->off, dev_us, host);
	return clock_offset_to_host(&s->off, 1.0, 0, dev_us);
}

static void stream_close(struct stream *s)
{
	if (!s->h)
		return;
	/* Stop the stream before dropping its callback: OpenNI2's reader
	 * thread may be inside the callback, which uses our object. The
	 * stream itself is not destroyed (see oni_close()). */
	oniStreamStop(s->h);
	if (s->cb)
		oniStreamUnregisterNewFrameCallback(s->h, s->cb);
	s->h = NULL;
}

static void oni_close(void *impl)
{
	struct oni_src *o = impl;

	if (!o)
		return;
	stream_close(&o->colour);
	stream_close(&o->depth);
	/* Neither oniStreamDestroy(), oniDeviceClose() nor oniShutdown():
	 * in OpenNI2 2.2 the Dummy and OniFile drivers' threads outlive them
	 * and segfault in freed memory (about one close in five here, in
	 * libOniFile's reader thread and the Dummy's generator). Stopped,
	 * with no callback left, the handles cost a few kilobytes until the
	 * process exits; a source is closed once, at exit. */
	if (o->evfd >= 0)
		close(o->evfd);
	free(o->dbuf);
	free(o->cbuf);
	free(o);
}

/* Prefer 640x480@30 in one of the wanted formats, else keep the mode. */
static int choose_mode(struct stream *s, OniSensorType type,
		       OniPixelFormat f1, OniPixelFormat f2)
{
	const OniSensorInfo *si = oniStreamGetSensorInfo(s->h);
	int size = sizeof(s->mode), best = -1;

	if (oniStreamGetProperty(s->h, ONI_STREAM_PROPERTY_VIDEO_MODE, &s->mode,
				 &size) != ONI_STATUS_OK)
		return -EIO;
	for (int i = 0; si && i < si->numSupportedVideoModes; i++) {
		const OniVideoMode *m = &si->pSupportedVideoModes[i];

		if ((m->pixelFormat == f1 || m->pixelFormat == f2) &&
		    m->resolutionX == 640 && m->resolutionY == 480 &&
		    m->fps == 30)
			best = i;
	}
	if (best >= 0 &&
	    oniStreamSetProperty(s->h, ONI_STREAM_PROPERTY_VIDEO_MODE,
				 &si->pSupportedVideoModes[best],
				 sizeof(OniVideoMode)) == ONI_STATUS_OK)
		s->mode = si->pSupportedVideoModes[best];
	if (s->mode.pixelFormat != f1 && s->mode.pixelFormat != f2)
		return -ENOTSUP;
	if (s->mode.resolutionX < 1 || s->mode.resolutionX > MOCAP_MAX_WIDTH ||
	    s->mode.resolutionY < 1 || s->mode.resolutionY > MOCAP_MAX_HEIGHT)
		return -ENOTSUP;
	return 0;
}

static int oni_open(void **impl, const char *arg,
		    const struct source_options *opt, char *err, size_t errlen)
{
	struct oni_src *o;
	size_t n = arg ? strlen(arg) : 0;
	float hfov = 0, vfov = 0;
	int size, rc = -EIO;

	if (!n || n >= sizeof(o->uri)) {
		snprintf(err, errlen, "openni2: expected openni2:URI (a device "
			 "URI or a .oni file)");
		return -EINVAL;
	}
	o = calloc(1, sizeof(*o));
	if (!o)
		return -ENOMEM;
	snprintf(o->uri, sizeof(o->uri), "%s", arg);
	o->want_images = !opt || opt->want_images;
	o->playback = n > 4 && !strcmp(arg + n - 4, ".oni");
	o->evfd = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
	if (o->evfd < 0) {
		snprintf(err, errlen, "openni2: eventfd: %s", strerror(errno));
		goto fail;
	}
	if (o->playback && access(arg, R_OK) != 0) {
		snprintf(err, errlen, "openni2:%s: %s", arg, strerror(errno));
		rc = -ENOENT;
		goto fail;
	}
	if (oniInitialize(ONI_API_VERSION) != ONI_STATUS_OK) {
		snprintf(err, errlen, "openni2: oniInitialize: %s",
			 oniGetExtendedError());
		goto fail;
	}
	o->inited = 1;
	if (oniDeviceOpen(arg, &o->dev) != ONI_STATUS_OK) {
		snprintf(err, errlen, "openni2:%s: cannot open (%s); expected "
			 "a URI OpenNI2 lists or a readable .oni", arg,
			 oniGetExtendedError());
		o->dev = NULL;
		rc = -ENODEV;
		goto fail;
	}
	if (o->playback) {	/* never seek, so never repeat */
		OniBool off = 0;

		oniDeviceSetProperty(o->dev,
				     ONI_DEVICE_PROPERTY_PLAYBACK_REPEAT_ENABLED,
				     &off, sizeof(off));
	}
	if (oniDeviceCreateStream(o->dev, ONI_SENSOR_DEPTH, &o->depth.h) !=
	    ONI_STATUS_OK) {
		snprintf(err, errlen, "openni2:%s: no depth stream (%s)", arg,
			 oniGetExtendedError());
		o->depth.h = NULL;
		goto fail;
	}
	if (choose_mode(&o->depth, ONI_SENSOR_DEPTH, ONI_PIXEL_FORMAT_DEPTH_1_MM,
			ONI_PIXEL_FORMAT_DEPTH_100_UM) < 0) {
		snprintf(err, errlen, "openni2:%s: depth mode %dx%d format %d, "
			 "expected millimetres (DEPTH_1_MM/100_UM) up to "
			 "640x480", arg, o->depth.mode.resolutionX,
			 o->depth.mode.resolutionY, o->depth.mode.pixelFormat);
		rc = -ENOTSUP;
		goto fail;
	}
	if (o->want_images && oniDeviceGetSensorInfo(o->dev, ONI_SENSOR_COLOR) &&
	    oniDeviceCreateStream(o->dev, ONI_SENSOR_COLOR, &o->colour.h) ==
		    ONI_STATUS_OK) {
		if (choose_mode(&o->colour, ONI_SENSOR_COLOR,
				ONI_PIXEL_FORMAT_RGB888,
				ONI_PIXEL_FORMAT_RGB888) == 0 &&
		    o->colour.mode.resolutionX == o->depth.mode.resolutionX &&
		    o->colour.mode.resolutionY == o->depth.mode.resolutionY)
			o->has_colour = 1;
		else
			stream_close(&o->colour);
	} else {
		o->colour.h = NULL;
	}
	if (o->has_colour &&
	    oniDeviceIsImageRegistrationModeSupported(
		    o->dev, ONI_IMAGE_REGISTRATION_DEPTH_TO_COLOR)) {
		OniImageRegistrationMode m = ONI_IMAGE_REGISTRATION_DEPTH_TO_COLOR;

		o->registered = oniDeviceSetProperty(
			o->dev, ONI_DEVICE_PROPERTY_IMAGE_REGISTRATION, &m,
			sizeof(m)) == ONI_STATUS_OK;
	}
	if (o->has_colour)
		oniDeviceEnableDepthColorSync(o->dev);
	o->k = kinect_v1_intrinsics(o->depth.mode.resolutionX,
				    o->depth.mode.resolutionY);
	size = sizeof(hfov);
	if (oniStreamGetProperty(o->depth.h, ONI_STREAM_PROPERTY_HORIZONTAL_FOV,
				 &hfov, &size) == ONI_STATUS_OK && hfov > 0.1f &&
	    hfov < 3.0f)
		o->k.fx = (float)o->k.width * 0.5f / tanf(hfov * 0.5f);
	size = sizeof(vfov);
	if (oniStreamGetProperty(o->depth.h, ONI_STREAM_PROPERTY_VERTICAL_FOV,
				 &vfov, &size) == ONI_STATUS_OK && vfov > 0.1f &&
	    vfov < 3.0f)
		o->k.fy = (float)o->k.height * 0.5f / tanf(vfov * 0.5f);
	o->period_us = o->depth.mode.fps > 0 ? 1000000 / o->depth.mode.fps
					     : 33333;
	o->dbuf = malloc((size_t)o->k.width * (size_t)o->k.height * 2);
	o->cbuf = malloc((size_t)o->k.width * (size_t)o->k.height * 3);
	if (!o->dbuf || !o->cbuf) {
		snprintf(err, errlen, "openni2: out of memory");
		rc = -ENOMEM;
		goto fail;
	}
	struct stream *ss[2] = { &o->depth, &o->colour };
	for (int i = 0; i < 1 + o->has_colour; i++) {
		if (oniStreamRegisterNewFrameCallback(ss[i]->h, on_frame, o,
						      &ss[i]->cb) != ONI_STATUS_OK)
			ss[i]->cb = NULL;
		if (oniStreamStart(ss[i]->h) != ONI_STATUS_OK) {
			snprintf(err, errlen, "openni2:%s: cannot start the %s "
				 "stream (%s)", arg, i ? "colour" : "depth",
				 oniGetExtendedError());
			goto fail;
		}
	}
	o->opened_mono = o->last_mono = mono_us();
	*impl = o;
	return 0;
fail:
	oni_close(o);
	return rc;
}

static int oni_ncameras(void *impl)
{
	return 1;
}

static int64_t oni_period(void *impl)
{
	return ((struct oni_src *)impl)->period_us;
}

static int oni_fd(void *impl)
{
	return ((struct oni_src *)impl)->evfd;
}

static int64_t oni_next_due(void *impl)
{
	struct oni_src *o = impl;

	/* the eventfd, plus a period's timeout for loss and end detection */
	return o->depth.have ? 0 : mono_us() + o->period_us;
}

/* Read what a stream has ready into our buffer (0 none, 1 frame). */
static int take(struct oni_src *o, struct stream *s, int colour)
{
	OniFrame *f;
	int idx;
	size_t pixels = (size_t)o->k.width * (size_t)o->k.height;

	if (oniWaitForAnyStream(&s->h, 1, &idx, 0) != ONI_STATUS_OK)
		return 0;
	if (oniStreamReadFrame(s->h, &f) != ONI_STATUS_OK)
		return 0;
	if (f->width != o->k.width || f->height != o->k.height ||
	    (size_t)f->dataSize < pixels * (colour ? 3 : 2)) {
		snprintf(o->err, sizeof(o->err), "openni2:%s: frame %dx%d of %d "
			 "bytes, expected %dx%d", o->uri, f->width, f->height,
			 f->dataSize, o->k.width, o->k.height);
		oniFrameRelease(f);
		return 0;
	}
	if (colour) {
		memcpy(o->cbuf, f->data, pixels * 3);
	} else if (f->videoMode.pixelFormat == ONI_PIXEL_FORMAT_DEPTH_100_UM) {
		const uint16_t *d = f->data;

		for (size_t i = 0; i < pixels; i++)
			o->dbuf[i] = (uint16_t)((d[i] + 5) / 10);
	} else {
		memcpy(o->dbuf, f->data, pixels * 2);
	}
	s->utime = map_time(s, (int64_t)f->timestamp, real_us());
	s->have = 1;
	oniFrameRelease(f);
	return 1;
}

static int oni_read(void *impl, struct frame_buf *out)
{
	struct oni_src *o = impl;
	uint64_t cnt;
	int64_t now = mono_us();
	size_t pixels = (size_t)o->k.width * (size_t)o->k.height;

	if (o->ended)
		return -ENODATA;
	if (read(o->evfd, &cnt, sizeof(cnt)) < 0) {
		/* nothing signalled: still look, a callback may be missing */
	}
	if (o->has_colour)
		take(o, &o->colour, 1);
	if (!o->depth.have && !take(o, &o->depth, 0)) {
		int64_t quiet = now - o->last_mono;

		if (o->playback && !o->frames &&
		    now - o->opened_mono > OPENNI2_FIRST_FRAME_MS * 1000) {
			snprintf(o->err, sizeof(o->err), "openni2:%s: no frame "
				 "in %d ms: OniFile played no frame (a .oni "
				 "recorded from OpenNI2's Dummy device lacks "
				 "the cropping property the player needs)",
				 o->uri, OPENNI2_FIRST_FRAME_MS);
			o->ended = 1;
			return -ENODATA;
		}
		if (o->playback && o->frames &&
		    quiet > 10 * o->period_us + 500000) {
			o->err[0] = '\0';
			o->ended = 1;	/* the recording ended */
			return -ENODATA;
		}
		if (!o->playback && quiet > LOST_PERIODS * o->period_us)
			snprintf(o->err, sizeof(o->err), "openni2:%s: lost: no "
				 "frame for %lld ms", o->uri,
				 (long long)(quiet / 1000));
		return 0;
	}
	memset(&out->f, 0, sizeof(out->f));
	out->f.utime = o->depth.utime;
	out->f.sequence = o->seq++;
	out->f.camera = 0;
	out->f.k = o->k;
	/* no skeleton (layout 0, memset above): the tracker fits one */
	out->f.face = FACE_UNKNOWN;
	if (o->want_images && out->depth_buf && out->depth_cap >= pixels) {
		memcpy(out->depth_buf, o->dbuf, pixels * 2);
		out->f.depth = out->depth_buf;
	}
	if (o->has_colour && o->colour.have &&
	    llabs(o->colour.utime - o->depth.utime) <= o->period_us / 2 &&
	    out->colour_buf && out->colour_cap >= pixels * 3) {
		memcpy(out->colour_buf, o->cbuf, pixels * 3);
		out->f.colour = out->colour_buf;
		o->colour.have = 0;
	}
	o->depth.have = 0;
	o->last_mono = now;
	o->frames++;
	if (!o->playback && o->err[0])
		o->err[0] = '\0';	/* it is back */
	return 1;
}

static int64_t oni_malformed(void *impl)
{
	return 0;
}

static const char *oni_error(void *impl)
{
	return ((struct oni_src *)impl)->err;
}

int openni2_registered(void *impl)
{
	return ((struct oni_src *)impl)->registered;
}

int64_t openni2_frames(void *impl)
{
	return ((struct oni_src *)impl)->frames;
}

/* Why its frames carry no skeleton: this source's reason, not
 * libfreenect's. */
static const char *oni_notice(void *impl)
{
	return "OpenNI2 gives depth and colour only: its frames bring no "
	       "skeleton (its skeleton tracker, NiTE2, is closed, not "
	       "packaged, and this build has no NiTE2 support)";
}

const struct source_ops openni2_source_ops = {
	.scheme = "openni2",
	.open = oni_open,
	.close = oni_close,
	.ncameras = oni_ncameras,
	.period_us = oni_period,
	.fd = oni_fd,
	.next_due = oni_next_due,
	.read = oni_read,
	.malformed = oni_malformed,
	.error = oni_error,
	.notice = oni_notice,
};
