/*
 * lcm_poll.h - liblcm tamed (issue 13): LCM's messages are handled only
 * when its file descriptor is readable, found with poll(), never with
 * lcm_handle_timeout(), whose select() aborts the process ("bit out of
 * range 0 - FD_SETSIZE") when LCM's fd is 1024 or more, or -1 (a tcpq://
 * URL that could not connect). And an LCM instance whose fd is -1 is one
 * that cannot be used: lcm_poll_usable() says so, with a clear message.
 *
 * Header-only, C11. Never allocates; borrows the lcm_t.
 */
#ifndef MOCAP_LCM_POLL_H
#define MOCAP_LCM_POLL_H

#include <errno.h>
#include <poll.h>
#include <stdio.h>

#include <lcm/lcm.h>

/*
 * Handle at most max messages that are ready now, without blocking.
 * Returns how many were handled, or -EBADF (no fd), -EIO (lcm_handle
 * failed).
 */
static inline int lcm_poll_handle(lcm_t *lcm, int max)
{
	struct pollfd pfd;
	int n = 0;

	pfd.fd = lcm_get_fileno(lcm);
	pfd.events = POLLIN;
	if (pfd.fd < 0)
		return -EBADF;
	while (n < max) {
		pfd.revents = 0;
		if (poll(&pfd, 1, 0) <= 0 || !(pfd.revents & POLLIN))
			break;
		if (lcm_handle(lcm) < 0)
			return -EIO;
		n++;
	}
	return n;
}

/*
 * lcm (from lcm_create(url)) can be polled: 0, or -EINVAL with why in err
 * (NULL: the provider refused the URL; no fd: e.g. tcpq:// could not
 * reach its server).
 */
static inline int lcm_poll_usable(lcm_t *lcm, const char *url,
				  char *err, size_t errlen)
{
	if (!lcm) {
		snprintf(err, errlen, "lcm_url '%s': liblcm cannot open it, "
			 "expected an LCM provider URL such as "
			 "udpm://239.255.76.67:7667?ttl=0 (is multicast "
			 "routed? see docs/operations.md)", url);
		return -EINVAL;
	}
	if (lcm_get_fileno(lcm) < 0) {
		snprintf(err, errlen, "lcm_url '%s': liblcm opened it but has "
			 "no file descriptor to wait on (a tcpq:// server "
			 "that cannot be reached?), expected a URL it can "
			 "receive on", url);
		return -EINVAL;
	}
	return 0;
}

#endif /* MOCAP_LCM_POLL_H */
