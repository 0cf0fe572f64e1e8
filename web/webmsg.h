/*
 * webmsg.h - what a browser may say to mocap-web over its WebSocket, and
 * whether it may: one JSON object of string values, at most
 * WEBMSG_MAX bytes, e.g. {"cmd":"start","token":"..."}.
 *
 *   cmd   "start" | "stop" (takes: controls) | "hello" (read-only: the
 *         server answers with its hello again)
 *   token the [web] token, when controls need one
 *
 * Anything else (not an object, a value that is not a string, an unknown
 * key or command, escapes other than \" and \\, bytes after the object,
 * too long) is refused with a reason. Pure functions of their input: no
 * allocation, no state, callable from any thread.
 */
#ifndef MOCAP_WEBMSG_H
#define MOCAP_WEBMSG_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define WEBMSG_MAX 512

enum webmsg_cmd { WEBMSG_HELLO = 0, WEBMSG_START = 1, WEBMSG_STOP = 2 };

struct webmsg {
	int cmd;			/* enum webmsg_cmd */
	char token[WEBMSG_MAX];		/* "" when absent */
	int has_token;
};

/* Parse len bytes (not NUL-terminated). 0, or -EINVAL with why. */
int webmsg_parse(const char *buf, size_t len, struct webmsg *m, char *why,
		 size_t whylen);

/* Whether a parsed command may run, given the server's access settings
 * (controls on, the configured token or "", the peer on loopback).
 * 0 allowed; -EPERM with why (read-only, token missing or wrong).
 * The token compare takes the same time wherever it differs. */
int webmsg_allow(const struct webmsg *m, int controls, const char *token,
		 int peer_loopback, char *why, size_t whylen);

#ifdef __cplusplus
}
#endif

#endif
