/*
 * usb_hotplug.h - Kinect sensors arriving and leaving, from libusb hotplug.
 *
 * Registers libusb hotplug callbacks for the Kinect v1 camera (045e:02ae)
 * and the Kinect for Windows camera (045e:02bf), with
 * LIBUSB_HOTPLUG_ENUMERATE so sensors already plugged in at start-up come
 * as "arrived" events too. libusb calls back from inside
 * usb_hotplug_handle() (or any libusb event handling on the same context,
 * e.g. libfreenect's); the callback only records bus, port path and address
 * into a fixed queue of USB_HOTPLUG_QUEUE events, because libusb forbids
 * synchronous requests (reading the serial string) inside a hotplug
 * callback. usb_hotplug_next() reads the serial outside it, and answers a
 * "left" event with the serial remembered for that port.
 *
 * Its user (the kinect source's supervisor thread, drivers/freenect.c)
 * polls the fds (usb_hotplug_fds(), or the one epoll fd
 * usb_hotplug_fd() that stands for all of them) and calls
 * usb_hotplug_handle() when one is readable, then drains the queue with
 * usb_hotplug_next().
 *
 * Memory: fixed; nothing allocates after open except what libusb does
 * inside itself. One thread. Error convention: 0 or a negative errno;
 * constructors NULL + message.
 */
#ifndef MOCAP_USB_HOTPLUG_H
#define MOCAP_USB_HOTPLUG_H

#include <poll.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define USB_HOTPLUG_QUEUE 16
#define USB_HOTPLUG_KNOWN 16
#define USB_HOTPLUG_SERIAL_LEN 64
#define USB_HOTPLUG_MAX_PORTS 7

#define KINECT_VID 0x045e
#define KINECT_V1_CAMERA_PID 0x02ae
#define KINECT_K4W_CAMERA_PID 0x02bf

struct usb_hotplug_event {
	int arrived;		/* 1 arrived, 0 left */
	uint16_t vid, pid;
	uint8_t bus, address;
	uint8_t ports[USB_HOTPLUG_MAX_PORTS];	/* port path from the root */
	int nports;
	char serial[USB_HOTPLUG_SERIAL_LEN];	/* "" when unknown */
	void *dev;		/* internal: libusb_device ref until drained */
};

struct usb_hotplug;

/*
 * Open on libusb context `usb_ctx` (a libusb_context *, borrowed: it must
 * outlive this object), or on a context of its own when NULL. Fails with
 * -ENOTSUP when libusb lacks hotplug support.
 */
struct usb_hotplug *usb_hotplug_open(void *usb_ctx, char *err, size_t errlen);
void usb_hotplug_close(struct usb_hotplug *h);	/* accepts NULL */

/* libusb's pollfds: up to cap into out; returns how many there are.
 * libusb allocates the list it answers from: call at start-up or when the
 * fd set changes, not per loop turn (usb_hotplug_fd() needs neither). */
int usb_hotplug_fds(struct usb_hotplug *h, struct pollfd *out, int cap);

/* One epoll fd readable when any libusb fd is. Never fails after open. */
int usb_hotplug_fd(struct usb_hotplug *h);

/* Handle pending libusb events without blocking. 0 or -EIO. */
int usb_hotplug_handle(struct usb_hotplug *h);

/*
 * The oldest queued event into *out (serial filled in where it can be
 * read). Returns 1, or 0 when the queue is empty.
 */
int usb_hotplug_next(struct usb_hotplug *h, struct usb_hotplug_event *out);

/*
 * Queue an event as the libusb callback does (for tests of the queue).
 * Returns 0, or -ENOSPC when the queue is full (the event is counted in
 * usb_hotplug_overflows(): the caller should rescan).
 */
int usb_hotplug_push(struct usb_hotplug *h, const struct usb_hotplug_event *e);

int64_t usb_hotplug_overflows(const struct usb_hotplug *h);

#ifdef __cplusplus
}
#endif

#endif /* MOCAP_USB_HOTPLUG_H */
