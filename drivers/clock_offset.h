/*
 * clock_offset.h - a sender's clock against the host's, from timestamped
 * arrivals: the one estimator of the lcm source (capture nodes), the kinect
 * source (a sensor's frame counter) and the openni2 source.
 *
 * Each sample pairs a sender time with its arrival on the host clock:
 *     host = slope * sender + offset + delay,   delay >= 0
 * (network, USB, scheduling). The least-delayed samples bound the offset
 * from above, so the estimate is a low order statistic of
 * host - slope * sender over the last CLOCK_OFFSET_WINDOW samples: the
 * k-th smallest, k = n / reject (reject 0: the minimum, NTP's clock-filter
 * minimum; reject 16: skip the lowest n/16, so that a few bogus sender
 * times ahead of the host do not drag it). slope is the drift the caller
 * knows (1.0 when it knows none; the kinect source fits one). With slope
 * 1.0 the arithmetic is exact for times below 2^53 µs.
 *
 * A plain value (embedded in the sources' fixed memory): init, add,
 * estimate. Never allocates, never fails except as said; not thread-safe.
 */
#ifndef MOCAP_CLOCK_OFFSET_H
#define MOCAP_CLOCK_OFFSET_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define CLOCK_OFFSET_WINDOW 64

struct clock_offset {
	int64_t sender[CLOCK_OFFSET_WINDOW];	/* µs on the sender's clock */
	int64_t host[CLOCK_OFFSET_WINDOW];	/* µs on the host's */
	int n, head;
};

/* Empty. Never fails. */
void clock_offset_init(struct clock_offset *c);

/* One sample: sender time and arrival, both µs. Never fails. */
void clock_offset_add(struct clock_offset *c, int64_t sender_us,
		      int64_t host_us);

/* Samples in the window (0..CLOCK_OFFSET_WINDOW). */
int clock_offset_samples(const struct clock_offset *c);

/*
 * The offset, µs (host = slope * sender + offset), into *offset_us: 0, or
 * -ENOENT without a sample.
 */
int clock_offset_estimate(const struct clock_offset *c, double slope,
			  int reject, int64_t *offset_us);

/*
 * Sender time on the host clock (slope * sender_us + the offset), µs; with
 * no sample, sender_us unchanged.
 */
int64_t clock_offset_to_host(const struct clock_offset *c, double slope,
			     int reject, int64_t sender_us);

#ifdef __cplusplus
}
#endif

#endif /* MOCAP_CLOCK_OFFSET_H */
