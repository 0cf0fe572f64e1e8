/*
 * webconf.h - mocap-web's configuration: [web] of one INI file (inih),
 * then flags that override it.
 *
 *   [web]
 *   listen = 127.0.0.1     address to bind (loopback by default; 0.0.0.0 or
 *                          a LAN address only by explicit choice)
 *   port = 8080
 *   lcm_url = udpm://239.255.76.67:7667?ttl=0
 *   root = /usr/local/share/mocapd/web   the page's files
 *   controls = no          yes: the page may start and stop takes
 *   token = ...            needed by controls; required when controls =
 *                          yes and listen is not loopback (16..128 bytes,
 *                          printable, no blanks)
 *   command_key_file =     sign MOCAP_TRIGGER requests (daemon/cmdauth.h)
 *   max_clients = 32       WebSocket clients at once (1..256)
 *
 * A plain value, no allocation. Errors: 0 or a negative errno, with text
 * naming the file, line, key, the value found and what was expected.
 */
#ifndef MOCAP_WEBCONF_H
#define MOCAP_WEBCONF_H

#include <stddef.h>

#include "../daemon/cmdauth.h"

#ifdef __cplusplus
extern "C" {
#endif

#define WEBCONF_LEN 512
#define WEBCONF_TOKEN_MIN 16
#define WEBCONF_TOKEN_MAX 128

struct webconf {
	char path[WEBCONF_LEN];		/* file it came from, "" for none */
	char listen[64];
	int port;
	char lcm_url[WEBCONF_LEN];
	char root[WEBCONF_LEN];
	int controls;
	char token[WEBCONF_TOKEN_MAX + 1];	/* "" = none */
	char command_key_file[WEBCONF_LEN];
	struct cmdauth_key command_key;
	int max_clients;
};

/* Defaults (root under prefix/share/mocapd/web). Never fails. */
void webconf_default(struct webconf *c, const char *prefix);

/* One key: 0, -ENOENT (unknown key) or -EINVAL with why. */
int webconf_set(struct webconf *c, const char *key, const char *value,
		char *why, size_t whylen);

/* Parse the file into c (over its current values): 0 or -errno with err. */
int webconf_load(const char *path, struct webconf *c, char *err,
		 size_t errlen);

/* The whole: token rules, key file read. 0 or -EINVAL with err. */
int webconf_check(struct webconf *c, char *err, size_t errlen);

/* 1 when addr is a loopback address (127.0.0.0/8, ::1, ::ffff:127.x). */
int webconf_is_loopback(const char *addr);

#ifdef __cplusplus
}
#endif

#endif
