/*
 * clock.h - the two clocks mocapd uses, in microseconds.
 *
 * CLOCK_MONOTONIC for deadlines and pacing (never jumps); CLOCK_REALTIME
 * for capture times (utime: µs since the Unix epoch, what LCM messages
 * carry). Header-only; never fails, never allocates.
 */
#ifndef MOCAP_CLOCK_H
#define MOCAP_CLOCK_H

#include <stdint.h>
#include <time.h>

static inline int64_t clock_us(clockid_t id)
{
	struct timespec ts;

	clock_gettime(id, &ts);
	return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static inline int64_t mono_us(void)
{
	return clock_us(CLOCK_MONOTONIC);
}

static inline int64_t real_us(void)
{
	return clock_us(CLOCK_REALTIME);
}

#endif /* MOCAP_CLOCK_H */
