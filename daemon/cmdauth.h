/*
 * cmdauth.h - authenticated commands on MOCAP_TRIGGER (issue 13): an
 * HMAC-SHA256 (libsodium's crypto_auth_hmacsha256, the standard HMAC, so
 * any client can compute it, e.g. Python's hmac module) under a 32-byte
 * key, over the trigger_t encoded with its mac all zero; a counter that
 * strictly grows and a utime near the receiver's clock against replay.
 *
 * A plain value (struct cmdauth_key, struct cmdauth_replay), no
 * allocation; not thread-safe. Key files hold the key as 64 hex digits
 * (blanks and a newline around them allowed). Errors: 0 or a negative
 * errno; text naming the file and what was expected in err.
 */
#ifndef MOCAP_CMDAUTH_H
#define MOCAP_CMDAUTH_H

#include <stddef.h>
#include <stdint.h>

#include "mocap_trigger_t.h"

#define CMDAUTH_KEY_LEN 32
#define CMDAUTH_MAC_LEN 32
/* a request's utime must be within this of the receiver's clock, µs */
#define CMDAUTH_WINDOW_US 30000000

struct cmdauth_key {
	int set;			/* 0: no key configured */
	uint8_t k[CMDAUTH_KEY_LEN];
};

/* Why a request is refused. */
enum cmdauth_result {
	CMDAUTH_OK = 0,
	CMDAUTH_UNSIGNED,	/* no mac, and a key is set */
	CMDAUTH_BAD_MAC,	/* forged, or another key */
	CMDAUTH_STALE,		/* utime outside the window */
	CMDAUTH_REPLAYED,	/* counter not above the last accepted */
	CMDAUTH_NRESULTS
};

/* The replay state of a receiver: the last counter accepted. */
struct cmdauth_replay {
	int64_t last_counter;
};

/* 64 hex digits into *key: 0 or -EINVAL. */
int cmdauth_key_parse(const char *hex, struct cmdauth_key *key);

/* Read a key file: 0, or -errno with err naming the file. */
int cmdauth_key_load(const char *path, struct cmdauth_key *key, char *err,
		     size_t errlen);

/* Set m->mac under key (m->counter as the caller set it). 0 or -EINVAL
 * (libsodium could not start). */
int cmdauth_sign(const struct cmdauth_key *key, mocap_trigger_t *m);

/*
 * Check m against key (which must be set) and the replay state at now_real
 * (CLOCK_REALTIME µs); on CMDAUTH_OK the state moves on. Returns an enum
 * cmdauth_result.
 */
int cmdauth_verify(const struct cmdauth_key *key, struct cmdauth_replay *r,
		   const mocap_trigger_t *m, int64_t now_real);

/* "ok", "unsigned", "bad mac", "stale", "replayed". Static text. */
const char *cmdauth_result_name(int result);

#endif /* MOCAP_CMDAUTH_H */
