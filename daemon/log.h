/*
 * log.h - a tiny logger in the shape of OpenBSD's log.c.
 *
 * Writes to stderr, one line per message, prefixed with the syslog priority
 * in angle brackets ("<3>mocapd: ...") so journald keeps the levels when the
 * daemon runs under systemd. Only daemon/ logs; libraries return errors.
 * errno is preserved by every function. log_debug is compiled in and gated
 * by the verbosity. Not async-signal-safe: never call from a handler.
 * The logger's state is the one static struct of this module.
 */
#ifndef MOCAP_LOG_H
#define MOCAP_LOG_H

enum log_level {
	LOG_LEVEL_ERR = 3,
	LOG_LEVEL_WARNING = 4,
	LOG_LEVEL_INFO = 6,
	LOG_LEVEL_DEBUG = 7,
};

/* name: program name in each line; level: most verbose level printed. */
void log_init(const char *name, int level);
void log_set_level(int level);
/* Parse "err", "warning", "info" or "debug". 0 or -EINVAL. */
int log_level_parse(const char *s, int *level);

void log_warn(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
void log_warnx(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
void log_info(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
void log_debug(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
/* log_err: an error that the caller handles (no exit). */
void log_err(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
/* Only daemon/main.c may call these: log at error level and exit(1). */
void fatal(const char *fmt, ...)
	__attribute__((format(printf, 1, 2), noreturn));
void fatalx(const char *fmt, ...)
	__attribute__((format(printf, 1, 2), noreturn));

#endif /* MOCAP_LOG_H */
