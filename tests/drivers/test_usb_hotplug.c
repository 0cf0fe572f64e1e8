/*
 * test_usb_hotplug.c - drivers/usb_hotplug.c with the real libusb.
 *
 * This kernel has no USB bus, so no Kinect can arrive: the test checks the
 * real calls up to that boundary (context, hotplug capability, the two
 * callbacks registered with ENUMERATE finding nothing, pollfds exposed and
 * merged into one epoll fd, event handling that does not block, clean
 * teardown, also on a caller's context) and drives the event queue through
 * usb_hotplug_push(), the function the libusb callback uses.
 */
#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <sys/epoll.h>
#include <time.h>

#include <libusb.h>

#include "drivers/clock.h"
#include "drivers/usb_hotplug.h"
#include "tests/harness.h"

static struct usb_hotplug_event ev(int arrived, uint8_t bus, uint8_t port,
				   const char *serial)
{
	struct usb_hotplug_event e;

	memset(&e, 0, sizeof(e));
	e.arrived = arrived;
	e.vid = KINECT_VID;
	e.pid = KINECT_V1_CAMERA_PID;
	e.bus = bus;
	e.address = (uint8_t)(port + 10);
	e.ports[0] = 1;
	e.ports[1] = port;
	e.nports = 2;
	snprintf(e.serial, sizeof(e.serial), "%s", serial);
	return e;
}

int main(void)
{
	struct usb_hotplug *h;
	struct usb_hotplug_event e;
	struct pollfd fds[8];
	libusb_context *ctx;
	char err[256];
	int n, rc, ok;
	int64_t t0;

	CHECK(libusb_has_capability(LIBUSB_CAP_HAS_HOTPLUG),
	      "libusb %s reports hotplug capability",
	      libusb_get_version()->describe);
	h = usb_hotplug_open(NULL, err, sizeof(err));
	CHECK(h != NULL, "open on its own context, callbacks for 045e:02ae "
	      "and 045e:02bf registered with ENUMERATE (%s)", h ? "ok" : err);
	if (!h)
		return test_done();
	CHECK(usb_hotplug_next(h, &e) == 0, "enumeration found no Kinect "
	      "(no USB bus here)");
	n = usb_hotplug_fds(h, fds, 8);
	CHECK(n >= 1 && n <= 8 && fds[0].fd >= 0, "libusb exposes %d pollfd(s)"
	      " for the loop", n);
	t0 = mono_us();
	rc = usb_hotplug_handle(h);
	CHECK(rc == 0 && mono_us() - t0 < 100000 && usb_hotplug_next(h, &e) == 0,
	      "handle() returns at once with no events (%lld us)",
	      (long long)(mono_us() - t0));
	{
		struct epoll_event evs[8];
		int fd = usb_hotplug_fd(h);

		CHECK(fd >= 0 && epoll_wait(fd, evs, 8, 0) == 0,
		      "one epoll fd stands for them; once handled, not "
		      "readable while nothing happens");
	}

	/* the queue: arrival, departure answered with the remembered serial */
	struct usb_hotplug_event a = ev(1, 3, 4, "A00366A00922043A");
	struct usb_hotplug_event l = ev(0, 3, 4, "");
	usb_hotplug_push(h, &a);
	usb_hotplug_push(h, &l);
	rc = usb_hotplug_next(h, &e);
	CHECK(rc == 1 && e.arrived && e.bus == 3 && e.ports[1] == 4 &&
	      !strcmp(e.serial, "A00366A00922043A") &&
	      e.pid == KINECT_V1_CAMERA_PID, "arrival drained with bus, port "
	      "path and serial");
	rc = usb_hotplug_next(h, &e);
	CHECK(rc == 1 && !e.arrived && !strcmp(e.serial, "A00366A00922043A"),
	      "departure from that port names the serial it had ('%s')",
	      e.serial);
	l = ev(0, 2, 1, "");
	usb_hotplug_push(h, &l);
	CHECK(usb_hotplug_next(h, &e) == 1 && !e.serial[0],
	      "departure from an unknown port: serial left empty");
	/* overflow: 20 pushed into 16, in order, 4 counted */
	ok = 1;
	for (int i = 0; i < 20; i++) {
		struct usb_hotplug_event x = ev(1, 1, (uint8_t)i, "S");

		rc = usb_hotplug_push(h, &x);
		ok &= (i < USB_HOTPLUG_QUEUE) ? rc == 0 : rc == -ENOSPC;
	}
	CHECK(ok && usb_hotplug_overflows(h) == 4, "a full queue refuses and "
	      "counts (%lld overflows)", (long long)usb_hotplug_overflows(h));
	n = 0;
	ok = 1;
	while (usb_hotplug_next(h, &e) == 1)
		ok &= e.ports[1] == n++;
	CHECK(ok && n == USB_HOTPLUG_QUEUE, "the 16 queued come out in order");
	usb_hotplug_close(h);

	/* on a caller's context (as the kinect source shares libusb) */
	rc = libusb_init(&ctx);
	CHECK(rc == 0, "libusb_init for a shared context");
	if (rc == 0) {
		h = usb_hotplug_open(ctx, err, sizeof(err));
		CHECK(h != NULL && usb_hotplug_fd(h) >= 0,
		      "open on a borrowed context (%s)", h ? "ok" : err);
		usb_hotplug_close(h);
		CHECK(libusb_handle_events_timeout_completed(
			      ctx, &(struct timeval){ 0, 0 }, NULL) == 0,
		      "the borrowed context still works after close");
		libusb_exit(ctx);
	}
	return test_done();
}
