/*
 * fuzz_webstate.c - LCM messages of any bytes as mocap-web turns them into
 * the page's texts (web/webstate.h): the first byte picks the channel
 * (skeleton, status, calibration, trigger), the rest is the message.
 * State carries across inputs (a take started by one, stopped by
 * another). Every text must be printable ASCII; anything else aborts.
 */
#include <stdlib.h>

#include "fuzz.h"
#include "web/webstate.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static const char *const channel[] = { "MOCAP_SKELETON",
		"MOCAP_STATUS", "MOCAP_CALIBRATION", "MOCAP_TRIGGER" };
	static struct webstate *w;
	static int64_t now = 1000000;

	if (!w && !(w = webstate_create()))
		abort();
	if (!size)
		return 0;
	now += 33333;
	webstate_on(w, channel[data[0] & 3], data + 1, size - 1, now);
	webstate_tick(w, now);
	for (int k = 0; k < WEBSTATE_NKINDS; k++) {
		char *t;
		size_t n;

		webstate_text(w, k, &t, &n);
		if (n > WEBSTATE_TEXT_MAX)
			abort();
		for (size_t i = 0; i < n; i++)
			if (t[i] < 0x20 || t[i] > 0x7e)
				abort();
	}
	return 0;
}
