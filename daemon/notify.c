/*
 * notify.c - see notify.h.
 */
#include "notify.h"

#include <stdio.h>
#include <stdlib.h>
#include <systemd/sd-daemon.h>
#include <time.h>

#include "../drivers/clock.h"

struct notify {
	int enabled;		/* NOTIFY_SOCKET was set */
	int64_t interval_us;	/* 0: no watchdog */
	int64_t next_ping;
	int progress;
	int64_t pings;
};

struct notify *notify_open(void)
{
	struct notify *n = calloc(1, sizeof(*n));
	uint64_t usec = 0;

	if (!n)
		return NULL;
	n->enabled = getenv("NOTIFY_SOCKET") != NULL;
	if (sd_watchdog_enabled(0, &usec) > 0 && usec > 0)
		n->interval_us = (int64_t)usec / 2;
	n->next_ping = mono_us() + n->interval_us;
	return n;
}

void notify_close(struct notify *n)
{
	free(n);
}

static int say(struct notify *n, const char *msg)
{
	if (!n->enabled)
		return 0;
	return sd_notify(0, msg) < 0 ? -1 : 0;
}

int notify_ready(struct notify *n, const char *status)
{
	char msg[256];

	snprintf(msg, sizeof(msg), "READY=1\nSTATUS=%s", status);
	return say(n, msg);
}

int notify_status(struct notify *n, const char *status)
{
	char msg[256];

	snprintf(msg, sizeof(msg), "STATUS=%s", status);
	return say(n, msg);
}

int notify_reloading(struct notify *n)
{
	char msg[96];

	snprintf(msg, sizeof(msg), "RELOADING=1\nMONOTONIC_USEC=%lld",
		 (long long)mono_us());
	return say(n, msg);
}

int notify_stopping(struct notify *n)
{
	return say(n, "STOPPING=1");
}

void notify_progress(struct notify *n)
{
	n->progress = 1;
}

int64_t notify_ping_interval(const struct notify *n)
{
	return n->interval_us;
}

int64_t notify_next_due(const struct notify *n)
{
	return n->interval_us ? n->next_ping : -1;
}

int64_t notify_pings(const struct notify *n)
{
	return n->pings;
}

int notify_tick(struct notify *n, int64_t now_mono)
{
	if (!n->interval_us || now_mono < n->next_ping)
		return 0;
	n->next_ping = now_mono + n->interval_us;
	if (!n->progress)
		return 0;	/* stuck pipeline: let the watchdog fire */
	n->progress = 0;
	n->pings++;
	say(n, "WATCHDOG=1");
	return 1;
}
