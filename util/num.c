/*
 * num.c - see num.h.
 */
#include "num.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

static const char *skip_blanks(const char *p)
{
	while (*p == ' ' || *p == '\t')
		p++;
	return p;
}

/* Base 16 after "0x" (past an optional sign), else 10. */
static int base_of(const char *p)
{
	p = skip_blanks(p);
	if (*p == '+' || *p == '-')
		p++;
	return p[0] == '0' && (p[1] == 'x' || p[1] == 'X') ? 16 : 10;
}

int num_int(const char *s, int64_t lo, int64_t hi, int64_t *out)
{
	char *end;
	long long v;

	if (!s)
		return -EINVAL;
	errno = 0;
	v = strtoll(s, &end, base_of(s));
	if (end == s || *skip_blanks(end))
		return -EINVAL;
	if (errno == ERANGE || v < lo || v > hi)
		return -ERANGE;
	*out = v;
	return 0;
}

int num_uint64(const char *s, uint64_t *out)
{
	char *end;
	unsigned long long v;
	const char *p;

	if (!s)
		return -EINVAL;
	p = skip_blanks(s);
	if (*p == '-' || *p == '+')
		return -EINVAL;
	errno = 0;
	v = strtoull(p, &end, base_of(p));
	if (end == p || *skip_blanks(end))
		return -EINVAL;
	if (errno == ERANGE)
		return -ERANGE;
	*out = v;
	return 0;
}

/* A double at *p, the end in *end. 0, -EINVAL, -ERANGE. */
static int one_double(const char *p, double lo, double hi, double *out,
		      char **end)
{
	double d;

	errno = 0;
	d = strtod(p, end);
	if (*end == p)
		return -EINVAL;
	if (errno == ERANGE || !isfinite(d) || d < lo || d > hi)
		return -ERANGE;
	*out = d;
	return 0;
}

int num_double(const char *s, double lo, double hi, double *out)
{
	char *end;
	double d;
	int rc;

	if (!s)
		return -EINVAL;
	rc = one_double(s, lo, hi, &d, &end);
	if (end == s || *skip_blanks(end))
		return -EINVAL;
	if (rc < 0)
		return rc;
	*out = d;
	return 0;
}

int num_bool(const char *s, int *out)
{
	static const char *const yes[] = { "1", "yes", "true", "on" };
	static const char *const no[] = { "0", "no", "false", "off" };
	char w[8];
	size_t n;

	if (!s)
		return -EINVAL;
	s = skip_blanks(s);
	n = strcspn(s, " \t");
	if (n >= sizeof(w) || *skip_blanks(s + n))
		return -EINVAL;
	memcpy(w, s, n);
	w[n] = '\0';
	for (size_t i = 0; i < sizeof(yes) / sizeof(yes[0]); i++) {
		if (!strcasecmp(w, yes[i])) {
			*out = 1;
			return 0;
		}
		if (!strcasecmp(w, no[i])) {
			*out = 0;
			return 0;
		}
	}
	return -EINVAL;
}

int num_list(const char *s, double lo, double hi, double *out, int max,
	     int *n)
{
	double tmp;
	const char *p = s;
	int k = 0, rc, range = 0;

	if (!s)
		return -EINVAL;
	for (;;) {
		char *end;

		if (k >= max)
			return -EINVAL;
		rc = one_double(p, lo, hi, &tmp, &end);
		if (end == p)
			return -EINVAL;
		if (rc < 0)
			range = 1;
		else
			out[k] = tmp;
		k++;
		p = skip_blanks(end);
		if (!*p)
			break;
		if (*p != ',')
			return -EINVAL;
		p++;
	}
	if (range)
		return -ERANGE;
	*n = k;
	return 0;
}
