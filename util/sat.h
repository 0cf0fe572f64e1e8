/*
 * sat.h - saturating int64 arithmetic for times that come from outside
 * (a frame's utime off the network or out of a file): never signed
 * overflow (undefined behaviour), the result clamped to INT64_MIN..MAX.
 *
 * Header-only, C11 and C++17. Never fails, never allocates.
 */
#ifndef MOCAP_SAT_H
#define MOCAP_SAT_H

#include <stdint.h>

static inline int64_t sat_add64(int64_t a, int64_t b)
{
	int64_t r;

	if (__builtin_add_overflow(a, b, &r))
		return b > 0 ? INT64_MAX : INT64_MIN;
	return r;
}

static inline int64_t sat_sub64(int64_t a, int64_t b)
{
	int64_t r;

	if (__builtin_sub_overflow(a, b, &r))
		return b < 0 ? INT64_MAX : INT64_MIN;
	return r;
}

/* |a - b|, saturated. */
static inline int64_t sat_absdiff64(int64_t a, int64_t b)
{
	int64_t d = sat_sub64(a, b);

	if (d == INT64_MIN)
		return INT64_MAX;
	return d < 0 ? -d : d;
}

#endif /* MOCAP_SAT_H */
