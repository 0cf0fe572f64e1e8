/*
 * usb_epoll.h - libusb's pollfds gathered into one epoll fd, so a libusb
 * user (the kinect source, the hotplug watcher) joins the daemon's poll()
 * loop with a single fd. The two calls have the shape libusb's pollfd
 * notifiers need once wrapped; they never fail loudly (an fd libusb hands
 * us twice, or removes unknown, is ignored by epoll). Header-only.
 */
#ifndef MOCAP_USB_EPOLL_H
#define MOCAP_USB_EPOLL_H

#include <poll.h>
#include <sys/epoll.h>

static inline void usb_epoll_add(int epfd, int fd, short events)
{
	struct epoll_event ev = { 0 };

	ev.events = (events & POLLIN ? EPOLLIN : 0) |
		    (events & POLLOUT ? EPOLLOUT : 0);
	ev.data.fd = fd;
	epoll_ctl(epfd, EPOLL_CTL_ADD, fd, &ev);
}

static inline void usb_epoll_del(int epfd, int fd)
{
	epoll_ctl(epfd, EPOLL_CTL_DEL, fd, NULL);
}

#endif /* MOCAP_USB_EPOLL_H */
