/*
 * fuzz_trigger.c - a MOCAP_TRIGGER request from the network, as mocapd's
 * takes take it (daemon/takes.c on_request): the generated fixed-size
 * decoder on the raw bytes, then, half the time, the HMAC check and the
 * replay state under a fixed key (daemon/cmdauth.h). The receiver's clock
 * comes from the input too, so utime and counter meet every edge of the
 * window arithmetic.
 */
#include <string.h>

#include "daemon/cmdauth.h"
#include "fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static struct cmdauth_key key;
	static struct cmdauth_replay r;
	mocap_trigger_t m;
	int64_t now = 0;

	if (!key.set)
		cmdauth_key_parse("000102030405060708090a0b0c0d0e0f"
				  "101112131415161718191a1b1c1d1e1f", &key);
	if (size > (size_t)INT32_MAX)
		return 0;
	if (mocap_trigger_t_decode(data, 0, (int)size, &m) != (int)size)
		return 0;
	if (size && data[size - 1] & 1)
		now = m.utime ^ (int64_t)data[size - 1] << 20;
	cmdauth_verify(&key, &r, &m, now);
	if (size && data[size - 1] & 2) {
		/* a request we signed, then the same again: the replay path */
		cmdauth_sign(&key, &m);
		cmdauth_verify(&key, &r, &m, m.utime);
		cmdauth_verify(&key, &r, &m, m.utime);
	}
	return 0;
}
