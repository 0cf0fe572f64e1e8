/*
 * test_cmdauth.c - authenticated commands (daemon/cmdauth.h): a key file
 * of 64 hex digits and nothing else; a signed request verifies, and the
 * same request replayed, any byte of it changed, another key, no mac or a
 * utime outside the 30 s window (the ends of int64 too) does not.
 * tests/system/test_command_auth.sh checks the mac against Python's hmac.
 */
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "daemon/cmdauth.h"
#include "tests/harness.h"

#define NOW 1765000000000000LL
#define HEX "000102030405060708090a0b0c0d0e0f" \
	    "101112131415161718191a1b1c1d1e1f"

static mocap_trigger_t request(int64_t counter, int64_t utime)
{
	mocap_trigger_t m;

	memset(&m, 0, sizeof(m));
	m.utime = utime;
	m.kind = MOCAP_TRIGGER_T_KIND_REQUEST;
	m.source = MOCAP_TRIGGER_T_SOURCE_LCM;
	m.action = MOCAP_TRIGGER_T_ACTION_START;
	m.counter = counter;
	return m;
}

int main(void)
{
	struct cmdauth_key key = { 0 }, other = { 0 };
	struct cmdauth_replay r = { 0 };
	mocap_trigger_t m, x;
	char path[] = "/tmp/test_cmdauth.XXXXXX", err[600];
	int fd, rc, all = 1;

	CHECK(cmdauth_key_parse(HEX, &key) == 0 && key.set && key.k[0] == 0 &&
	      key.k[31] == 0x1f, "64 hex digits parse into the key");
	CHECK(cmdauth_key_parse(" " HEX "\n", &other) == 0,
	      "blanks and a newline around them are allowed");
	CHECK(cmdauth_key_parse("00", &other) < 0 &&
	      cmdauth_key_parse(HEX "00", &other) < 0 &&
	      cmdauth_key_parse("zz" HEX, &other) < 0,
	      "too short, too long, not hex: refused");
	fd = mkstemp(path);
	if (fd >= 0) {
		if (write(fd, "secret\n", 7) != 7)
			fd = -1;
		close(fd);
	}
	rc = cmdauth_key_load(path, &other, err, sizeof(err));
	CHECK(rc < 0 && strstr(err, path) && strstr(err, "64 hex digits"),
	      "a key file without a key: refused, naming it: %s", err);
	unlink(path);
	rc = cmdauth_key_load("/nonexistent/key", &other, err, sizeof(err));
	CHECK(rc < 0 && strstr(err, "/nonexistent/key"),
	      "a missing key file: %s", err);

	m = request(1, NOW);
	CHECK(cmdauth_verify(&key, &r, &m, NOW) == CMDAUTH_UNSIGNED,
	      "no mac: unsigned");
	CHECK(cmdauth_sign(&key, &m) == 0, "sign");
	x = m;
	CHECK(cmdauth_verify(&key, &r, &x, NOW + 1000) == CMDAUTH_OK &&
	      r.last_counter == 1, "signed: accepted");
	CHECK(cmdauth_verify(&key, &r, &x, NOW + 2000) == CMDAUTH_REPLAYED,
	      "the same request again: replayed");
	/* each field changed after signing breaks the mac */
	for (int f = 0; f < 6; f++) {
		x = request(10 + f, NOW);
		cmdauth_sign(&key, &x);
		switch (f) {
		case 0: x.utime++; break;
		case 1: x.action = MOCAP_TRIGGER_T_ACTION_STOP; break;
		case 2: x.counter++; break;
		case 3: x.take = 7; break;
		case 4: x.frame = 9; break;
		case 5: x.mac[17] ^= 1; break;
		}
		all &= cmdauth_verify(&key, &r, &x, NOW) == CMDAUTH_BAD_MAC;
	}
	CHECK(all, "utime, action, counter, take, frame or a mac bit changed: "
	      "bad mac");
	cmdauth_key_parse("ff0102030405060708090a0b0c0d0e0f"
			  "101112131415161718191a1b1c1d1e1f", &other);
	x = request(20, NOW);
	cmdauth_sign(&other, &x);
	CHECK(cmdauth_verify(&key, &r, &x, NOW) == CMDAUTH_BAD_MAC,
	      "signed with another key: bad mac");
	x = request(21, NOW - 31000000);
	cmdauth_sign(&key, &x);
	CHECK(cmdauth_verify(&key, &r, &x, NOW) == CMDAUTH_STALE,
	      "dated 31 s ago: stale");
	x = request(22, INT64_MIN);
	cmdauth_sign(&key, &x);
	CHECK(cmdauth_verify(&key, &r, &x, NOW) == CMDAUTH_STALE,
	      "dated INT64_MIN: stale, no overflow");
	x = request(23, NOW + 29000000);
	cmdauth_sign(&key, &x);
	CHECK(cmdauth_verify(&key, &r, &x, NOW) == CMDAUTH_OK &&
	      r.last_counter == 23, "29 s ahead, a higher counter: accepted");
	x = request(5, NOW);
	cmdauth_sign(&key, &x);
	CHECK(cmdauth_verify(&key, &r, &x, NOW) == CMDAUTH_REPLAYED,
	      "a lower counter, even freshly signed: replayed");
	CHECK(!strcmp(cmdauth_result_name(CMDAUTH_BAD_MAC), "bad mac") &&
	      !strcmp(cmdauth_result_name(42), "?"), "result names");
	return test_done();
}
