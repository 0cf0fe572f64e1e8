/*
 * fuzz_webmsg.c - what a browser sends mocap-web over its WebSocket
 * (web/webmsg.h): the parser, then the access decision under every
 * setting, and the JSON string escaper on the same bytes. A parsed
 * message must name a known command; an escaped string must be printable
 * ASCII with its quotes; anything else aborts.
 */
#include <stdlib.h>
#include <string.h>

#include "fuzz.h"
#include "web/webmsg.h"
#include "web/webstate.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct webmsg m;
	char why[256], out[6 * 1024 + 3];
	int rc;

	rc = webmsg_parse((const char *)data, size, &m, why, sizeof(why));
	if (rc == 0) {
		if (m.cmd < WEBMSG_HELLO || m.cmd > WEBMSG_STOP ||
		    strlen(m.token) >= sizeof(m.token))
			abort();
		for (int s = 0; s < 8; s++) {
			int r = webmsg_allow(&m, s & 1, s & 2 ?
					     "0123456789abcdef" : "", s & 4,
					     why, sizeof(why));

			/* never a control without controls on */
			if (r == 0 && m.cmd != WEBMSG_HELLO && !(s & 1))
				abort();
			/* never one beyond loopback without the token */
			if (r == 0 && m.cmd != WEBMSG_HELLO && !(s & 4) &&
			    (!(s & 2) || strcmp(m.token, "0123456789abcdef")))
				abort();
		}
	} else if (!why[0]) {
		abort();	/* a refusal says why */
	}
	if (size <= 1024) {
		int n = webstate_json_string((const char *)data, size, out,
					     sizeof(out));

		if (n < 2 || out[0] != '"' || out[n - 1] != '"')
			abort();
		for (int i = 0; i < n; i++)
			if (out[i] < 0x20 || out[i] > 0x7e)
				abort();
	}
	return 0;
}
