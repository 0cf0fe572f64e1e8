/*
 * cmdauth.c - see cmdauth.h.
 */
#include "cmdauth.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

#include <sodium.h>

#include "../util/sat.h"

static const char *const names[CMDAUTH_NRESULTS] = {
	"ok", "unsigned", "bad mac", "stale", "replayed",
};

const char *cmdauth_result_name(int result)
{
	return result >= 0 && result < CMDAUTH_NRESULTS ? names[result] : "?";
}

static int hexval(int ch)
{
	if (ch >= '0' && ch <= '9')
		return ch - '0';
	if (ch >= 'a' && ch <= 'f')
		return ch - 'a' + 10;
	if (ch >= 'A' && ch <= 'F')
		return ch - 'A' + 10;
	return -1;
}

int cmdauth_key_parse(const char *hex, struct cmdauth_key *key)
{
	uint8_t k[CMDAUTH_KEY_LEN];
	size_t i = 0, n = 0;

	while (hex[i] == ' ' || hex[i] == '\t')
		i++;
	for (; n < 2 * CMDAUTH_KEY_LEN; n++, i++) {
		int v = hexval((unsigned char)hex[i]);

		if (v < 0)
			return -EINVAL;
		if (n % 2)
			k[n / 2] = (uint8_t)(k[n / 2] | v);
		else
			k[n / 2] = (uint8_t)(v << 4);
	}
	while (hex[i] == ' ' || hex[i] == '\t' || hex[i] == '\n' ||
	       hex[i] == '\r')
		i++;
	if (hex[i])
		return -EINVAL;
	memcpy(key->k, k, sizeof(k));
	key->set = 1;
	sodium_memzero(k, sizeof(k));
	return 0;
}

int cmdauth_key_load(const char *path, struct cmdauth_key *key, char *err,
		     size_t errlen)
{
	char buf[160];
	size_t n;
	FILE *f = fopen(path, "r");
	int rc;

	if (!f) {
		rc = -errno;
		snprintf(err, errlen, "command_key_file '%s': %s", path,
			 strerror(-rc));
		return rc;
	}
	n = fread(buf, 1, sizeof(buf) - 1, f);
	fclose(f);
	buf[n] = '\0';
	rc = n < sizeof(buf) - 1 ? cmdauth_key_parse(buf, key) : -EINVAL;
	sodium_memzero(buf, sizeof(buf));
	if (rc < 0)
		snprintf(err, errlen, "command_key_file '%s': expected 64 hex "
			 "digits (a 32-byte key, e.g. from 'head -c 32 "
			 "/dev/urandom | xxd -p -c 32')", path);
	return rc;
}

/* HMAC-SHA256 of m encoded with a zero mac. */
static int mac_of(const struct cmdauth_key *key, const mocap_trigger_t *m,
		  uint8_t out[CMDAUTH_MAC_LEN])
{
	mocap_trigger_t z = *m;
	uint8_t buf[128];
	int n;

	if (sodium_init() < 0)
		return -EINVAL;
	memset(z.mac, 0, sizeof(z.mac));
	n = mocap_trigger_t_encode(buf, 0, (int)sizeof(buf), &z);
	if (n < 0)
		return -EINVAL;
	crypto_auth_hmacsha256(out, buf, (unsigned long long)n, key->k);
	return 0;
}

int cmdauth_sign(const struct cmdauth_key *key, mocap_trigger_t *m)
{
	uint8_t mac[CMDAUTH_MAC_LEN];

	if (mac_of(key, m, mac) < 0)
		return -EINVAL;
	memcpy(m->mac, mac, sizeof(mac));
	return 0;
}

int cmdauth_verify(const struct cmdauth_key *key, struct cmdauth_replay *r,
		   const mocap_trigger_t *m, int64_t now_real)
{
	static const uint8_t zero[CMDAUTH_MAC_LEN];
	uint8_t mac[CMDAUTH_MAC_LEN];

	if (!memcmp(m->mac, zero, sizeof(zero)))
		return CMDAUTH_UNSIGNED;
	if (mac_of(key, m, mac) < 0 || crypto_verify_32(mac, m->mac) != 0)
		return CMDAUTH_BAD_MAC;
	if (sat_absdiff64(m->utime, now_real) > CMDAUTH_WINDOW_US)
		return CMDAUTH_STALE;
	if (m->counter <= r->last_counter)
		return CMDAUTH_REPLAYED;
	r->last_counter = m->counter;
	return CMDAUTH_OK;
}
