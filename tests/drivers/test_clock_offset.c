/*
 * test_clock_offset.c - the one clock-offset estimator
 * (drivers/clock_offset.h) against known offsets and delays: the minimum,
 * the n/16-th order statistic, a known drift, the window, exactness at
 * epoch-sized times.
 */
#include <errno.h>
#include <stdint.h>

#include "drivers/clock_offset.h"
#include "tests/harness.h"

#define T0 1767225600000000LL	/* 2026-01-01, µs since the epoch */

static uint64_t rng;

static int64_t delay_us(void)	/* 200 .. 4200 µs */
{
	rng = rng * 6364136223846793005ULL + 1442695040888963407ULL;
	return 200 + (int64_t)((rng >> 33) % 4001);
}

int main(void)
{
	struct clock_offset c;
	int64_t off = 0, d[200], truth = 5000, lo;

	rng = test_seed();
	clock_offset_init(&c);
	CHECK(clock_offset_estimate(&c, 1.0, 0, &off) == -ENOENT,
	      "no sample: -ENOENT");
	CHECK(clock_offset_to_host(&c, 1.0, 0, 123) == 123,
	      "no sample: the time unchanged");
	for (int i = 0; i < 200; i++) {
		int64_t sender = T0 + i * 33333LL;

		d[i] = delay_us();
		clock_offset_add(&c, sender, sender + truth + d[i]);
	}
	CHECK(clock_offset_samples(&c) == CLOCK_OFFSET_WINDOW,
	      "the window keeps the last %d samples", CLOCK_OFFSET_WINDOW);
	lo = d[200 - CLOCK_OFFSET_WINDOW];
	for (int i = 200 - CLOCK_OFFSET_WINDOW; i < 200; i++)
		if (d[i] < lo)
			lo = d[i];
	CHECK(clock_offset_estimate(&c, 1.0, 0, &off) == 0 &&
		      off == truth + lo,
	      "reject 0: the least-delayed sample of the window, exactly "
	      "(%lld = %lld + %lld)", (long long)off, (long long)truth,
	      (long long)lo);
	{
		int64_t w[CLOCK_OFFSET_WINDOW];
		int n = CLOCK_OFFSET_WINDOW;

		for (int i = 0; i < n; i++) {	/* sorted copy */
			int64_t x = d[200 - n + i];
			int k = i;

			for (; k > 0 && w[k - 1] > x; k--)
				w[k] = w[k - 1];
			w[k] = x;
		}
		CHECK(clock_offset_estimate(&c, 1.0, 16, &off) == 0 &&
			      off == truth + w[n / 16],
		      "reject 16: the (n/16)-th smallest (%lld)",
		      (long long)off);
	}
	CHECK(clock_offset_to_host(&c, 1.0, 0, T0 + 199 * 33333LL) ==
		      T0 + 199 * 33333LL + truth + lo,
	      "the newest sender time maps to its host time");
	/* A sensor clock 100 ppm fast, counting from 0, and a known slope. */
	clock_offset_init(&c);
	for (int i = 0; i < 100; i++) {
		int64_t dev = i * 33333LL;
		int64_t host = T0 + (int64_t)(dev * (1 + 100e-6)) + 300;

		clock_offset_add(&c, dev, host);
	}
	CHECK(clock_offset_estimate(&c, 1 + 100e-6, 0, &off) == 0 &&
		      off >= T0 + 299 && off <= T0 + 301,
	      "with the drift known the offset is the intercept (%lld)",
	      (long long)(off - T0));
	return test_done();
}
