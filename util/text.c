/*
 * text.c - see text.h.
 */
#include "text.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

/*
 * Length of the well-formed UTF-8 sequence at p (at most n bytes), or 0.
 * The table of well-formed sequences is Unicode's (Table 3-7).
 */
static size_t utf8_len(const unsigned char *p, size_t n)
{
	unsigned char c = p[0];
	size_t len;
	unsigned char lo = 0x80, hi = 0xbf;

	if (c < 0x80)
		return 1;
	if (c >= 0xc2 && c <= 0xdf)
		len = 2;
	else if (c >= 0xe0 && c <= 0xef)
		len = 3;
	else if (c >= 0xf0 && c <= 0xf4)
		len = 4;
	else
		return 0;
	if (len > n)
		return 0;
	if (c == 0xe0)
		lo = 0xa0;	/* overlong */
	else if (c == 0xed)
		hi = 0x9f;	/* surrogates */
	else if (c == 0xf0)
		lo = 0x90;	/* overlong */
	else if (c == 0xf4)
		hi = 0x8f;	/* above U+10FFFF */
	if (p[1] < lo || p[1] > hi)
		return 0;
	for (size_t i = 2; i < len; i++)
		if (p[i] < 0x80 || p[i] > 0xbf)
			return 0;
	return len;
}

int text_utf8_check(const char *s, size_t n, size_t *bad_at)
{
	const unsigned char *p = (const unsigned char *)s;
	size_t i = 0;

	while (i < n) {
		size_t len;

		if (p[i] < 0x20 && p[i] != '\t' && p[i] != '\n' &&
		    p[i] != '\r')
			goto bad;
		len = utf8_len(p + i, n - i);
		if (!len)
			goto bad;
		i += len;
	}
	return 0;
bad:
	if (bad_at)
		*bad_at = i;
	return -EILSEQ;
}

char *text_escape(const char *s, char *out, size_t cap)
{
	const unsigned char *p = (const unsigned char *)(s ? s : "(null)");
	size_t k = 0, left = strlen((const char *)p);

	while (*p) {
		size_t len = utf8_len(p, left);
		int ctrl = *p < 0x20 || *p == 0x7f;
		size_t need = ctrl || !len ? 4 : len;

		if (k + need + 4 > cap) {	/* room for "..." and NUL */
			memcpy(out + k, "...", 3);
			k += 3;
			break;
		}
		if (ctrl || !len) {
			snprintf(out + k, 5, "\\x%02x", *p);
			k += 4;
			p++;
			left--;
		} else {
			memcpy(out + k, p, len);
			k += len;
			p += len;
			left -= len;
		}
	}
	out[k] = '\0';
	return out;
}
