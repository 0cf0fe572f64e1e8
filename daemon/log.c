/*
 * log.c - see log.h.
 */
#include "log.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static struct {
	const char *name;
	int level;
} g_log = { "mocapd", LOG_LEVEL_INFO };

void log_init(const char *name, int level)
{
	g_log.name = name;
	g_log.level = level;
}

void log_set_level(int level)
{
	g_log.level = level;
}

int log_level_parse(const char *s, int *level)
{
	static const struct { const char *name; int level; } names[] = {
		{ "err", LOG_LEVEL_ERR }, { "error", LOG_LEVEL_ERR },
		{ "warning", LOG_LEVEL_WARNING }, { "info", LOG_LEVEL_INFO },
		{ "debug", LOG_LEVEL_DEBUG },
	};

	for (size_t i = 0; i < sizeof(names) / sizeof(names[0]); i++) {
		if (strcmp(s, names[i].name) == 0) {
			*level = names[i].level;
			return 0;
		}
	}
	return -EINVAL;
}

static void vlog(int level, int with_errno, const char *fmt, va_list ap)
{
	int saved = errno;
	char msg[1024];

	if (level > g_log.level) {
		errno = saved;
		return;
	}
	vsnprintf(msg, sizeof(msg), fmt, ap);
	if (with_errno)
		fprintf(stderr, "<%d>%s: %s: %s\n", level, g_log.name, msg,
			strerror(saved));
	else
		fprintf(stderr, "<%d>%s: %s\n", level, g_log.name, msg);
	fflush(stderr);
	errno = saved;
}

#define LOG_FN(fn, level, with_errno)              \
	void fn(const char *fmt, ...)              \
	{                                          \
		va_list ap;                        \
		va_start(ap, fmt);                 \
		vlog(level, with_errno, fmt, ap);  \
		va_end(ap);                        \
	}

LOG_FN(log_warn, LOG_LEVEL_WARNING, 1)
LOG_FN(log_warnx, LOG_LEVEL_WARNING, 0)
LOG_FN(log_info, LOG_LEVEL_INFO, 0)
LOG_FN(log_debug, LOG_LEVEL_DEBUG, 0)
LOG_FN(log_err, LOG_LEVEL_ERR, 0)

void fatal(const char *fmt, ...)
{
	va_list ap;

	va_start(ap, fmt);
	vlog(LOG_LEVEL_ERR, 1, fmt, ap);
	va_end(ap);
	exit(1);
}

void fatalx(const char *fmt, ...)
{
	va_list ap;

	va_start(ap, fmt);
	vlog(LOG_LEVEL_ERR, 0, fmt, ap);
	va_end(ap);
	exit(1);
}
