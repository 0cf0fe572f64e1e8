/*
 * lcmlog.c - validating LCM log reader (see lcmlog.h).
 */
#include "lcmlog.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

struct lcmlog {
	FILE *f;
	char path[512];
	int64_t size;
	int64_t pos;
	size_t max_data;
	uint8_t *data;
	char channel[LCMLOG_MAX_CHANNEL + 1];
};

static uint32_t be32(const uint8_t *p)
{
	return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 |
	       (uint32_t)p[2] << 8 | p[3];
}

static uint64_t be64(const uint8_t *p)
{
	return (uint64_t)be32(p) << 32 | be32(p + 4);
}

struct lcmlog *lcmlog_open(const char *path, size_t max_data, char *err,
			   size_t errlen)
{
	struct lcmlog *l = calloc(1, sizeof(*l));
	struct stat st;

	if (!l) {
		snprintf(err, errlen, "%s: out of memory", path);
		return NULL;
	}
	snprintf(l->path, sizeof(l->path), "%s", path);
	l->f = fopen(path, "rb");
	if (!l->f) {
		snprintf(err, errlen, "%s: %s", path, strerror(errno));
		goto fail;
	}
	if (fstat(fileno(l->f), &st) < 0 || !S_ISREG(st.st_mode)) {
		snprintf(err, errlen, "%s: not a regular file", path);
		goto fail;
	}
	l->size = st.st_size;
	l->max_data = max_data;
	l->data = malloc(max_data ? max_data : 1);
	if (!l->data) {
		snprintf(err, errlen, "%s: cannot allocate %zu bytes", path,
			 max_data);
		goto fail;
	}
	return l;
fail:
	lcmlog_close(l);
	return NULL;
}

void lcmlog_close(struct lcmlog *l)
{
	if (!l)
		return;
	if (l->f)
		fclose(l->f);
	free(l->data);
	free(l);
}

int64_t lcmlog_size(const struct lcmlog *l)
{
	return l->size;
}

int lcmlog_rewind(struct lcmlog *l)
{
	if (fseeko(l->f, 0, SEEK_SET) < 0)
		return -errno;
	l->pos = 0;
	return 0;
}

int lcmlog_next(struct lcmlog *l, struct lcmlog_event *ev, char *err,
		size_t errlen)
{
	uint8_t hdr[28];
	int64_t at = l->pos, left = l->size - l->pos;
	uint32_t sync;
	int32_t chlen, dlen;
	size_t n;

	n = fread(hdr, 1, sizeof(hdr), l->f);
	if (n == 0 && feof(l->f))
		return 0;
	if (n < sizeof(hdr)) {
		if (ferror(l->f)) {
			snprintf(err, errlen, "%s: byte offset %lld: %s",
				 l->path, (long long)at, strerror(errno));
			return -EIO;
		}
		snprintf(err, errlen, "%s: byte offset %lld: file ends inside "
			 "a record header (%zu of 28 bytes)", l->path,
			 (long long)at, n);
		return -ENOMSG;
	}
	sync = be32(hdr);
	if (sync != LCMLOG_SYNC) {
		snprintf(err, errlen, "%s: byte offset %lld: sync word "
			 "0x%08x, expected 0x%08x", l->path, (long long)at,
			 sync, LCMLOG_SYNC);
		return -EBADMSG;
	}
	chlen = (int32_t)be32(hdr + 20);
	dlen = (int32_t)be32(hdr + 24);
	if (chlen <= 0 || chlen > LCMLOG_MAX_CHANNEL) {
		snprintf(err, errlen, "%s: byte offset %lld: channel length "
			 "%d, expected 1..%d", l->path, (long long)at, chlen,
			 LCMLOG_MAX_CHANNEL);
		return -EBADMSG;
	}
	if (dlen < 0 || (size_t)dlen > l->max_data) {
		snprintf(err, errlen, "%s: byte offset %lld: data length %d, "
			 "expected 0..%zu", l->path, (long long)at, dlen,
			 l->max_data);
		return -EBADMSG;
	}
	if ((int64_t)sizeof(hdr) + chlen + dlen > left) {
		snprintf(err, errlen, "%s: byte offset %lld: record of %lld "
			 "bytes but only %lld remain in the file (cut short)",
			 l->path, (long long)at,
			 (long long)sizeof(hdr) + chlen + dlen,
			 (long long)left);
		return -ENOMSG;
	}
	if (fread(l->channel, 1, (size_t)chlen, l->f) != (size_t)chlen ||
	    fread(l->data, 1, (size_t)dlen, l->f) != (size_t)dlen) {
		snprintf(err, errlen, "%s: byte offset %lld: short read",
			 l->path, (long long)at);
		return -EIO;
	}
	l->channel[chlen] = '\0';
	if (memchr(l->channel, '\0', (size_t)chlen)) {
		snprintf(err, errlen, "%s: byte offset %lld: channel name "
			 "contains a NUL byte", l->path, (long long)at);
		return -EBADMSG;
	}
	l->pos += (int64_t)sizeof(hdr) + chlen + dlen;
	ev->eventnum = (int64_t)be64(hdr + 4);
	ev->utime = (int64_t)be64(hdr + 12);
	ev->channel = l->channel;
	ev->data = l->data;
	ev->len = (size_t)dlen;
	ev->offset = at;
	return 1;
}
