/* webconf.c - [web] of mocap-web's INI file (webconf.h). */
#include <arpa/inet.h>
#include <errno.h>
#include <stdio.h>
#include <string.h>

#include <ini.h>

#include "../util/num.h"
#include "../util/text.h"
#include "webconf.h"

void webconf_default(struct webconf *c, const char *prefix)
{
	memset(c, 0, sizeof(*c));
	snprintf(c->listen, sizeof(c->listen), "127.0.0.1");
	c->port = 8080;
	snprintf(c->lcm_url, sizeof(c->lcm_url),
		 "udpm://239.255.76.67:7667?ttl=0");
	snprintf(c->root, sizeof(c->root), "%s/share/mocapd/web", prefix);
	c->max_clients = 32;
}

static int copy(char *dst, size_t cap, const char *v, char *why, size_t n)
{
	if (strlen(v) >= cap) {
		snprintf(why, n, "at most %zu bytes", cap - 1);
		return -EINVAL;
	}
	memcpy(dst, v, strlen(v) + 1);
	return 0;
}

int webconf_set(struct webconf *c, const char *key, const char *v,
		char *why, size_t n)
{
	int64_t i;

	if (!strcmp(key, "listen")) {
		unsigned char a[16];

		if (inet_pton(AF_INET, v, a) != 1 &&
		    inet_pton(AF_INET6, v, a) != 1) {
			snprintf(why, n, "an IPv4 or IPv6 address "
				 "(127.0.0.1 loopback, 0.0.0.0 every interface)");
			return -EINVAL;
		}
		return copy(c->listen, sizeof(c->listen), v, why, n);
	}
	if (!strcmp(key, "port")) {
		if (num_int(v, 1, 65535, &i) < 0) {
			snprintf(why, n, "a TCP port 1..65535");
			return -EINVAL;
		}
		c->port = (int)i;
		return 0;
	}
	if (!strcmp(key, "max_clients")) {
		if (num_int(v, 1, 256, &i) < 0) {
			snprintf(why, n, "a count 1..256");
			return -EINVAL;
		}
		c->max_clients = (int)i;
		return 0;
	}
	if (!strcmp(key, "controls")) {
		if (num_bool(v, &c->controls) < 0) {
			snprintf(why, n, "yes or no");
			return -EINVAL;
		}
		return 0;
	}
	if (!strcmp(key, "token")) {
		size_t len = strlen(v);

		if (len && (len < WEBCONF_TOKEN_MIN || len > WEBCONF_TOKEN_MAX)) {
			snprintf(why, n, "a token of %d..%d bytes (or empty: "
				 "none)", WEBCONF_TOKEN_MIN, WEBCONF_TOKEN_MAX);
			return -EINVAL;
		}
		for (size_t k = 0; k < len; k++)
			if (v[k] <= ' ' || v[k] > '~') {
				snprintf(why, n, "printable ASCII without "
					 "blanks (byte %zu is not)", k);
				return -EINVAL;
			}
		return copy(c->token, sizeof(c->token), v, why, n);
	}
	if (!strcmp(key, "lcm_url"))
		return copy(c->lcm_url, sizeof(c->lcm_url), v, why, n);
	if (!strcmp(key, "root"))
		return copy(c->root, sizeof(c->root), v, why, n);
	if (!strcmp(key, "command_key_file"))
		return copy(c->command_key_file, sizeof(c->command_key_file),
			    v, why, n);
	return -ENOENT;
}

struct parse {
	struct webconf *c;
	const char *path;
	char *err;
	size_t errlen;
	int failed;
};

static int handler(void *user, const char *section, const char *key,
		   const char *value)
{
	struct parse *p = user;
	char why[160] = "", k[96], v[160];
	int rc;

	if (p->failed)
		return 0;
	text_escape(key, k, sizeof(k));
	text_escape(value, v, sizeof(v));
	if (strcmp(section, "web")) {
		char s[96];

		snprintf(p->err, p->errlen, "%s: [%s] %s: unknown section, "
			 "expected [web]", p->path,
			 text_escape(section, s, sizeof(s)), k);
		p->failed = 1;
		return 0;
	}
	rc = webconf_set(p->c, key, value, why, sizeof(why));
	if (rc == -ENOENT)
		snprintf(p->err, p->errlen, "%s: [web] %s = '%s': unknown key, "
			 "expected listen, port, lcm_url, root, controls, "
			 "token, command_key_file or max_clients", p->path, k, v);
	else if (rc < 0)
		snprintf(p->err, p->errlen, "%s: [web] %s = '%s': expected %s",
			 p->path, k, !strcmp(key, "token") ? "(hidden)" : v, why);
	if (rc < 0)
		p->failed = 1;
	return rc < 0 ? 0 : 1;
}

int webconf_load(const char *path, struct webconf *c, char *err,
		 size_t errlen)
{
	struct parse p = { c, path, err, errlen, 0 };
	FILE *f = fopen(path, "r");
	int rc;

	if (!f) {
		int e = errno;

		snprintf(err, errlen, "%s: %s", path, strerror(e));
		return -e;
	}
	rc = ini_parse_file(f, handler, &p);
	fclose(f);
	if (p.failed)
		return -EINVAL;
	if (rc) {
		snprintf(err, errlen, "%s:%d: not INI syntax (expected "
			 "[section] or key = value)", path, rc);
		return -EINVAL;
	}
	snprintf(c->path, sizeof(c->path), "%s", path);
	return 0;
}

int webconf_is_loopback(const char *a)
{
	return !strncmp(a, "127.", 4) || !strcmp(a, "::1") ||
	       !strncmp(a, "::ffff:127.", 11);
}

int webconf_check(struct webconf *c, char *err, size_t errlen)
{
	const char *from = c->path[0] ? c->path : "mocap-web";

	if (c->controls && !c->token[0] && !webconf_is_loopback(c->listen)) {
		snprintf(err, errlen, "%s: [web] controls = yes with listen = "
			 "%s (beyond loopback) needs a token (16..128 bytes)",
			 from, c->listen);
		return -EINVAL;
	}
	memset(&c->command_key, 0, sizeof(c->command_key));
	if (c->command_key_file[0]) {
		char why[WEBCONF_LEN + 128];
		int rc = cmdauth_key_load(c->command_key_file, &c->command_key,
					  why, sizeof(why));

		if (rc < 0) {
			snprintf(err, errlen, "%s: [web] command_key_file: %s",
				 from, why);
			return rc;
		}
	}
	return 0;
}
