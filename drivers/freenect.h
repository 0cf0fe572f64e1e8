/*
 * freenect.h - the "kinect" source: Kinect v1 sensors through libfreenect.
 *
 * URL form:  kinect:SERIAL[,SERIAL...]   (camera i = the i-th serial)
 *            kinect:*                    (every sensor found, in bus order)
 * Up to KINECT_MAX_SENSORS sensors in one process, each on a libfreenect
 * and a libusb context of its own, opened, closed and retried by the
 * source's supervisor thread, which also watches libusb hotplug
 * (usb_hotplug.h): read() never blocks on USB (freenect.c says how the two
 * threads hand a sensor over). Each sensor streams depth in millimetres
 * registered to colour (FREENECT_DEPTH_REGISTERED) and RGB 640x480 at
 * 30 fps into buffers the source owns and registers once
 * (freenect_set_depth_buffer/_video_buffer, two of each so a frame waiting
 * for its partner is never overwritten). read() runs
 * freenect_process_events_timeout() with a zero timeout: it never blocks on
 * real hardware; fd() is an epoll fd over libusb's pollfds for the loop.
 *
 * Time: the sensor stamps each frame with a 32-bit counter of its own
 * (KINECT_TICKS_PER_US ticks per µs). The source unwraps it and maps it to
 * host time as host = slope * device + offset. Arrival times carry USB and
 * scheduling delay (milliseconds of it on a busy host), so both come from
 * the lower envelope: the least-delayed frame of each block of
 * KINECT_TS_BLOCK frames is kept (KINECT_TS_BLOCKS blocks, about a minute)
 * and the slope is the least-squares fit through those (clamped to
 * 1 +- 1000 ppm: a crystal, not a jump); the offset is the least
 * host - slope * device over the last KINECT_TS_WINDOW frames
 * (drivers/clock_offset.h). Capture time is that minus nothing more: the sensor's
 * own exposure-to-USB latency (~90 ms end to end, docs/facts.md) is not
 * measurable here and is left to the rig's clock offsets.
 *
 * Skeletons: none. Kinect v1 has no skeleton tracker on Linux (the Kinect
 * SDK is Windows-only; NiTE2 is not packaged). Frames carry no skeleton
 * (skel.layout 0); the daemon's tracker ([tracker], daemon/tracking.h) fits
 * one to the depth. kinect_no_skeleton_reason() says why in words the
 * daemon prints at start-up. docs/sensors.md.
 *
 * Loss and return: a sensor with no frame for 3 periods is marked lost
 * (error() names it); while lost the supervisor closes it and tries to
 * reopen it by serial once a second (and at once when libusb hotplug reports a
 * Kinect arriving), so a replugged sensor rejoins within a few seconds. A
 * driver fault never ends the stream: read() returns 0 and error() says
 * what happened. libfreenect's log goes to error(), never to a terminal.
 *
 * fakenect (libfreenect-bin's recording player, LD_LIBRARY_PATH with
 * FAKENECT_PATH set) plays one device, only as 11-bit raw depth: the source
 * finds no REGISTERED mode there and converts raw disparity to millimetres
 * itself (kinect_raw_to_mm(), unregistered); kinect_info() reports which.
 * The end of a fakenect recording ends the stream (-ENODATA).
 *
 * Memory: all buffers allocated at open. The caller's one thread, plus the
 * supervisor the source starts and joins (not with fakenect).
 */
#ifndef MOCAP_FREENECT_H
#define MOCAP_FREENECT_H

#include <stddef.h>
#include <stdint.h>

#include "clock_offset.h"
#include "source.h"

#ifdef __cplusplus
extern "C" {
#endif

#define KINECT_MAX_SENSORS 4
#define KINECT_SERIAL_LEN 32
#define KINECT_TICKS_PER_US 60	/* the sensor's frame counter: 60 MHz */
#define KINECT_TS_WINDOW CLOCK_OFFSET_WINDOW
#define KINECT_TS_BLOCK 30
#define KINECT_TS_BLOCKS 64

/* What a camera of the kinect source is doing, for status. */
struct kinect_info {
	char serial[KINECT_SERIAL_LEN];
	int open;		/* 1: device open and streaming */
	int lost;		/* 1: no frame for 3 periods */
	int registered;		/* 1: depth registered to colour by the lib */
	int64_t frames;		/* frames handed out */
	int64_t colourless;	/* frames handed out without a colour partner */
	int64_t reopens;	/* successful reopens after a loss */
	int64_t attempts;	/* opens by serial that found no device */
	double drift_ppm;	/* sensor clock vs host clock */
	int64_t offset_us;	/* host = slope * device + offset */
};

extern const struct source_ops kinect_source_ops;

/* Why frames of this source have no skeleton. Static text; never fails. */
const char *kinect_no_skeleton_reason(void);

/* impl: the object kinect_source_ops receive. 0 or -EINVAL. */
int kinect_info(void *impl, int camera, struct kinect_info *out);

/*
 * Kinect v1 raw 11-bit disparity to millimetres (0 = no reading), the
 * published fit z = 0.1236 m * tan(raw / 2842.5 + 1.1863) that libfreenect's
 * own examples use; raw >= 2047 (no reading) and values outside 0.3..10 m
 * give 0. Never fails.
 */
uint16_t kinect_raw_to_mm(uint16_t raw);

/*
 * The device-to-host timestamp map on its own, for tests: feed (device
 * counter, host arrival µs) pairs, get capture times on the host clock.
 */
struct kinect_tsmap {
	struct clock_offset win;	/* the last KINECT_TS_WINDOW frames */
	int64_t bdev[KINECT_TS_BLOCKS], bhost[KINECT_TS_BLOCKS];
	int nb, bhead, inblock;
	int64_t cur_dev, cur_host;	/* least-delayed sample of the block */
	uint32_t last_raw;
	int64_t ext;		/* unwrapped counter */
	double slope;
	int64_t offset;
};
void kinect_tsmap_init(struct kinect_tsmap *m);
/* Add a sample, return the frame's capture time on the host clock. */
int64_t kinect_tsmap_add(struct kinect_tsmap *m, uint32_t raw,
			 int64_t host_us);

#ifdef __cplusplus
}
#endif

#endif /* MOCAP_FREENECT_H */
