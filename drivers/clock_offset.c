/*
 * clock_offset.c - see clock_offset.h.
 *
 * The values host - slope * sender are formed relative to the newest
 * sample (both clocks count µs since the epoch, about 2^51: relative
 * values keep the doubles' products small and, for slope 1.0, exact).
 */
#include "clock_offset.h"

#include <errno.h>
#include <math.h>
#include <string.h>

void clock_offset_init(struct clock_offset *c)
{
	memset(c, 0, sizeof(*c));
}

void clock_offset_add(struct clock_offset *c, int64_t sender_us,
		      int64_t host_us)
{
	c->sender[c->head] = sender_us;
	c->host[c->head] = host_us;
	c->head = (c->head + 1) % CLOCK_OFFSET_WINDOW;
	if (c->n < CLOCK_OFFSET_WINDOW)
		c->n++;
}

int clock_offset_samples(const struct clock_offset *c)
{
	return c->n;
}

/* The newest sample's index. */
static int newest(const struct clock_offset *c)
{
	return (c->head + CLOCK_OFFSET_WINDOW - 1) % CLOCK_OFFSET_WINDOW;
}

/*
 * The k-th smallest of (host_i - my) - slope * (sender_i - mx), mx and my
 * the newest sample's: the offset less (my - slope * mx). n > 0.
 */
static double order_statistic(const struct clock_offset *c, double slope,
			      int reject, double mx, double my)
{
	double v[CLOCK_OFFSET_WINDOW], best = INFINITY;
	int n = c->n;

	if (reject <= 0) {
		for (int i = 0; i < n; i++) {
			double o = ((double)c->host[i] - my) -
				   slope * ((double)c->sender[i] - mx);

			if (o < best)
				best = o;
		}
		return best;
	}
	/* insertion sort of at most 64 values */
	for (int i = 0; i < n; i++) {
		double x = ((double)c->host[i] - my) -
			   slope * ((double)c->sender[i] - mx);
		int k = i;

		for (; k > 0 && v[k - 1] > x; k--)
			v[k] = v[k - 1];
		v[k] = x;
	}
	return v[n / reject];
}

/* llround() of a value beyond int64 is undefined: times from outside are
 * clamped first. */
static int64_t to_int64(double x)
{
	if (!(x > -9.2e18))
		return x != x ? 0 : INT64_MIN;
	if (x > 9.2e18)
		return INT64_MAX;
	return (int64_t)llround(x);
}

int clock_offset_estimate(const struct clock_offset *c, double slope,
			  int reject, int64_t *offset_us)
{
	double mx, my;
	int last;

	if (!c->n)
		return -ENOENT;
	last = newest(c);
	mx = (double)c->sender[last];
	my = (double)c->host[last];
	*offset_us = to_int64(my + order_statistic(c, slope, reject, mx, my) -
			      slope * mx);
	return 0;
}

int64_t clock_offset_to_host(const struct clock_offset *c, double slope,
			     int reject, int64_t sender_us)
{
	double mx, my, o;
	int last;

	if (!c->n)
		return sender_us;
	last = newest(c);
	mx = (double)c->sender[last];
	my = (double)c->host[last];
	o = order_statistic(c, slope, reject, mx, my);
	if (sender_us == c->sender[last])
		return to_int64(my + o);
	return to_int64(my + o + slope * ((double)sender_us - mx));
}
