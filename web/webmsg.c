/* webmsg.c - the browser's WebSocket messages (webmsg.h). */
#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "webmsg.h"

struct rd {
	const char *p, *end;
};

static void blanks(struct rd *r)
{
	while (r->p < r->end && (*r->p == ' ' || *r->p == '\t' ||
				 *r->p == '\n' || *r->p == '\r'))
		r->p++;
}

/* A JSON string of printable bytes into out (cap >= WEBMSG_MAX). */
static int string(struct rd *r, char *out, size_t cap, const char **fail)
{
	size_t n = 0;

	if (r->p >= r->end || *r->p != '"') {
		*fail = "expected a string in double quotes";
		return -1;
	}
	r->p++;
	while (r->p < r->end && *r->p != '"') {
		unsigned char ch = (unsigned char)*r->p++;

		if (ch == '\\') {
			if (r->p >= r->end || (*r->p != '"' && *r->p != '\\')) {
				*fail = "only \\\" and \\\\ escapes are "
					"understood";
				return -1;
			}
			ch = (unsigned char)*r->p++;
		} else if (ch < 0x20 || ch > 0x7e) {
			*fail = "a string holds printable ASCII only";
			return -1;
		}
		if (n + 1 >= cap) {
			*fail = "string too long";
			return -1;
		}
		out[n++] = (char)ch;
	}
	if (r->p >= r->end) {
		*fail = "unterminated string";
		return -1;
	}
	r->p++;
	out[n] = '\0';
	return 0;
}

int webmsg_parse(const char *buf, size_t len, struct webmsg *m, char *why,
		 size_t whylen)
{
	struct rd r = { buf, buf + len };
	const char *fail = NULL;
	char key[WEBMSG_MAX], val[WEBMSG_MAX];
	int have_cmd = 0;

	memset(m, 0, sizeof(*m));
	if (len > WEBMSG_MAX) {
		snprintf(why, whylen, "message of %zu bytes, at most %d", len,
			 WEBMSG_MAX);
		return -EINVAL;
	}
	blanks(&r);
	if (r.p >= r.end || *r.p != '{') {
		fail = "expected a JSON object {\"cmd\": ...}";
		goto bad;
	}
	r.p++;
	blanks(&r);
	if (r.p < r.end && *r.p == '}') {
		r.p++;
	} else {
		for (;;) {
			blanks(&r);
			if (string(&r, key, sizeof(key), &fail) < 0)
				goto bad;
			blanks(&r);
			if (r.p >= r.end || *r.p != ':') {
				fail = "expected ':' after a key";
				goto bad;
			}
			r.p++;
			blanks(&r);
			if (string(&r, val, sizeof(val), &fail) < 0)
				goto bad;
			if (!strcmp(key, "cmd")) {
				if (have_cmd++) {
					fail = "\"cmd\" given twice";
					goto bad;
				}
				if (!strcmp(val, "hello"))
					m->cmd = WEBMSG_HELLO;
				else if (!strcmp(val, "start"))
					m->cmd = WEBMSG_START;
				else if (!strcmp(val, "stop"))
					m->cmd = WEBMSG_STOP;
				else {
					fail = "unknown \"cmd\", expected "
					       "hello, start or stop";
					goto bad;
				}
			} else if (!strcmp(key, "token")) {
				if (m->has_token++) {
					fail = "\"token\" given twice";
					goto bad;
				}
				memcpy(m->token, val, strlen(val) + 1);
			} else {
				fail = "unknown key, expected \"cmd\" or "
				       "\"token\"";
				goto bad;
			}
			blanks(&r);
			if (r.p < r.end && *r.p == ',') {
				r.p++;
				continue;
			}
			if (r.p < r.end && *r.p == '}') {
				r.p++;
				break;
			}
			fail = "expected ',' or '}'";
			goto bad;
		}
	}
	blanks(&r);
	if (r.p != r.end) {
		fail = "bytes after the object";
		goto bad;
	}
	if (!have_cmd) {
		fail = "no \"cmd\"";
		goto bad;
	}
	return 0;
bad:
	snprintf(why, whylen, "malformed message at byte %zu: %s",
		 (size_t)(r.p - buf), fail);
	memset(m, 0, sizeof(*m));
	return -EINVAL;
}

/* Equal strings, in a time that depends on the lengths only. */
static int same(const char *a, const char *b)
{
	size_t la = strlen(a), lb = strlen(b), n = la > lb ? la : lb;
	unsigned diff = la != lb;

	for (size_t i = 0; i < n; i++)
		diff |= (unsigned char)(i < la ? a[i] : 0) ^
			(unsigned char)(i < lb ? b[i] : 0);
	return diff == 0;
}

int webmsg_allow(const struct webmsg *m, int controls, const char *token,
		 int peer_loopback, char *why, size_t whylen)
{
	if (m->cmd == WEBMSG_HELLO)
		return 0;
	if (!controls) {
		snprintf(why, whylen, "refused: this page is read-only "
			 "([web] controls = no)");
		return -EPERM;
	}
	if (!token[0]) {
		if (peer_loopback)
			return 0;
		/* webconf_check refuses this set-up; never a free pass */
		snprintf(why, whylen, "refused: controls beyond loopback need "
			 "a token and none is configured");
		return -EPERM;
	}
	if (!m->has_token) {
		snprintf(why, whylen, "refused: controls need the token");
		return -EPERM;
	}
	if (!same(m->token, token)) {
		snprintf(why, whylen, "refused: wrong token");
		return -EPERM;
	}
	return 0;
}
