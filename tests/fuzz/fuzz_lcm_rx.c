/*
 * fuzz_lcm_rx.c - LCM's udpm wire as mocapd reads it (drivers/lcm_rx.h):
 * the input is a run of datagrams, each [len: 2 bytes big-endian][from: 1
 * byte: bits 0-1 which of 4 addresses, 2-5 ms since the last, 6-7 which
 * of 4 ports][len bytes], fed to one receiver kept across
 * inputs (its fragment slots and per-sender buckets carry over, as over a
 * stream), subscribed to MOCAP_CAMERA(/.+)? with two reassembly slots and
 * a budget per message and one per datagram (any_rate, any_burst, as the
 * takes' socket has). What is delivered must be on a matching channel and within
 * the message size; anything else aborts.
 */
#include <regex.h>
#include <stdlib.h>
#include <string.h>

#include "drivers/lcm_rx.h"
#include "fuzz.h"

#define MAX_MSG (256 * 1024)

static regex_t re;

static void on_msg(void *user, const struct lcm_rx_msg *m)
{
	unsigned *sum = user;

	if (m->len > MAX_MSG || strlen(m->channel) > LCM_RX_CHANNEL_MAX ||
	    regexec(&re, m->channel, 0, NULL, 0) != 0)
		abort();
	for (size_t i = 0; i < m->len; i += 97)	/* every byte is readable */
		*sum += m->data[i];
	if (m->len)
		*sum += m->data[m->len - 1];
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static struct lcm_rx *rx;
	static int64_t t = 1700000000000000;
	unsigned sum = 0;
	char err[256];

	if (!rx) {
		struct lcm_rx_options o = {
			.url = "none", .channel = "MOCAP_CAMERA(/.+)?",
			.max_msg = MAX_MSG, .frag_slots = 2,
			.peer_rate = 1000, .peer_burst = 64,
			.any_rate = 5000, .any_burst = 256,
		};

		rx = lcm_rx_open(&o, err, sizeof(err));
		if (!rx || regcomp(&re, "^(MOCAP_CAMERA(/.+)?)$",
				   REG_EXTENDED | REG_NOSUB))
			abort();
	}
	while (size >= 3) {
		size_t n = (size_t)data[0] << 8 | data[1];
		uint32_t addr = 0x0100007fu + ((uint32_t)(data[2] & 3) << 24);
		uint16_t port = (uint16_t)(4000 + (data[2] >> 6));

		t += 1000 * ((data[2] >> 2) & 0x0f);	/* time moves on */
		data += 3;
		size -= 3;
		if (n > size)
			n = size;
		lcm_rx_inject(rx, data, n, addr, port, t, on_msg, &sum);
		data += n;
		size -= n;
	}
	return (int)(sum & 0);
}
