/*
 * trigger.h - take start/stop from a GPIO line (a button or a studio sync
 * line), through libgpiod 1.6 (the 1.x API that Debian 12 ships).
 *
 * One object watches one input line. Its fd joins the caller's poll()
 * loop (no thread, no polling); when the fd is readable, trigger_read()
 * turns the pending edges into actions (start, stop, toggle a take).
 * Optionally a second line is driven as a tally light, high while the
 * caller says a take is recording.
 *
 * Two back ends share the edge logic (active-low, debounce, edge->action):
 *  - libgpiod: chip by path, name, label or number ("gpiochip0",
 *    "/dev/gpiochip0", "pinctrl-bcm2711", "0"), line by name or offset.
 *  - an edge source the caller controls: text lines "<ns> <level>\n"
 *    read from a pipe or FIFO, <ns> a CLOCK_MONOTONIC time in nanoseconds
 *    (or "-" for "now") and <level> the physical level after the edge
 *    (1 rising, 0 falling). chip = "fifo:/path" selects it from the
 *    config (for system tests of the daemon; the FIFO is created, mode
 *    0620, if absent); trigger_open_fd() hands it an fd directly (unit
 *    tests).
 *
 * Edge logic (the same for both back ends, so the tests exercise what
 * the board runs):
 *  - Both physical edges are always requested from the kernel without
 *    GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW: whether the kernel's v1 uAPI
 *    inverts edge types for active-low lines changed between kernels, so
 *    the inversion is done here, once. "Rising" below is the logical edge:
 *    the line becoming active (for active_low, the pin going low).
 *  - Debounce: an edge is bounce, and ignored, when the previous physical
 *    edge is less than debounce_ms before it. The first edge after a
 *    quiet spell is accepted at once (no added latency: its timestamp is
 *    the time engines line up on). If bounce settled at a level other
 *    than the last accepted one (a glitch shorter than debounce_ms), that
 *    settled change is delivered, with its own timestamp, before the next
 *    edge: the logic never loses track of the line's level.
 *  - An accepted edge whose level equals the current accepted level
 *    (a missed edge in between) changes nothing.
 *  - Each accepted logical edge yields its configured action
 *    (on_rising / on_falling); TRIGGER_ACTION_NONE yields nothing.
 *
 * Error convention (whole project): functions return 0 or a count on
 * success, a negative errno value on failure; constructors return NULL and
 * write a message naming the chip, line or key and the reason into err.
 * Nothing here logs.
 *
 * Threading: an object belongs to the thread that opened it (the main
 * loop). No function blocks; nothing allocates after trigger_open*().
 */
#ifndef MOCAP_TRIGGER_H
#define MOCAP_TRIGGER_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Actions; the values are trigger_t's ACTION_* (lcm_types/trigger_t.lcm). */
enum trigger_action {
	TRIGGER_ACTION_NONE = 0,
	TRIGGER_ACTION_START = 1,
	TRIGGER_ACTION_STOP = 2,
	TRIGGER_ACTION_TOGGLE = 3,
};

/* Logical edges. */
enum trigger_edge {
	TRIGGER_EDGE_RISING = 1,
	TRIGGER_EDGE_FALLING = 2,
	TRIGGER_EDGE_BOTH = 3,
};

/* Input bias (pull resistors), where the chip supports it. */
enum trigger_bias {
	TRIGGER_BIAS_AS_IS = 0,
	TRIGGER_BIAS_DISABLE = 1,
	TRIGGER_BIAS_PULL_UP = 2,
	TRIGGER_BIAS_PULL_DOWN = 3,
};

/*
 * Configuration. Strings are borrowed for the duration of trigger_open*()
 * only. trigger_config_default() fills the defaults shown.
 */
struct trigger_config {
	const char *chip;	/* "gpiochip0" | "/dev/gpiochip0" | label |
				   number | "fifo:/path" (edge source) */
	const char *line;	/* line name, or NULL to use `offset` */
	int offset;		/* line offset on the chip (line == NULL) */
	int active_low;		/* 1: the line is active when low (button to
				   ground with a pull-up) */
	int bias;		/* enum trigger_bias; default AS_IS */
	int debounce_ms;	/* 0..1000; default 20 */
	int on_rising;		/* enum trigger_action; default TOGGLE */
	int on_falling;		/* enum trigger_action; default NONE */
	/* Tally output, high (active) while recording; NULL/-1: none. */
	const char *tally_line;	/* name on the same chip, or NULL */
	int tally_offset;	/* offset on the same chip, -1 for none */
	int tally_active_low;	/* 1: drive low for "on" */
	const char *consumer;	/* label the kernel shows; default "mocapd" */
};

/* One action, produced by trigger_read(). */
struct trigger_event {
	int action;		/* enum trigger_action, never NONE */
	int edge;		/* TRIGGER_EDGE_RISING or _FALLING (logical) */
	int64_t mono_ns;	/* edge time, CLOCK_MONOTONIC ns */
	int64_t utime;		/* edge time, µs since the Unix epoch */
};

/*
 * What an action means now: TOGGLE becomes STOP while recording and START
 * otherwise; START while recording and STOP while idle become NONE (the
 * take is already in that state). Never fails.
 */
int trigger_resolve(int action, int recording);

/* Fill *cfg with the defaults above (chip "gpiochip0", offset 0). */
void trigger_config_default(struct trigger_config *cfg);

/*
 * Config-value parsers for conf.c: "rising" | "falling" | "both";
 * "start" | "stop" | "toggle" | "none"; "as-is" | "disable" | "pull-up" |
 * "pull-down". Return 0, or -EINVAL for anything else.
 */
int trigger_parse_edge(const char *s, int *edge);
int trigger_parse_action(const char *s, int *action);
int trigger_parse_bias(const char *s, int *bias);

/*
 * Map "edge = rising|falling|both" plus "action = ..." onto on_rising /
 * on_falling: rising -> (action, none); falling -> (none, action);
 * both -> (action, action), except that both + start|stop means "record
 * while active": (start, stop). Returns 0 or -EINVAL.
 */
int trigger_config_set_edges(struct trigger_config *cfg, int edge,
			     int action);

/*
 * Open the line named by cfg (libgpiod, or the "fifo:" edge source), and
 * the tally line when configured (driven inactive). Returns the object,
 * freed with trigger_close(), or NULL with the reason in err, e.g.
 * "gpio: cannot open chip 'gpiochip0': No such file or directory".
 */
struct trigger *trigger_open(const struct trigger_config *cfg, char *err,
			     size_t errlen);

/*
 * Open the edge-source back end on fd (a pipe or FIFO read end carrying
 * "<ns> <level>\n" lines; the object owns fd and closes it). The tally is
 * kept in memory only (trigger_tally() reads it). initial_level is the
 * physical level before the first edge (0 or 1), or -1 for unknown.
 */
struct trigger *trigger_open_fd(const struct trigger_config *cfg, int fd,
				int initial_level, char *err, size_t errlen);

/* Close the lines and free the object. Accepts NULL. */
void trigger_close(struct trigger *t);

/*
 * The fd to poll for POLLIN; valid until trigger_close(). Never fails.
 */
int trigger_fd(const struct trigger *t);

/*
 * Read every pending edge without blocking and store up to max resulting
 * actions in ev[] (edges beyond max are kept for the next call). Returns
 * the number of actions (0 when all edges were bounce or NONE), or a
 * negative errno (-EIO from the line; -EBADMSG on a malformed edge-source
 * line, which is skipped; the next call goes on).
 */
int trigger_read(struct trigger *t, struct trigger_event *ev, int max);

/*
 * Drive the tally line: on != 0 while a take is recording. Returns 0, or a
 * negative errno from the line. Without a tally line it does nothing and
 * returns 0.
 */
int trigger_set_tally(struct trigger *t, int on);

/* The tally state last set (0/1). Never fails. */
int trigger_tally(const struct trigger *t);

/*
 * Edges seen, edges dismissed as bounce, and malformed edge-source lines
 * since open (any pointer may be NULL). Never fails.
 */
void trigger_counters(const struct trigger *t, int64_t *edges,
		      int64_t *bounces, int64_t *malformed);

/* "gpiochip0 line 17 (BUTTON)" or "fifo:/path": for logs. Borrowed,
 * valid until trigger_close(). */
const char *trigger_describe(const struct trigger *t);

#ifdef __cplusplus
}
#endif

#endif /* MOCAP_TRIGGER_H */
