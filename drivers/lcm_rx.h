/*
 * lcm_rx.h - LCM's udpm wire, received by mocapd itself (issue 13).
 *
 * liblcm keeps a record (a strdup and an array entry, ~220 bytes) for every
 * channel name a subscribed instance ever hears, and queues every packet
 * through its own thread, a ring and a malloc per message before a handler
 * can refuse it: a stream of fresh channel names grows memory without
 * bound, and a flood delays the good messages behind it. This module reads
 * the multicast group's UDP socket itself and speaks the same wire as
 * liblcm 1.3 (short "LC02" packets and "LC03" fragments, the channel name
 * NUL-terminated in front of the payload), so lcm-gen clients, lcm-logger
 * and mocapd's own publisher need not change. What it does before any
 * handler runs, in this order, at a cost of about a microsecond a packet:
 *   1. the header: magic, channel name length (LCM's limit, 63);
 *   2. the channel: an LCM channel regex (anchored, as liblcm's), matched
 *      on the packet; a name that does not match is dropped and leaves no
 *      trace (nothing per name is ever stored);
 *   3. the sender's budget: a token bucket per source address (IP and UDP
 *      port, from recvmmsg), `peer_rate` messages a second with a burst of
 *      `peer_burst`, charged per message (a fragmented message's first
 *      fragment). The table holds LCM_RX_MAX_PEERS addresses; one silent
 *      for LCM_RX_PEER_IDLE_US is replaced; beyond that, new addresses
 *      share one last bucket;
 *      A sender refused LCM_RX_BLOCK_AFTER times in a second is dropped in
 *      the kernel for LCM_RX_BLOCK_US: a classic BPF socket filter
 *      (SO_ATTACH_FILTER, no privilege needed) matching its address and
 *      port, so that its flood no longer wakes this process nor is
 *      copied to it (that copy, not our checks, is most of a hostile
 *      datagram's cost: bench_flood). Then it is heard again, and blocked
 *      again within its burst if it still floods. A sender that forges a
 *      node's own address and port (raw sockets) can get that node
 *      blocked, as it can use up its budget: frame authentication
 *      (docs/operations.md) is the answer to forged addresses;
 *   4. fragments: reassembled into `frag_slots` buffers of `max_msg` bytes
 *      allocated at open, keyed by address and sequence number; the oldest
 *      unfinished one is given up for a new one.
 * Arrival times are the kernel's (SO_TIMESTAMP, CLOCK_REALTIME µs), as
 * liblcm's recv_utime.
 *
 * URLs: udpm://ADDR:PORT?ttl=N&recv_buf_size=N (other keys ignored, as
 * liblcm does), or "" for $LCM_DEFAULT_URL or LCM's default
 * udpm://239.255.76.67:7667?ttl=0. Other providers (memq://, file://,
 * tcpq://) are not this module's: lcm_rx_url_supported() says 0 and the
 * caller uses liblcm.
 *
 * Ownership: lcm_rx_open() returns an object freed by lcm_rx_close(); it
 * owns its socket and buffers. Nothing allocates after open but glibc's
 * regexec(), which mallocs and frees within the call, for a channel name
 * not among the last 32 heard (a steady stream: nothing). One thread.
 * Error convention: 0 or a negative errno; constructors NULL + message.
 */
#ifndef MOCAP_LCM_RX_H
#define MOCAP_LCM_RX_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define LCM_RX_MAX_PEERS 64		/* addresses with their own bucket */
#define LCM_RX_PEER_IDLE_US 2000000	/* silent this long: replaceable */
#define LCM_RX_CHANNEL_MAX 63		/* LCM_MAX_CHANNEL_NAME_LENGTH */
#define LCM_RX_BATCH 16			/* datagrams per recvmmsg */
#define LCM_RX_BLOCK_AFTER 64		/* refused within a second: blocked */
#define LCM_RX_BLOCK_US 1000000		/* for this long, in the kernel */
#define LCM_RX_MAX_BLOCKED 16		/* senders blocked at once */

struct lcm_rx_options {
	const char *url;	/* see above; NULL or "" = default */
	const char *channel;	/* LCM channel regex, e.g. "MOCAP_TRIGGER" */
	size_t max_msg;		/* largest message reassembled, bytes */
	int frag_slots;		/* messages reassembled at once, >= 1 */
	double peer_rate;	/* messages a second per address, 0 = any */
	double peer_burst;	/* bucket size, messages */
	/* every datagram an address sends, on any channel, datagrams a
	 * second (0 = no limit): for a receiver of a quiet channel that
	 * every node's traffic passes through */
	double any_rate;
	/* its bucket, datagrams (0 = any_rate): what a flooder gets read
	 * before it is refused LCM_RX_BLOCK_AFTER times and blocked */
	double any_burst;
	int no_head_filter;	/* 1: no kernel filter on the channel's head */
};

/* One message, as a handler sees it; valid during the call only. */
struct lcm_rx_msg {
	const char *channel;
	const uint8_t *data;
	size_t len;
	int64_t recv_utime;	/* CLOCK_REALTIME µs (the kernel's stamp) */
	uint32_t addr;		/* sender's IPv4 address, network order */
	uint16_t port;		/* sender's UDP port, network order */
};

typedef void (*lcm_rx_fn)(void *user, const struct lcm_rx_msg *m);

struct lcm_rx_stats {
	int64_t datagrams;	/* UDP packets read */
	int64_t delivered;	/* messages handed to the handler */
	int64_t bad;		/* not LCM: magic, length, channel, fragment */
	int64_t other;		/* channel not subscribed */
	int64_t over_budget;	/* sender above peer_rate */
	int64_t lost;		/* fragmented messages given up */
	int64_t blocked;	/* times a sender was blocked in the kernel */
	int64_t filter_errors;	/* the socket filter could not be set */
};

/* 1 if url is udpm (or "" / NULL: the default, if that is udpm). */
int lcm_rx_url_supported(const char *url);

/* Open the socket, join the group, allocate the buffers. NULL + err. */
struct lcm_rx *lcm_rx_open(const struct lcm_rx_options *o, char *err,
			   size_t errlen);
void lcm_rx_close(struct lcm_rx *rx);	/* accepts NULL */

/* The socket: readable when a datagram waits. Never fails. */
int lcm_rx_fileno(const struct lcm_rx *rx);

/*
 * Read what is there now, without blocking, at most max datagrams, and
 * call fn for each complete message that passes the checks above.
 * Returns the number of messages delivered, or a negative errno from the
 * socket (never for bad input).
 */
int lcm_rx_handle(struct lcm_rx *rx, lcm_rx_fn fn, void *user, int max);

/* Feed one datagram as if it had been read (tests, the fuzz target). */
void lcm_rx_inject(struct lcm_rx *rx, const void *pkt, size_t len,
		   uint32_t addr, uint16_t port, int64_t recv_utime,
		   lcm_rx_fn fn, void *user);

void lcm_rx_get_stats(const struct lcm_rx *rx, struct lcm_rx_stats *out);

/* "a.b.c.d:port" of an address and port in network order. Never fails. */
void lcm_rx_addr_name(uint32_t addr, uint16_t port, char *buf, size_t len);

#ifdef __cplusplus
}
#endif

#endif /* MOCAP_LCM_RX_H */
