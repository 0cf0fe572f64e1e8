/*
 * trigger.c - GPIO take trigger: libgpiod 1.6 back end, an edge-source
 * back end tests control, and the edge logic both share. See trigger.h.
 */
#include "trigger.h"

#include <errno.h>
#include <fcntl.h>
#include <gpiod.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#define EDGE_BATCH 16		/* kernel edges read per call */
#define PENDING_CAP 64		/* actions decoded, not yet returned */
#define LINE_MAX_TEXT 128	/* longest edge-source text line */
#define DAY_NS (86400LL * 1000000000LL)

enum backend { BACKEND_GPIOD, BACKEND_FD };

struct trigger {
	enum backend backend;
	int fd;
	/* libgpiod objects (BACKEND_GPIOD). */
	struct gpiod_chip *chip;
	struct gpiod_line *line;
	struct gpiod_line *tally;
	struct gpiod_line_event evbuf[EDGE_BATCH];	/* preallocated */
	/* Edge-source text being assembled (BACKEND_FD). */
	char text[LINE_MAX_TEXT];
	size_t textlen;
	int discarding;		/* inside an over-long line */
	int eof;
	/* Configuration (copied). */
	int active_low;
	int64_t debounce_ns;
	int on_rising, on_falling;
	int has_tally;
	/* Edge logic state: logical levels, -1 unknown. */
	int accepted;
	int raw;
	int have_last;
	int64_t last_raw_ns;
	/* Actions decoded but not yet handed out. */
	struct trigger_event pending[PENDING_CAP];
	int phead, pcount;
	int tally_on;
	int64_t edges, bounces, malformed;
	char desc[160];
};

void trigger_config_default(struct trigger_config *cfg)
{
	memset(cfg, 0, sizeof(*cfg));
	cfg->chip = "gpiochip0";
	cfg->line = NULL;
	cfg->offset = 0;
	cfg->active_low = 0;
	cfg->bias = TRIGGER_BIAS_AS_IS;
	cfg->debounce_ms = 20;
	cfg->on_rising = TRIGGER_ACTION_TOGGLE;
	cfg->on_falling = TRIGGER_ACTION_NONE;
	cfg->tally_line = NULL;
	cfg->tally_offset = -1;
	cfg->tally_active_low = 0;
	cfg->consumer = "mocapd";
}

int trigger_resolve(int action, int recording)
{
	switch (action) {
	case TRIGGER_ACTION_TOGGLE:
		return recording ? TRIGGER_ACTION_STOP : TRIGGER_ACTION_START;
	case TRIGGER_ACTION_START:
		return recording ? TRIGGER_ACTION_NONE : TRIGGER_ACTION_START;
	case TRIGGER_ACTION_STOP:
		return recording ? TRIGGER_ACTION_STOP : TRIGGER_ACTION_NONE;
	default:
		return TRIGGER_ACTION_NONE;
	}
}

int trigger_parse_edge(const char *s, int *edge)
{
	if (!s)
		return -EINVAL;
	if (!strcmp(s, "rising"))
		*edge = TRIGGER_EDGE_RISING;
	else if (!strcmp(s, "falling"))
		*edge = TRIGGER_EDGE_FALLING;
	else if (!strcmp(s, "both"))
		*edge = TRIGGER_EDGE_BOTH;
	else
		return -EINVAL;
	return 0;
}

int trigger_parse_action(const char *s, int *action)
{
	if (!s)
		return -EINVAL;
	if (!strcmp(s, "start"))
		*action = TRIGGER_ACTION_START;
	else if (!strcmp(s, "stop"))
		*action = TRIGGER_ACTION_STOP;
	else if (!strcmp(s, "toggle"))
		*action = TRIGGER_ACTION_TOGGLE;
	else if (!strcmp(s, "none"))
		*action = TRIGGER_ACTION_NONE;
	else
		return -EINVAL;
	return 0;
}

int trigger_parse_bias(const char *s, int *bias)
{
	if (!s)
		return -EINVAL;
	if (!strcmp(s, "as-is"))
		*bias = TRIGGER_BIAS_AS_IS;
	else if (!strcmp(s, "disable"))
		*bias = TRIGGER_BIAS_DISABLE;
	else if (!strcmp(s, "pull-up"))
		*bias = TRIGGER_BIAS_PULL_UP;
	else if (!strcmp(s, "pull-down"))
		*bias = TRIGGER_BIAS_PULL_DOWN;
	else
		return -EINVAL;
	return 0;
}

static int action_valid(int a)
{
	return a >= TRIGGER_ACTION_NONE && a <= TRIGGER_ACTION_TOGGLE;
}

int trigger_config_set_edges(struct trigger_config *cfg, int edge, int action)
{
	if (!action_valid(action))
		return -EINVAL;
	switch (edge) {
	case TRIGGER_EDGE_RISING:
		cfg->on_rising = action;
		cfg->on_falling = TRIGGER_ACTION_NONE;
		return 0;
	case TRIGGER_EDGE_FALLING:
		cfg->on_rising = TRIGGER_ACTION_NONE;
		cfg->on_falling = action;
		return 0;
	case TRIGGER_EDGE_BOTH:
		/* "Record while the line is active" is the only sensible
		 * reading of start/stop on both edges. */
		if (action == TRIGGER_ACTION_START ||
		    action == TRIGGER_ACTION_STOP) {
			cfg->on_rising = TRIGGER_ACTION_START;
			cfg->on_falling = TRIGGER_ACTION_STOP;
		} else {
			cfg->on_rising = action;
			cfg->on_falling = action;
		}
		return 0;
	default:
		return -EINVAL;
	}
}

static int64_t clock_ns(clockid_t id)
{
	struct timespec ts;

	clock_gettime(id, &ts);
	return (int64_t)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

/* ---- edge logic, shared by both back ends ---- */

static void accept_level(struct trigger *t, int level, int64_t mono_ns,
			 int64_t rt_off_ns)
{
	struct trigger_event *e;
	int action = level ? t->on_rising : t->on_falling;

	t->accepted = level;
	if (action == TRIGGER_ACTION_NONE)
		return;
	if (t->pcount == PENDING_CAP)
		return;	/* cannot happen: callers reserve room */
	e = &t->pending[(t->phead + t->pcount) % PENDING_CAP];
	e->action = action;
	e->edge = level ? TRIGGER_EDGE_RISING : TRIGGER_EDGE_FALLING;
	e->mono_ns = mono_ns;
	e->utime = (mono_ns + rt_off_ns) / 1000;
	t->pcount++;
}

/*
 * One physical edge (level after it, 0/1) at CLOCK_MONOTONIC ns. Adds at
 * most two actions to pending (a settled change, then this edge).
 */
static void edge_in(struct trigger *t, int phys, int64_t ns, int64_t rt_off)
{
	int level = t->active_low ? !phys : !!phys;

	t->edges++;
	if (t->have_last && ns - t->last_raw_ns < t->debounce_ns) {
		t->bounces++;
		t->raw = level;
		t->last_raw_ns = ns;
		return;
	}
	/* Quiet before this edge: the level bounce settled at is real. */
	if (t->have_last && t->raw >= 0 && t->raw != t->accepted)
		accept_level(t, t->raw, t->last_raw_ns, rt_off);
	t->have_last = 1;
	t->last_raw_ns = ns;
	t->raw = level;
	if (level != t->accepted)
		accept_level(t, level, ns, rt_off);
}

/* ---- libgpiod back end ---- */

static int gpiod_flags(const struct trigger_config *cfg)
{
	switch (cfg->bias) {
	case TRIGGER_BIAS_DISABLE:
		return GPIOD_LINE_REQUEST_FLAG_BIAS_DISABLE;
	case TRIGGER_BIAS_PULL_UP:
		return GPIOD_LINE_REQUEST_FLAG_BIAS_PULL_UP;
	case TRIGGER_BIAS_PULL_DOWN:
		return GPIOD_LINE_REQUEST_FLAG_BIAS_PULL_DOWN;
	default:
		return 0;
	}
}

static struct gpiod_line *find_line(struct trigger *t, const char *name,
				    int offset, const char *what, char *err,
				    size_t errlen)
{
	struct gpiod_line *l;
	const char *cname = gpiod_chip_name(t->chip);

	if (name) {
		l = gpiod_chip_find_line(t->chip, name);
		if (!l)
			snprintf(err, errlen,
				 "gpio: chip '%s' has no %s line named '%s'%s%s",
				 cname, what, name, errno == ENOENT ? "" : ": ",
				 errno == ENOENT ? "" : strerror(errno));
		return l;
	}
	if (offset < 0 || (unsigned int)offset >= gpiod_chip_num_lines(t->chip)) {
		snprintf(err, errlen,
			 "gpio: %s line offset %d out of range: chip '%s' has lines 0..%u",
			 what, offset, cname,
			 gpiod_chip_num_lines(t->chip) - 1);
		errno = EINVAL;
		return NULL;
	}
	l = gpiod_chip_get_line(t->chip, (unsigned int)offset);
	if (!l)
		snprintf(err, errlen, "gpio: chip '%s' %s line %d: %s", cname,
			 what, offset, strerror(errno));
	return l;
}

static int open_gpiod(struct trigger *t, const struct trigger_config *cfg,
		      char *err, size_t errlen)
{
	const char *consumer = cfg->consumer ? cfg->consumer : "mocapd";
	int fl, v;

	t->backend = BACKEND_GPIOD;
	t->chip = gpiod_chip_open_lookup(cfg->chip);
	if (!t->chip) {
		int e = errno ? errno : ENOENT;

		snprintf(err, errlen,
			 "gpio: cannot open chip '%s' (trigger chip): %s%s",
			 cfg->chip, strerror(e),
			 e == ENOENT ?
			 " (no such GPIO chip: see /dev/gpiochip* and gpiodetect)" :
			 e == EACCES ?
			 " (the mocapd user needs the gpiochip group: see systemd/60-mocapd.rules)" :
			 "");
		return -e;
	}
	t->line = find_line(t, cfg->line, cfg->offset, "trigger", err, errlen);
	if (!t->line)
		return errno ? -errno : -ENOENT;
	/* Both physical edges, no ACTIVE_LOW: see trigger.h. */
	if (gpiod_line_request_both_edges_events_flags(t->line, consumer,
						       gpiod_flags(cfg)) < 0) {
		int e = errno;

		snprintf(err, errlen,
			 "gpio: cannot request edge events on chip '%s' line %u: %s%s",
			 gpiod_chip_name(t->chip), gpiod_line_offset(t->line),
			 strerror(e),
			 e == EBUSY ? " (the line is used by another consumer)" : "");
		return -e;
	}
	t->fd = gpiod_line_event_get_fd(t->line);
	if (t->fd < 0) {
		snprintf(err, errlen, "gpio: no event fd for chip '%s' line %u",
			 gpiod_chip_name(t->chip), gpiod_line_offset(t->line));
		return -EIO;
	}
	/* Reads must never block the loop; libgpiod reads this fd. */
	fl = fcntl(t->fd, F_GETFL);
	if (fl < 0 || fcntl(t->fd, F_SETFL, fl | O_NONBLOCK) < 0) {
		snprintf(err, errlen, "gpio: fcntl on event fd: %s",
			 strerror(errno));
		return -errno;
	}
	v = gpiod_line_get_value(t->line);
	if (v >= 0) {
		t->raw = t->active_low ? !v : v;
		t->accepted = t->raw;
	}
	if (cfg->tally_line || cfg->tally_offset >= 0) {
		t->tally = find_line(t, cfg->tally_line, cfg->tally_offset,
				     "tally", err, errlen);
		if (!t->tally)
			return errno ? -errno : -ENOENT;
		if (gpiod_line_request_output_flags(t->tally, consumer,
				cfg->tally_active_low ?
				GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0, 0) < 0) {
			int e = errno;

			snprintf(err, errlen,
				 "gpio: cannot request tally output on chip '%s' line %u: %s",
				 gpiod_chip_name(t->chip),
				 gpiod_line_offset(t->tally), strerror(e));
			return -e;
		}
		t->has_tally = 1;
	}
	if (cfg->line)
		snprintf(t->desc, sizeof(t->desc), "%s line %u (%s)",
			 gpiod_chip_name(t->chip), gpiod_line_offset(t->line),
			 cfg->line);
	else
		snprintf(t->desc, sizeof(t->desc), "%s line %u",
			 gpiod_chip_name(t->chip), gpiod_line_offset(t->line));
	return 0;
}

static int read_gpiod(struct trigger *t, int64_t rt_off, int64_t mono_now)
{
	int n, i;

	n = gpiod_line_event_read_multiple(t->line, t->evbuf, EDGE_BATCH);
	if (n < 0)
		return (errno == EAGAIN || errno == EWOULDBLOCK) ? 0 : -EIO;
	for (i = 0; i < n; i++) {
		int64_t ns = (int64_t)t->evbuf[i].ts.tv_sec * 1000000000LL +
			     t->evbuf[i].ts.tv_nsec;

		/* Kernels before 5.7 stamp v1 line events with
		 * CLOCK_REALTIME, later ones with CLOCK_MONOTONIC. */
		if (ns > mono_now + DAY_NS)
			ns -= rt_off;
		edge_in(t, t->evbuf[i].event_type ==
			GPIOD_LINE_EVENT_RISING_EDGE, ns, rt_off);
	}
	return n;
}

/* ---- edge-source back end ---- */

static int set_nonblock(int fd)
{
	int fl = fcntl(fd, F_GETFL);

	if (fl < 0 || fcntl(fd, F_SETFL, fl | O_NONBLOCK) < 0)
		return -errno;
	return 0;
}

/* Parse "<ns>|- <0|1>". Returns 0 or -EBADMSG. */
static int parse_text(struct trigger *t, const char *s, int64_t mono_now,
		      int64_t rt_off)
{
	char *end;
	long long ns;
	long lvl;

	while (*s == ' ' || *s == '\t')
		s++;
	if (*s == '\0' || *s == '#')
		return 0;
	if (*s == '-') {
		ns = mono_now;
		s++;
	} else {
		errno = 0;
		ns = strtoll(s, &end, 10);
		if (errno || end == s || ns < 0)
			return -EBADMSG;
		s = end;
	}
	errno = 0;
	lvl = strtol(s, &end, 10);
	if (errno || end == s || (lvl != 0 && lvl != 1))
		return -EBADMSG;
	while (*end == ' ' || *end == '\t' || *end == '\r')
		end++;
	if (*end != '\0')
		return -EBADMSG;
	edge_in(t, (int)lvl, ns, rt_off);
	return 0;
}

/*
 * Read what the edge source has, up to the room left in pending (one
 * text line is at most two actions). Returns lines read, or -EBADMSG if
 * one was malformed (the rest are still processed).
 */
static int read_fd_source(struct trigger *t, int64_t rt_off, int64_t mono_now)
{
	char buf[256];
	int bad = 0, lines = 0;

	while (PENDING_CAP - t->pcount >= 2) {
		/* Read no more bytes than could hold the lines we have
		 * room for: a line with an edge is at least 3 bytes ("-1\n")
		 * and yields at most 2 actions. */
		size_t room = (size_t)(PENDING_CAP - t->pcount) / 2 * 3;
		ssize_t n, i;

		if (room > sizeof(buf))
			room = sizeof(buf);
		n = read(t->fd, buf, room);
		if (n < 0) {
			if (errno == EINTR)
				continue;
			if (errno == EAGAIN || errno == EWOULDBLOCK)
				break;
			return -EIO;
		}
		if (n == 0) {
			t->eof = 1;
			break;
		}
		for (i = 0; i < n; i++) {
			char c = buf[i];

			if (c != '\n') {
				if (t->textlen + 1 >= sizeof(t->text))
					t->discarding = 1;
				else
					t->text[t->textlen++] = c;
				continue;
			}
			t->text[t->textlen] = '\0';
			if (t->discarding ||
			    parse_text(t, t->text, mono_now, rt_off) < 0) {
				bad = 1;
				t->malformed++;
			}
			t->textlen = 0;
			t->discarding = 0;
			lines++;
		}
	}
	return bad ? -EBADMSG : lines;
}

/* ---- public ---- */

static struct trigger *new_trigger(const struct trigger_config *cfg,
				   char *err, size_t errlen)
{
	struct trigger *t;

	if (!cfg->chip || !*cfg->chip) {
		snprintf(err, errlen, "gpio: trigger chip is empty: expected "
			 "a chip name, path, label or number, or fifo:PATH");
		return NULL;
	}
	if (cfg->debounce_ms < 0 || cfg->debounce_ms > 1000) {
		snprintf(err, errlen, "gpio: trigger debounce_ms %d out of "
			 "range: expected 0..1000", cfg->debounce_ms);
		return NULL;
	}
	if (!action_valid(cfg->on_rising) || !action_valid(cfg->on_falling)) {
		snprintf(err, errlen, "gpio: trigger action %d/%d invalid: "
			 "expected none, start, stop or toggle",
			 cfg->on_rising, cfg->on_falling);
		return NULL;
	}
	if (cfg->bias < TRIGGER_BIAS_AS_IS || cfg->bias > TRIGGER_BIAS_PULL_DOWN) {
		snprintf(err, errlen, "gpio: trigger bias %d invalid: expected "
			 "as-is, disable, pull-up or pull-down", cfg->bias);
		return NULL;
	}
	if (!cfg->line && cfg->offset < 0) {
		snprintf(err, errlen, "gpio: trigger line offset %d invalid: "
			 "expected a line name or an offset >= 0", cfg->offset);
		return NULL;
	}
	t = calloc(1, sizeof(*t));
	if (!t) {
		snprintf(err, errlen, "gpio: out of memory");
		return NULL;
	}
	t->fd = -1;
	t->active_low = !!cfg->active_low;
	t->debounce_ns = (int64_t)cfg->debounce_ms * 1000000LL;
	t->on_rising = cfg->on_rising;
	t->on_falling = cfg->on_falling;
	t->accepted = -1;
	t->raw = -1;
	return t;
}

struct trigger *trigger_open(const struct trigger_config *cfg, char *err,
			     size_t errlen)
{
	char dummy[8];
	struct trigger *t;

	if (!err) {
		err = dummy;
		errlen = sizeof(dummy);
	}
	t = new_trigger(cfg, err, errlen);
	if (!t)
		return NULL;
	if (!strncmp(cfg->chip, "fifo:", 5)) {
		const char *path = cfg->chip + 5;
		struct stat st;
		int fd;

		/* O_RDWR keeps a writer on our own FIFO, so poll() never
		 * reports a hang-up between test writers. */
		fd = open(path, O_RDWR | O_NONBLOCK | O_CLOEXEC);
		if (fd < 0 && errno == ENOENT && mkfifo(path, 0620) == 0)
			fd = open(path, O_RDWR | O_NONBLOCK | O_CLOEXEC);
		if (fd < 0 || fstat(fd, &st) < 0 || !S_ISFIFO(st.st_mode)) {
			snprintf(err, errlen, "gpio: trigger chip '%s': %s",
				 cfg->chip, fd < 0 ? strerror(errno) :
				 "not a FIFO");
			if (fd >= 0)
				close(fd);
			free(t);
			return NULL;
		}
		t->backend = BACKEND_FD;
		t->fd = fd;
		t->has_tally = cfg->tally_line || cfg->tally_offset >= 0;
		snprintf(t->desc, sizeof(t->desc), "%s", cfg->chip);
		return t;
	}
	if (open_gpiod(t, cfg, err, errlen) < 0) {
		trigger_close(t);
		return NULL;
	}
	return t;
}

struct trigger *trigger_open_fd(const struct trigger_config *cfg, int fd,
				int initial_level, char *err, size_t errlen)
{
	char dummy[8];
	struct trigger *t;

	if (!err) {
		err = dummy;
		errlen = sizeof(dummy);
	}
	t = new_trigger(cfg, err, errlen);
	if (!t) {
		close(fd);
		return NULL;
	}
	if (fd < 0 || set_nonblock(fd) < 0) {
		snprintf(err, errlen, "gpio: edge source fd %d: %s", fd,
			 fd < 0 ? "invalid" : strerror(errno));
		if (fd >= 0)
			close(fd);
		free(t);
		return NULL;
	}
	t->backend = BACKEND_FD;
	t->fd = fd;
	t->has_tally = cfg->tally_line || cfg->tally_offset >= 0;
	if (initial_level == 0 || initial_level == 1) {
		t->raw = t->active_low ? !initial_level : initial_level;
		t->accepted = t->raw;
	}
	snprintf(t->desc, sizeof(t->desc), "edge source fd %d", fd);
	return t;
}

void trigger_close(struct trigger *t)
{
	if (!t)
		return;
	if (t->backend == BACKEND_GPIOD) {
		if (t->tally) {
			gpiod_line_set_value(t->tally, 0);
			gpiod_line_release(t->tally);
		}
		if (t->line)
			gpiod_line_release(t->line);	/* closes t->fd */
		if (t->chip)
			gpiod_chip_close(t->chip);
	} else if (t->fd >= 0) {
		close(t->fd);
	}
	free(t);
}

int trigger_fd(const struct trigger *t)
{
	return t->fd;
}

int trigger_read(struct trigger *t, struct trigger_event *ev, int max)
{
	int64_t mono = clock_ns(CLOCK_MONOTONIC);
	int64_t rt_off = clock_ns(CLOCK_REALTIME) - mono;
	int n = 0, rc = 0;

	if (max < 0)
		return -EINVAL;
	for (;;) {
		while (n < max && t->pcount > 0) {
			ev[n++] = t->pending[t->phead];
			t->phead = (t->phead + 1) % PENDING_CAP;
			t->pcount--;
		}
		if (n == max || PENDING_CAP - t->pcount < 2 * EDGE_BATCH)
			break;
		if (t->backend == BACKEND_GPIOD) {
			rc = read_gpiod(t, rt_off, mono);
			if (rc <= 0)
				break;
		} else {
			int before = t->pcount;

			rc = read_fd_source(t, rt_off, mono);
			if (rc < 0 && rc != -EBADMSG)
				break;
			if (rc == 0 && t->pcount == before)
				break;
			if (rc == -EBADMSG) {
				/* Hand out what decoded, then report. */
				while (n < max && t->pcount > 0) {
					ev[n++] = t->pending[t->phead];
					t->phead = (t->phead + 1) % PENDING_CAP;
					t->pcount--;
				}
				return n ? n : -EBADMSG;
			}
		}
	}
	if (n == 0 && rc < 0)
		return rc;
	if (n == 0 && t->eof && t->pcount == 0)
		return -EPIPE;
	return n;
}

int trigger_set_tally(struct trigger *t, int on)
{
	on = !!on;
	if (!t->has_tally)
		return 0;
	if (t->backend == BACKEND_GPIOD && t->tally &&
	    gpiod_line_set_value(t->tally, on) < 0)
		return -errno;
	t->tally_on = on;
	return 0;
}

int trigger_tally(const struct trigger *t)
{
	return t->tally_on;
}

void trigger_counters(const struct trigger *t, int64_t *edges,
		      int64_t *bounces, int64_t *malformed)
{
	if (malformed)
		*malformed = t->malformed;
	if (edges)
		*edges = t->edges;
	if (bounces)
		*bounces = t->bounces;
}

const char *trigger_describe(const struct trigger *t)
{
	return t->desc;
}
