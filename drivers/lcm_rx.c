/*
 * lcm_rx.c - LCM's udpm wire, received by mocapd itself (lcm_rx.h).
 */
/* recvmmsg: _GNU_SOURCE, which the Makefile defines */
#include "lcm_rx.h"

#include <arpa/inet.h>
#include <errno.h>
#include <linux/filter.h>
#include <netinet/in.h>
#include <regex.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

#define MAGIC_SHORT 0x4c433032u	/* "LC02" */
#define MAGIC_LONG 0x4c433033u	/* "LC03" */
#define HDR_SHORT 8
#define HDR_LONG 20
#define DGRAM_MAX 65536
#define DEFAULT_URL "udpm://239.255.76.67:7667?ttl=0"
#define MAX_FRAGS 1024		/* 64 MB of 64 kB fragments: plenty */
#define NAME_CACHE 32		/* channel names whose match is known */

struct peer {
	uint32_t addr;
	uint16_t port;
	int used;
	double tokens;
	int64_t last;		/* recv_utime of the last message */
	int refused;		/* refused since win */
	int64_t win;		/* start of the second refusals count in */
	double any_tokens;	/* any_rate's bucket */
};

/* A sender dropped in the kernel by the socket's filter. */
struct block {
	uint32_t addr;
	uint16_t port;
	int64_t until;		/* CLOCK_REALTIME µs; 0: free */
};

struct frag {
	int used;
	uint32_t addr, seqno, size;
	uint16_t port, nfrags, remaining;
	int64_t started;	/* recv_utime of fragment 0, for "oldest" */
	char channel[LCM_RX_CHANNEL_MAX + 1];
	uint8_t have[MAX_FRAGS / 8];
	uint8_t *data;
};

struct lcm_rx {
	struct lcm_rx_options o;
	int fd;
	regex_t re;
	int have_re;
	char prefix[LCM_RX_CHANNEL_MAX + 1];	/* the regex's literal head */
	size_t prefix_len;
	/* glibc's regexec() allocates on every call: the answer for the
	 * names heard lately is kept, so a steady stream allocates nothing */
	struct {
		char name[LCM_RX_CHANNEL_MAX + 1];
		int wanted;
	} cache[NAME_CACHE];
	int cache_next;
	struct peer peer[LCM_RX_MAX_PEERS + 1];	/* last: everyone else */
	struct block block[LCM_RX_MAX_BLOCKED];
	int nblocked, filter_dirty;
	struct frag *frag;
	uint8_t *dgram;				/* LCM_RX_BATCH x DGRAM_MAX */
	struct mmsghdr mm[LCM_RX_BATCH];
	struct iovec iov[LCM_RX_BATCH];
	struct sockaddr_in from[LCM_RX_BATCH];
	char ctl[LCM_RX_BATCH][64];
	struct lcm_rx_stats st;
};

static void apply_filter(struct lcm_rx *rx);

static uint32_t be32(const uint8_t *b)
{
	return (uint32_t)b[0] << 24 | (uint32_t)b[1] << 16 |
	       (uint32_t)b[2] << 8 | b[3];
}

static uint16_t be16(const uint8_t *b)
{
	return (uint16_t)(b[0] << 8 | b[1]);
}

static int64_t now_us(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_REALTIME, &ts);
	return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static const char *resolve(const char *url)
{
	if (url && url[0])
		return url;
	url = getenv("LCM_DEFAULT_URL");
	return url && url[0] ? url : DEFAULT_URL;
}

int lcm_rx_url_supported(const char *url)
{
	return !strncmp(resolve(url), "udpm://", 7);
}

/* udpm://ADDR:PORT?k=v&... into group, port, recv_buf_size. */
static int parse_url(const char *url, struct in_addr *group, uint16_t *port,
		     long *rbuf, char *err, size_t errlen)
{
	char host[64];
	const char *p = url + 7, *colon = strchr(p, ':'), *q;
	long v;
	char *end;

	*rbuf = 0;
	if (!colon || (size_t)(colon - p) >= sizeof(host))
		goto bad;
	memcpy(host, p, (size_t)(colon - p));
	host[colon - p] = '\0';
	if (inet_pton(AF_INET, host, group) != 1 ||
	    !IN_MULTICAST(ntohl(group->s_addr)))
		goto bad;
	errno = 0;
	v = strtol(colon + 1, &end, 10);
	if (errno || end == colon + 1 || v < 1 || v > 65535 ||
	    (*end && *end != '?'))
		goto bad;
	*port = (uint16_t)v;
	for (q = strstr(end, "recv_buf_size="); q; q = NULL) {
		if (q[-1] != '?' && q[-1] != '&')
			break;
		errno = 0;
		v = strtol(q + 14, &end, 0);
		if (errno || v < 0 || (*end && *end != '&'))
			goto bad;
		*rbuf = v;
	}
	return 0;
bad:
	snprintf(err, errlen, "lcm_url '%s': expected "
		 "udpm://MULTICAST_ADDR:PORT[?ttl=N&recv_buf_size=N]", url);
	return -EINVAL;
}

/* The literal characters an LCM regex must start with, for a cheap first
 * test; "" when it starts with an operator. */
static void literal_prefix(const char *re, char *out, size_t outlen)
{
	size_t n = 0;

	/* an alternation anywhere may put another head first: none */
	if (strchr(re, '|')) {
		out[0] = '\0';
		return;
	}
	for (; re[n] && n < outlen - 1; n++) {
		if (strchr(".[]()*+?{}|^$\\", re[n]))
			break;
		out[n] = re[n];
	}
	/* a quantifier binds the character before it: not part of the head */
	if (n && re[n] && strchr("*?{", re[n]))
		n--;
	out[n] = '\0';
}

void lcm_rx_close(struct lcm_rx *rx)
{
	if (!rx)
		return;
	if (rx->fd >= 0)
		close(rx->fd);
	if (rx->have_re)
		regfree(&rx->re);
	for (int i = 0; rx->frag && i < rx->o.frag_slots; i++)
		free(rx->frag[i].data);
	free(rx->frag);
	free(rx->dgram);
	free(rx);
}

static int open_socket(struct lcm_rx *rx, const char *url, char *err,
		       size_t errlen)
{
	struct in_addr group;
	struct sockaddr_in sa;
	struct ip_mreq mreq;
	uint16_t port;
	long rbuf;
	int one = 1;

	if (parse_url(url, &group, &port, &rbuf, err, errlen) < 0)
		return -EINVAL;
	rx->fd = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
	if (rx->fd < 0)
		goto sys;
	/* as liblcm: every process on the host may bind the group's port */
	if (setsockopt(rx->fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one)) < 0)
		goto sys;
	setsockopt(rx->fd, SOL_SOCKET, SO_TIMESTAMP, &one, sizeof(one));
	{
		int sz = rbuf > 0 && rbuf < (1L << 30) ? (int)rbuf
						       : 2048 * 1024;

		setsockopt(rx->fd, SOL_SOCKET, SO_RCVBUF, &sz, sizeof(sz));
	}
	memset(&sa, 0, sizeof(sa));
	sa.sin_family = AF_INET;
	sa.sin_addr.s_addr = htonl(INADDR_ANY);
	sa.sin_port = htons(port);
	if (bind(rx->fd, (struct sockaddr *)&sa, sizeof(sa)) < 0)
		goto sys;
	mreq.imr_multiaddr = group;
	mreq.imr_interface.s_addr = htonl(INADDR_ANY);
	if (setsockopt(rx->fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq,
		       sizeof(mreq)) < 0)
		goto sys;
	return 0;
sys:
	snprintf(err, errlen, "lcm_url '%s': %s (is multicast routed? see "
		 "docs/operations.md)", url, strerror(errno));
	return -errno;
}

struct lcm_rx *lcm_rx_open(const struct lcm_rx_options *o, char *err,
			   size_t errlen)
{
	struct lcm_rx *rx = calloc(1, sizeof(*rx));
	const char *url = resolve(o->url);
	char re[2 * LCM_RX_CHANNEL_MAX + 8];

	if (!rx) {
		snprintf(err, errlen, "lcm_rx: out of memory");
		return NULL;
	}
	rx->fd = -1;
	rx->o = *o;
	rx->o.url = NULL;	/* not kept: the caller's */
	rx->o.channel = NULL;
	if (rx->o.frag_slots < 1)
		rx->o.frag_slots = 1;
	if (rx->o.any_burst <= 0)
		rx->o.any_burst = rx->o.any_rate;
	if (rx->o.max_msg < DGRAM_MAX)
		rx->o.max_msg = DGRAM_MAX;
	if (!o->channel || strlen(o->channel) > 2 * LCM_RX_CHANNEL_MAX) {
		snprintf(err, errlen, "lcm_rx: channel regex missing or longer "
			 "than %d bytes", 2 * LCM_RX_CHANNEL_MAX);
		goto fail;
	}
	/* anchored, as liblcm anchors its subscriptions */
	snprintf(re, sizeof(re), "^(%s)$", o->channel);
	if (regcomp(&rx->re, re, REG_EXTENDED | REG_NOSUB) != 0) {
		snprintf(err, errlen, "lcm_rx: channel '%s' is not a valid "
			 "regex", o->channel);
		goto fail;
	}
	rx->have_re = 1;
	literal_prefix(o->channel, rx->prefix, sizeof(rx->prefix));
	rx->prefix_len = strlen(rx->prefix);
	rx->frag = calloc((size_t)rx->o.frag_slots, sizeof(*rx->frag));
	rx->dgram = malloc((size_t)LCM_RX_BATCH * DGRAM_MAX);
	if (!rx->frag || !rx->dgram)
		goto nomem;
	for (int i = 0; i < rx->o.frag_slots; i++)
		if (!(rx->frag[i].data = malloc(rx->o.max_msg)))
			goto nomem;
	for (int i = 0; i < LCM_RX_BATCH; i++) {
		rx->iov[i].iov_base = rx->dgram + (size_t)i * DGRAM_MAX;
		rx->iov[i].iov_len = DGRAM_MAX - 1;	/* room for a NUL */
	}
	/* "none": no socket, for tests and the fuzz target (inject) */
	if (o->url && !strcmp(o->url, "none"))
		return rx;
	if (strncmp(url, "udpm://", 7)) {
		snprintf(err, errlen, "lcm_url '%s': not a udpm:// URL", url);
		goto fail;
	}
	if (open_socket(rx, url, err, errlen) < 0)
		goto fail;
	apply_filter(rx);	/* the channel's head, in the kernel */
	return rx;
nomem:
	snprintf(err, errlen, "lcm_rx: out of memory for %d buffers of %zu "
		 "bytes", rx->o.frag_slots, rx->o.max_msg);
fail:
	lcm_rx_close(rx);
	return NULL;
}

int lcm_rx_fileno(const struct lcm_rx *rx)
{
	return rx->fd;
}

void lcm_rx_get_stats(const struct lcm_rx *rx, struct lcm_rx_stats *out)
{
	*out = rx->st;
}

void lcm_rx_addr_name(uint32_t addr, uint16_t port, char *buf, size_t len)
{
	const uint8_t *a = (const uint8_t *)&addr;

	snprintf(buf, len, "%u.%u.%u.%u:%u", a[0], a[1], a[2], a[3],
		 (unsigned)ntohs(port));
}

static int channel_wanted(struct lcm_rx *rx, const char *ch)
{
	int i;

	if (rx->prefix_len && strncmp(ch, rx->prefix, rx->prefix_len))
		return 0;
	for (i = 0; i < NAME_CACHE; i++)
		if (rx->cache[i].name[0] && !strcmp(rx->cache[i].name, ch))
			return rx->cache[i].wanted;
	i = rx->cache_next;
	rx->cache_next = (i + 1) % NAME_CACHE;
	/* ch is at most LCM_RX_CHANNEL_MAX long (channel_len()) */
	snprintf(rx->cache[i].name, sizeof(rx->cache[i].name), "%s", ch);
	rx->cache[i].wanted = regexec(&rx->re, ch, 0, NULL, 0) == 0;
	return rx->cache[i].wanted;
}

/*
 * The socket filter (classic BPF, which needs no privilege on one's own
 * socket), so that what we would drop anyway is dropped in the kernel,
 * before it wakes us or is copied (that copy, not our checks, is most of a
 * hostile datagram's cost: bench_flood):
 *   - datagrams from the blocked senders (address and UDP port);
 *   - short messages ("LC02") whose channel does not begin with the
 *     subscription's literal head (whole 4-byte words of it).
 * Loads are relative to the IP header (SKF_NET_OFF), whatever the
 * filter's own data offset; a header with options (IHL != 5) and every
 * fragment ("LC03") go on to the checks in user space.
 */
enum { TO_NEXT = -1, TO_ACCEPT = -2, TO_DROP = -3 };

struct asm_insn {
	struct sock_filter f;
	int jt, jf;	/* TO_*, or 0: fall through */
};

static void emit(struct asm_insn *a, int *n, uint16_t code, uint32_t k,
		 int jt, int jf)
{
	a[*n].f = (struct sock_filter)BPF_STMT(code, k);
	a[*n].jt = jt;
	a[*n].jf = jf;
	(*n)++;
}

static void apply_filter(struct lcm_rx *rx)
{
	enum { MAXI = 8 + 4 * LCM_RX_MAX_BLOCKED + 2 * 4 + 2 };
	struct asm_insn a[MAXI];
	struct sock_filter f[MAXI];
	struct sock_fprog prog;
	const int words = rx->o.no_head_filter ? 0 :
			  (int)(rx->prefix_len / 4 < 4 ? rx->prefix_len / 4 : 4);
	int n = 0, accept, drop;

	rx->filter_dirty = 0;
	if (rx->fd < 0)
		return;
	if (!rx->nblocked && !words) {
		int unused = 0;	/* the kernel wants an int's length */

		if (setsockopt(rx->fd, SOL_SOCKET, SO_DETACH_FILTER, &unused,
			       sizeof(unused)) < 0)
			rx->st.filter_errors++;
		return;
	}
	emit(a, &n, BPF_LD | BPF_B | BPF_ABS, SKF_NET_OFF + 0, 0, 0);
	emit(a, &n, BPF_ALU | BPF_AND | BPF_K, 0x0f, 0, 0);
	emit(a, &n, BPF_JMP | BPF_JEQ | BPF_K, 5, 0, TO_ACCEPT);
	for (int i = 0; i < LCM_RX_MAX_BLOCKED; i++) {
		const struct block *b = &rx->block[i];

		if (!b->until)
			continue;
		/* source address, then UDP source port (IHL 5: at 20) */
		emit(a, &n, BPF_LD | BPF_W | BPF_ABS, SKF_NET_OFF + 12, 0, 0);
		emit(a, &n, BPF_JMP | BPF_JEQ | BPF_K, ntohl(b->addr), 0,
		     n + 3);
		emit(a, &n, BPF_LD | BPF_H | BPF_ABS, SKF_NET_OFF + 20, 0, 0);
		emit(a, &n, BPF_JMP | BPF_JEQ | BPF_K, ntohs(b->port),
		     TO_DROP, 0);
	}
	if (words) {
		/* payload at 28: magic, seqno, then the channel at 36 */
		emit(a, &n, BPF_LD | BPF_W | BPF_ABS, SKF_NET_OFF + 28, 0, 0);
		emit(a, &n, BPF_JMP | BPF_JEQ | BPF_K, MAGIC_SHORT, 0,
		     TO_ACCEPT);
		for (int w = 0; w < words; w++) {
			emit(a, &n, BPF_LD | BPF_W | BPF_ABS,
			     SKF_NET_OFF + 36 + 4 * (uint32_t)w, 0, 0);
			emit(a, &n, BPF_JMP | BPF_JEQ | BPF_K,
			     be32((const uint8_t *)rx->prefix + 4 * w), 0,
			     TO_DROP);
		}
	}
	accept = n;
	emit(a, &n, BPF_RET | BPF_K, 0xffffffffu, 0, 0);
	drop = n;
	emit(a, &n, BPF_RET | BPF_K, 0, 0, 0);
	for (int i = 0; i < n; i++) {
		int t[2] = { a[i].jt, a[i].jf };

		f[i] = a[i].f;
		for (int j = 0; j < 2; j++) {
			int to = t[j] == TO_ACCEPT ? accept
				 : t[j] == TO_DROP ? drop
				 : t[j] > 0 ? t[j] : i + 1;
			uint8_t off = (uint8_t)(to - i - 1);

			if (j == 0)
				f[i].jt = off;
			else
				f[i].jf = off;
		}
	}
	prog.len = (unsigned short)n;
	prog.filter = f;
	if (setsockopt(rx->fd, SOL_SOCKET, SO_ATTACH_FILTER, &prog,
		       sizeof(prog)) < 0)
		rx->st.filter_errors++;
}

/* A sender far over its budget: dropped in the kernel for a while (then
 * heard again; still flooding, it is blocked again within its burst). */
static void block(struct lcm_rx *rx, uint32_t addr, uint16_t port,
		  int64_t now)
{
	struct block *free_b = NULL;

	for (int i = 0; i < LCM_RX_MAX_BLOCKED; i++) {
		struct block *b = &rx->block[i];

		if (b->until && b->addr == addr && b->port == port)
			return;
		if (!b->until && !free_b)
			free_b = b;
	}
	if (!free_b)
		return;	/* full: the user-space budget still holds */
	free_b->addr = addr;
	free_b->port = port;
	free_b->until = now + LCM_RX_BLOCK_US;
	rx->nblocked++;
	rx->st.blocked++;
	rx->filter_dirty = 1;
}

/* Blocks whose time is up are lifted (the clock may step: both ways). */
static void expire(struct lcm_rx *rx, int64_t now)
{
	for (int i = 0; i < LCM_RX_MAX_BLOCKED; i++) {
		struct block *b = &rx->block[i];

		if (b->until && (now >= b->until ||
				 b->until - now > LCM_RX_BLOCK_US)) {
			b->until = 0;
			rx->nblocked--;
			rx->filter_dirty = 1;
		}
	}
	if (rx->filter_dirty)
		apply_filter(rx);
}

/* The sender's bucket: 1 if it may send one more message now. */
static int budget(struct lcm_rx *rx, uint32_t addr, uint16_t port,
		  int64_t now, int any)
{
	struct peer *p = NULL, *idle = NULL;
	const double rate = any ? rx->o.any_rate : rx->o.peer_rate;
	double dt, *tokens;

	if (rate <= 0)
		return 1;
	for (int i = 0; i < LCM_RX_MAX_PEERS; i++) {
		struct peer *q = &rx->peer[i];

		if (q->used && q->addr == addr && q->port == port) {
			p = q;
			break;
		}
		if (!idle && (!q->used || now - q->last > LCM_RX_PEER_IDLE_US ||
			      now < q->last))
			idle = q;
	}
	if (!p) {
		p = idle ? idle : &rx->peer[LCM_RX_MAX_PEERS];
		if (idle || !p->used) {
			p->used = 1;
			p->addr = addr;
			p->port = port;
			p->tokens = rx->o.peer_burst;
			p->any_tokens = rx->o.any_burst;
			p->last = now;
		}
	}
	dt = (double)(now - p->last) * 1e-6;
	if (dt > 0) {
		p->tokens += dt * rx->o.peer_rate;
		if (p->tokens > rx->o.peer_burst)
			p->tokens = rx->o.peer_burst;
		p->any_tokens += dt * rx->o.any_rate;
		if (p->any_tokens > rx->o.any_burst)
			p->any_tokens = rx->o.any_burst;
	}
	p->last = now;
	tokens = any ? &p->any_tokens : &p->tokens;
	if (*tokens < 1.0) {
		/* refusals counted per second, not in a row: a sender at ten
		 * times its budget still gets one in ten through */
		if (now - p->win > 1000000 || now < p->win) {
			p->win = now;
			p->refused = 0;
		}
		if (++p->refused == LCM_RX_BLOCK_AFTER &&
		    p != &rx->peer[LCM_RX_MAX_PEERS])
			block(rx, p->addr, p->port, now);
		return 0;
	}
	*tokens -= 1.0;
	return 1;
}

static void deliver(struct lcm_rx *rx, const char *ch, const uint8_t *d,
		    size_t len, uint32_t addr, uint16_t port, int64_t t,
		    lcm_rx_fn fn, void *user)
{
	struct lcm_rx_msg m = { ch, d, len, t, addr, port };

	rx->st.delivered++;
	fn(user, &m);
}

/* A channel name in b[0..n): its length, or -1 if not NUL-terminated
 * within LCM's limit. */
static int channel_len(const uint8_t *b, size_t n)
{
	for (size_t i = 0; i < n && i <= LCM_RX_CHANNEL_MAX; i++)
		if (!b[i])
			return (int)i;
	return -1;
}

static void fragment(struct lcm_rx *rx, const uint8_t *b, size_t n,
		     uint32_t addr, uint16_t port, int64_t t, lcm_rx_fn fn,
		     void *user)
{
	const uint32_t seq = be32(b + 4), size = be32(b + 8),
		       off = be32(b + 12);
	const uint16_t no = be16(b + 16), nf = be16(b + 18);
	const uint8_t *d = b + HDR_LONG;
	size_t dn = n - HDR_LONG;
	struct frag *f = NULL;

	if (!nf || no >= nf || nf > MAX_FRAGS) {
		rx->st.bad++;
		return;
	}
	for (int i = 0; i < rx->o.frag_slots; i++)
		if (rx->frag[i].used && rx->frag[i].addr == addr &&
		    rx->frag[i].port == port) {
			f = &rx->frag[i];
			break;
		}
	/* as liblcm: a new sequence number from a sender ends its last one */
	if (f && (f->seqno != seq || f->size != size)) {
		f->used = 0;
		rx->st.lost++;
		f = NULL;
	}
	if (!f) {
		int cl;

		if (no != 0)
			return;	/* the rest of a message we did not start */
		cl = channel_len(d, dn);
		if (cl < 0) {
			rx->st.bad++;
			return;
		}
		if (!channel_wanted(rx, (const char *)d)) {
			rx->st.other++;
			return;
		}
		if (size > rx->o.max_msg) {
			rx->st.bad++;
			return;
		}
		if (!budget(rx, addr, port, t, 0)) {
			rx->st.over_budget++;
			return;
		}
		/* a free slot, else the oldest unfinished message's */
		for (int i = 0; i < rx->o.frag_slots; i++) {
			struct frag *g = &rx->frag[i];

			if (!f || (f->used && (!g->used ||
					       g->started < f->started)))
				f = g;
		}
		if (f->used)
			rx->st.lost++;
		f->used = 1;
		f->addr = addr;
		f->port = port;
		f->seqno = seq;
		f->size = size;
		f->nfrags = nf;
		f->remaining = nf;
		f->started = t;
		memcpy(f->channel, d, (size_t)cl + 1);
		memset(f->have, 0, sizeof(f->have));
		d += cl + 1;
		dn -= (size_t)cl + 1;
	}
	if (nf != f->nfrags || (uint64_t)off + dn > f->size ||
	    (f->have[no / 8] & (1u << (no % 8)))) {
		f->used = 0;
		rx->st.bad++;
		return;
	}
	memcpy(f->data + off, d, dn);
	f->have[no / 8] |= (uint8_t)(1u << (no % 8));
	if (--f->remaining)
		return;
	f->used = 0;
	deliver(rx, f->channel, f->data, f->size, addr, port, t, fn, user);
}

static void datagram(struct lcm_rx *rx, uint8_t *b, size_t n, uint32_t addr,
		     uint16_t port, int64_t t, lcm_rx_fn fn, void *user)
{
	uint32_t magic;
	int cl;

	rx->st.datagrams++;
	if (rx->o.any_rate > 0 && !budget(rx, addr, port, t, 1)) {
		rx->st.over_budget++;
		return;
	}
	if (n < HDR_SHORT) {
		rx->st.bad++;
		return;
	}
	magic = be32(b);
	if (magic == MAGIC_LONG && n >= HDR_LONG) {
		fragment(rx, b, n, addr, port, t, fn, user);
		return;
	}
	if (magic != MAGIC_SHORT) {
		rx->st.bad++;
		return;
	}
	cl = channel_len(b + HDR_SHORT, n - HDR_SHORT);
	if (cl < 0) {
		rx->st.bad++;
		return;
	}
	if (!channel_wanted(rx, (const char *)b + HDR_SHORT)) {
		rx->st.other++;
		return;
	}
	if (!budget(rx, addr, port, t, 0)) {
		rx->st.over_budget++;
		return;
	}
	deliver(rx, (const char *)b + HDR_SHORT, b + HDR_SHORT + cl + 1,
		n - HDR_SHORT - (size_t)cl - 1, addr, port, t, fn, user);
}

void lcm_rx_inject(struct lcm_rx *rx, const void *pkt, size_t len,
		   uint32_t addr, uint16_t port, int64_t recv_utime,
		   lcm_rx_fn fn, void *user)
{
	if (len > DGRAM_MAX - 1)
		len = DGRAM_MAX - 1;	/* a datagram is never longer */
	memcpy(rx->dgram, pkt, len);
	datagram(rx, rx->dgram, len, addr, port, recv_utime, fn, user);
}

static int64_t stamp(struct msghdr *h)
{
	for (struct cmsghdr *c = CMSG_FIRSTHDR(h); c; c = CMSG_NXTHDR(h, c))
		if (c->cmsg_level == SOL_SOCKET &&
		    c->cmsg_type == SCM_TIMESTAMP) {
			struct timeval tv;

			memcpy(&tv, CMSG_DATA(c), sizeof(tv));
			return (int64_t)tv.tv_sec * 1000000 + tv.tv_usec;
		}
	return now_us();
}

int lcm_rx_handle(struct lcm_rx *rx, lcm_rx_fn fn, void *user, int max)
{
	int64_t before = rx->st.delivered;

	if (rx->fd < 0)
		return -EBADF;
	if (rx->nblocked || rx->filter_dirty)
		expire(rx, now_us());
	while (max > 0) {
		int want = max < LCM_RX_BATCH ? max : LCM_RX_BATCH, n;

		for (int i = 0; i < want; i++) {
			struct msghdr *h = &rx->mm[i].msg_hdr;

			memset(h, 0, sizeof(*h));
			h->msg_name = &rx->from[i];
			h->msg_namelen = sizeof(rx->from[i]);
			h->msg_iov = &rx->iov[i];
			h->msg_iovlen = 1;
			h->msg_control = rx->ctl[i];
			h->msg_controllen = sizeof(rx->ctl[i]);
		}
		n = recvmmsg(rx->fd, rx->mm, (unsigned)want, MSG_DONTWAIT,
			     NULL);
		if (n < 0) {
			if (errno == EAGAIN || errno == EWOULDBLOCK ||
			    errno == EINTR)
				break;
			return -errno;
		}
		for (int i = 0; i < n; i++) {
			uint8_t *b = rx->iov[i].iov_base;
			size_t len = rx->mm[i].msg_len;

			b[len] = 0;	/* a channel name never runs off */
			datagram(rx, b, len, rx->from[i].sin_addr.s_addr,
				 rx->from[i].sin_port,
				 stamp(&rx->mm[i].msg_hdr), fn, user);
		}
		max -= n;
		if (rx->filter_dirty)
			apply_filter(rx);
		if (n < want)
			break;
	}
	return (int)(rx->st.delivered - before);
}
