/*
 * usb_hotplug.c - Kinect arrivals and departures from libusb (usb_hotplug.h).
 */
#include "usb_hotplug.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <stdlib.h>
#include <sys/epoll.h>
#include <sys/time.h>
#include <unistd.h>

#include "usb_epoll.h"

#include <libusb.h>

struct known {
	int used;
	uint8_t bus, nports;
	uint8_t ports[USB_HOTPLUG_MAX_PORTS];
	char serial[USB_HOTPLUG_SERIAL_LEN];
};

struct usb_hotplug {
	libusb_context *ctx;
	int own_ctx;
	libusb_hotplug_callback_handle cb[2];
	int ncb;
	int epfd;
	struct usb_hotplug_event q[USB_HOTPLUG_QUEUE];
	int head, count;
	int64_t overflows;
	struct known known[USB_HOTPLUG_KNOWN];
};

int usb_hotplug_push(struct usb_hotplug *h, const struct usb_hotplug_event *e)
{
	if (h->count == USB_HOTPLUG_QUEUE) {
		h->overflows++;
		return -ENOSPC;
	}
	h->q[(h->head + h->count) % USB_HOTPLUG_QUEUE] = *e;
	h->count++;
	return 0;
}

int64_t usb_hotplug_overflows(const struct usb_hotplug *h)
{
	return h->overflows;
}

/* Inside libusb's event handling: record, never do synchronous I/O. */
static int LIBUSB_CALL on_hotplug(libusb_context *ctx, libusb_device *dev,
				  libusb_hotplug_event event, void *user)
{
	struct usb_hotplug *h = user;
	struct usb_hotplug_event e;
	struct libusb_device_descriptor d;
	int n;

	memset(&e, 0, sizeof(e));
	e.arrived = event == LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED;
	if (libusb_get_device_descriptor(dev, &d) == 0) {
		e.vid = d.idVendor;
		e.pid = d.idProduct;
	}
	e.bus = libusb_get_bus_number(dev);
	e.address = libusb_get_device_address(dev);
	n = libusb_get_port_numbers(dev, e.ports, USB_HOTPLUG_MAX_PORTS);
	e.nports = n > 0 ? n : 0;
	if (e.arrived)
		e.dev = libusb_ref_device(dev);
	if (usb_hotplug_push(h, &e) < 0 && e.dev)
		libusb_unref_device(dev);
	return 0;	/* stay registered */
}

static struct known *find_known(struct usb_hotplug *h,
				const struct usb_hotplug_event *e)
{
	for (int i = 0; i < USB_HOTPLUG_KNOWN; i++) {
		struct known *k = &h->known[i];

		if (k->used && k->bus == e->bus && k->nports == e->nports &&
		    !memcmp(k->ports, e->ports, (size_t)e->nports))
			return k;
	}
	return NULL;
}

static void remember(struct usb_hotplug *h, const struct usb_hotplug_event *e)
{
	struct known *k = find_known(h, e);

	for (int i = 0; !k && i < USB_HOTPLUG_KNOWN; i++)
		if (!h->known[i].used)
			k = &h->known[i];
	if (!k)
		k = &h->known[0];	/* full: reuse; only a name is lost */
	k->used = 1;
	k->bus = e->bus;
	k->nports = (uint8_t)e->nports;
	memcpy(k->ports, e->ports, sizeof(k->ports));
	snprintf(k->serial, sizeof(k->serial), "%s", e->serial);
}

int usb_hotplug_next(struct usb_hotplug *h, struct usb_hotplug_event *out)
{
	if (!h->count)
		return 0;
	*out = h->q[h->head];
	h->head = (h->head + 1) % USB_HOTPLUG_QUEUE;
	h->count--;
	if (out->dev) {	/* outside the callback: the serial can be read */
		libusb_device *dev = out->dev;
		libusb_device_handle *hd;
		struct libusb_device_descriptor d;

		if (libusb_get_device_descriptor(dev, &d) == 0 &&
		    d.iSerialNumber && libusb_open(dev, &hd) == 0) {
			int n = libusb_get_string_descriptor_ascii(
				hd, d.iSerialNumber, (unsigned char *)out->serial,
				sizeof(out->serial));

			if (n < 0)
				out->serial[0] = '\0';
			libusb_close(hd);
		}
		libusb_unref_device(dev);
		out->dev = NULL;
	}
	if (out->arrived) {
		remember(h, out);
	} else if (!out->serial[0]) {
		struct known *k = find_known(h, out);

		if (k) {
			snprintf(out->serial, sizeof(out->serial), "%s",
				 k->serial);
			k->used = 0;
		}
	}
	return 1;
}

static void LIBUSB_CALL fd_added(int fd, short events, void *user)
{
	usb_epoll_add(((struct usb_hotplug *)user)->epfd, fd, events);
}

static void LIBUSB_CALL fd_removed(int fd, void *user)
{
	usb_epoll_del(((struct usb_hotplug *)user)->epfd, fd);
}

void usb_hotplug_close(struct usb_hotplug *h)
{
	struct usb_hotplug_event e;

	if (!h)
		return;
	while (h->count) {	/* drop queued device refs */
		e = h->q[h->head];
		h->head = (h->head + 1) % USB_HOTPLUG_QUEUE;
		h->count--;
		if (e.dev)
			libusb_unref_device(e.dev);
	}
	for (int i = 0; i < h->ncb; i++)
		libusb_hotplug_deregister_callback(h->ctx, h->cb[i]);
	if (h->ctx)
		libusb_set_pollfd_notifiers(h->ctx, NULL, NULL, NULL);
	if (h->own_ctx && h->ctx)
		libusb_exit(h->ctx);
	if (h->epfd >= 0)
		close(h->epfd);
	free(h);
}

struct usb_hotplug *usb_hotplug_open(void *usb_ctx, char *err, size_t errlen)
{
	static const uint16_t pids[2] = { KINECT_V1_CAMERA_PID,
					  KINECT_K4W_CAMERA_PID };
	struct usb_hotplug *h = calloc(1, sizeof(*h));
	const struct libusb_pollfd **fds;
	int rc;

	if (!h) {
		snprintf(err, errlen, "usb hotplug: out of memory");
		return NULL;
	}
	h->epfd = -1;
	h->ctx = usb_ctx;
	if (!h->ctx) {
		rc = libusb_init(&h->ctx);
		if (rc < 0) {
			snprintf(err, errlen, "usb hotplug: libusb_init: %s",
				 libusb_strerror(rc));
			h->ctx = NULL;
			goto fail;
		}
		h->own_ctx = 1;
	}
	if (!libusb_has_capability(LIBUSB_CAP_HAS_HOTPLUG)) {
		snprintf(err, errlen, "usb hotplug: this libusb has no hotplug "
			 "support (LIBUSB_CAP_HAS_HOTPLUG)");
		goto fail;
	}
	h->epfd = epoll_create1(EPOLL_CLOEXEC);
	if (h->epfd < 0) {
		snprintf(err, errlen, "usb hotplug: epoll_create1: %s",
			 strerror(errno));
		goto fail;
	}
	fds = libusb_get_pollfds(h->ctx);
	for (int i = 0; fds && fds[i]; i++)
		fd_added(fds[i]->fd, fds[i]->events, h);
	libusb_free_pollfds(fds);
	libusb_set_pollfd_notifiers(h->ctx, fd_added, fd_removed, h);
	for (int i = 0; i < 2; i++) {
		rc = libusb_hotplug_register_callback(
			h->ctx,
			LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED |
				LIBUSB_HOTPLUG_EVENT_DEVICE_LEFT,
			LIBUSB_HOTPLUG_ENUMERATE, KINECT_VID, pids[i],
			LIBUSB_HOTPLUG_MATCH_ANY, on_hotplug, h, &h->cb[i]);
		if (rc != LIBUSB_SUCCESS) {
			snprintf(err, errlen, "usb hotplug: register for "
				 "%04x:%04x: %s", KINECT_VID, pids[i],
				 libusb_strerror(rc));
			goto fail;
		}
		h->ncb++;
	}
	return h;
fail:
	usb_hotplug_close(h);
	return NULL;
}

int usb_hotplug_fds(struct usb_hotplug *h, struct pollfd *out, int cap)
{
	const struct libusb_pollfd **fds = libusb_get_pollfds(h->ctx);
	int n = 0;

	for (; fds && fds[n]; n++) {
		if (n < cap) {
			out[n].fd = fds[n]->fd;
			out[n].events = fds[n]->events;
			out[n].revents = 0;
		}
	}
	libusb_free_pollfds(fds);
	return n;
}

int usb_hotplug_fd(struct usb_hotplug *h)
{
	return h->epfd;
}

int usb_hotplug_handle(struct usb_hotplug *h)
{
	struct timeval tv = { 0, 0 };
	int rc = libusb_handle_events_timeout_completed(h->ctx, &tv, NULL);

	return rc < 0 && rc != LIBUSB_ERROR_INTERRUPTED ? -EIO : 0;
}
