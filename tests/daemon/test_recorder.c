/*
 * test_recorder.c - takes are valid LCM logs (read back with liblcm's own
 * lcm_eventlog reader), overflow is counted, kill -9 leaves a file that
 * reads cleanly up to its last whole event.
 *
 * It #includes recorder.c (STYLE practice 13a) for one thing only: to
 * hold the writer's status mutex, which stalls the writer exactly like a
 * disk that stopped answering, so that the overflow test is deterministic.
 *
 * Modes used by the shell tests:
 *   test_recorder --enospc DIR   DIR on a small tmpfs: a full disk ends the
 *                                take cleanly (test_recorder_enospc.sh)
 *   test_recorder --make DIR     write a finished take and a killed take
 *                                into DIR, print their paths (for the
 *                                Python reader, test_recorder_py.sh)
 */
#include "daemon/recorder.c"

#include <lcm/eventlog.h>
#include <signal.h>
#include <sys/wait.h>

#include "tests/harness.h"

static uint64_t g_seed;

/* Message i of a deterministic stream: channel, length and bytes. */
static uint64_t mix(uint64_t x)
{
	x ^= x >> 33;
	x *= 0xff51afd7ed558ccdULL;
	x ^= x >> 33;
	x *= 0xc4ceb9fe1a85ec53ULL;
	return x ^ (x >> 33);
}

static const char *msg_channel(int i)
{
	static const char *const ch[] = { "MOCAP_CAMERA", "MOCAP_SKELETON",
					  "MOCAP_TRUTH", "MOCAP_STATUS" };
	return i == 0 ? "MOCAP_TRIGGER" : ch[mix(g_seed + (uint64_t)i) % 4];
}

static size_t msg_len(int i, size_t max)
{
	return 1 + mix(g_seed ^ ((uint64_t)i << 20)) % max;
}

static void msg_fill(int i, uint8_t *buf, size_t len)
{
	uint64_t x = mix(g_seed + 977 * (uint64_t)i);
	size_t k;

	for (k = 0; k < len; k++) {
		if ((k & 7) == 0)
			x = mix(x + k);
		buf[k] = (uint8_t)(x >> (8 * (k & 7)));
	}
}

static int64_t msg_utime(int i)
{
	return 1765000000000000LL + (int64_t)i * 33333;
}

/*
 * Read a log with liblcm's reader; check event k is message idx[k] of
 * the stream (or message first+k when idx is NULL; lengths up to maxlen).
 * Returns the number of events that matched, -1 at the first mismatch.
 * *whole gets their total size.
 */
static int read_back_idx(const char *path, const int *idx, int nidx,
			 int first, size_t maxlen, int64_t *whole)
{
	lcm_eventlog_t *log = lcm_eventlog_create(path, "r");
	lcm_eventlog_event_t *e;
	static uint8_t want[1 << 20];
	int n = 0;

	*whole = 0;
	if (!log)
		return -1;
	while ((e = lcm_eventlog_read_next_event(log))) {
		int i = idx ? (n < nidx ? idx[n] : -1) : first + n;
		size_t len = msg_len(i, maxlen);
		int ok;

		if (i < 0) {
			printf("# more events than messages queued\n");
			lcm_eventlog_free_event(e);
			lcm_eventlog_destroy(log);
			return -1;
		}
		msg_fill(i, want, len);
		ok = e->eventnum == n && e->timestamp == msg_utime(i) &&
		     !strcmp(e->channel, msg_channel(i)) &&
		     (size_t)e->datalen == len && !memcmp(e->data, want, len);
		*whole += LCM_EV_HDR + e->channellen + e->datalen;
		lcm_eventlog_free_event(e);
		if (!ok) {
			printf("# event %d differs from message %d\n", n, i);
			lcm_eventlog_destroy(log);
			return -1;
		}
		n++;
	}
	lcm_eventlog_destroy(log);
	return n;
}

static int read_back(const char *path, int first, size_t maxlen,
		     int64_t *whole)
{
	return read_back_idx(path, NULL, 0, first, maxlen, whole);
}

static int64_t file_size(const char *path)
{
	struct stat st;

	return stat(path, &st) == 0 ? (int64_t)st.st_size : -1;
}

static int write_msg(struct recorder *r, int i, size_t maxlen)
{
	static uint8_t buf[1 << 20];
	size_t len = msg_len(i, maxlen);

	msg_fill(i, buf, len);
	return recorder_write(r, msg_channel(i), msg_utime(i), buf, len);
}

/* Wait (up to 5 s) until the writer has put `events` events in the take. */
static int wait_events(struct recorder *r, int64_t events)
{
	struct recorder_status st;
	int k;

	for (k = 0; k < 5000; k++) {
		recorder_status(r, &st);
		if (st.events >= events)
			return 1;
		usleep(1000);
	}
	return 0;
}

static char g_dirs[8][64];
static int g_ndirs;

/* Remove the test's directories (flat, or one level of files). */
static void cleanup_dirs(void)
{
	char cmd[600];
	int i;

	for (i = 0; i < g_ndirs; i++) {
		snprintf(cmd, sizeof(cmd), "rm -rf '%s'", g_dirs[i]);
		if (system(cmd) != 0)
			printf("# could not remove %s\n", g_dirs[i]);
	}
}

static char *tmpdir(char *buf, size_t len)
{
	snprintf(buf, len, "/tmp/mocap-rec-XXXXXX");
	if (!mkdtemp(buf))
		return NULL;
	if (g_ndirs < 8)
		snprintf(g_dirs[g_ndirs++], sizeof(g_dirs[0]), "%s", buf);
	return buf;
}

static void test_take_roundtrip(void)
{
	char dir[64], err[256], name[RECORDER_PATH_MAX];
	struct recorder_config cfg = { 0 };
	struct recorder_status st;
	struct recorder *r;
	int take = 0, take2 = 0, i, n, fails = 0;
	int64_t whole;
	const int N = 2000;
	const char *base;

	if (!tmpdir(dir, sizeof(dir)))
		abort();
	cfg.dir = dir;
	/* Room for the whole 20 MB stream: no drop whatever the disk does
	 * (overflow has its own test). */
	cfg.queue_bytes = 64u << 20;
	r = recorder_open(&cfg, err, sizeof(err));
	CHECK(r != NULL, "recorder_open %s (%s)", dir, r ? "ok" : err);
	if (!r)
		return;
	recorder_status(r, &st);
	CHECK(st.state == RECORDER_IDLE && st.disk_free > 0,
	      "idle at open; free disk %lld bytes", (long long)st.disk_free);
	CHECK(recorder_write(r, "X", 1, "a", 1) == -ENOTCONN,
	      "write while idle: -ENOTCONN");
	i = recorder_start(r, msg_utime(0), &take);
	CHECK(i == 0 && take == 1, "first take in an empty dir is take 1 "
	      "(rc %d, take %d)", i, take);
	CHECK(recorder_start(r, msg_utime(0), NULL) == -EALREADY,
	      "start while recording: -EALREADY");
	for (i = 0; i < N; i++) {
		int rc = write_msg(r, i, 20000);

		if (rc != 0) {
			if (!fails)
				printf("# message %d: %s\n", i, strerror(-rc));
			fails++;
		}
		if (i % 64 == 0)
			usleep(200);	/* a frame loop's pace, roughly */
	}
	CHECK(fails == 0, "%d messages of 1..20000 bytes queued, %d refused",
	      N, fails);
	recorder_status(r, &st);
	snprintf(name, sizeof(name), "%s", st.file);
	CHECK(st.state == RECORDER_RECORDING && st.take == 1,
	      "status: recording take 1 (%d, %d)", st.state, st.take);
	CHECK(recorder_stop(r) == 0, "stop");
	CHECK(recorder_stop(r) == -ENOTCONN, "stop again: -ENOTCONN");
	CHECK(wait_events(r, N), "writer drains all %d events", N);
	recorder_status(r, &st);
	CHECK(st.state == RECORDER_IDLE && st.events == N && st.drops == 0 &&
	      st.bytes == file_size(name),
	      "status after stop: state %d (0 idle), %lld events, %lld drops, "
	      "%lld bytes = file size %lld%s%s", st.state,
	      (long long)st.events, (long long)st.drops, (long long)st.bytes,
	      (long long)file_size(name), st.error[0] ? ", error: " : "",
	      st.error);
	base = strrchr(name, '/') ? strrchr(name, '/') + 1 : name;
	CHECK(!strncmp(base, "mocap-2025", 10) && strstr(base, "Z-take0001.lcmlog"),
	      "file named by date, time, take: %s", base);
	n = read_back(name, 0, 20000, &whole);
	CHECK(n == N && whole == file_size(name),
	      "liblcm's lcm_eventlog reader reads back all %d events, bytes "
	      "equal, channels, utimes, numbers (got %d)", N, n);

	i = recorder_start(r, msg_utime(0) + 60000000, &take2);
	CHECK(i == 0 && take2 == 2, "the next take is 2 (%d)", take2);
	CHECK(write_msg(r, 0, 100) == 0 && recorder_stop(r) == 0,
	      "write one message into take 2 and stop");
	recorder_close(r);

	r = recorder_open(&cfg, err, sizeof(err));
	i = r ? recorder_start(r, msg_utime(0) + 120000000, &take) : -1;
	CHECK(i == 0 && take == 3, "reopened on the same dir, numbering goes "
	      "on: take %d", take);
	recorder_close(r);	/* closes the running take */
	recorder_close(NULL);
}

static void test_overflow(void)
{
	char dir[64], err[256];
	struct recorder_config cfg = { 0 };
	struct recorder_status st;
	struct recorder *r;
	int i, ok = 0, again = 0, n;
	const int BURST = 1000;
	static int queued[1001];
	int64_t whole;

	if (!tmpdir(dir, sizeof(dir)))
		abort();
	cfg.dir = dir;
	cfg.queue_bytes = 64u << 10;
	cfg.max_event_bytes = 4096;
	r = recorder_open(&cfg, err, sizeof(err));
	if (!CHECK(r != NULL, "open with a 64 KiB queue (%s)", r ? "ok" : err))
		return;
	recorder_start(r, msg_utime(0), NULL);
	queued[ok++] = 0;
	CHECK(write_msg(r, 0, 1000) == 0 && wait_events(r, 1),
	      "first message written");
	/* The disk stops answering: the writer blocks on its next update. */
	pthread_mutex_lock(&r->mu);
	for (i = 1; i <= BURST; i++) {
		int rc = write_msg(r, i, 1000);

		if (rc == 0)
			queued[ok++] = i;
		else if (rc == -EAGAIN)
			again++;
	}
	pthread_mutex_unlock(&r->mu);
	CHECK(again > 0 && ok > 1 && ok - 1 + again == BURST,
	      "a burst of %d into a stalled 64 KiB queue: %d queued, %d "
	      "refused with -EAGAIN, never blocked", BURST, ok - 1, again);
	recorder_status(r, &st);
	CHECK(st.drops == again && st.drops_total == again,
	      "status counts every drop: %lld (expected %d)",
	      (long long)st.drops, again);
	CHECK(st.queue_high <= st.queue_bytes && st.queue_high > 60000,
	      "queue high-water %zu of %zu bytes", st.queue_high,
	      st.queue_bytes);
	{
		static uint8_t big[5000];

		CHECK(recorder_write(r, "MOCAP_CAMERA", 1, big, sizeof(big)) ==
		      -EMSGSIZE, "a 5000-byte message over max_event_bytes "
		      "4096: -EMSGSIZE");
	}
	recorder_status(r, &st);
	CHECK(st.drops == again + 1, "and it is counted as a drop (%lld)",
	      (long long)st.drops);
	CHECK(recorder_write(r, "", 1, "a", 1) == -EINVAL &&
	      recorder_write(r, "A_CHANNEL_NAME_LONGER_THAN_SIXTY_THREE_BYTES"
			     "_IS_NOT_AN_LCM_CHANNEL", 1, "a", 1) == -EINVAL,
	      "empty and over-long channel names: -EINVAL");
	recorder_stop(r);
	recorder_status(r, &st);
	n = 0;
	if (wait_events(r, ok)) {
		recorder_status(r, &st);
		n = read_back_idx(st.file, queued, ok, 0, 1000, &whole);
	}
	CHECK(n == ok, "the take holds exactly the %d messages queued, in "
	      "order, and none refused (read %d)", ok, n);
	recorder_close(r);
}

/* Child: record until killed. Never returns. */
static void writer_child(const char *dir)
{
	struct recorder_config cfg = { 0 };
	struct recorder *r;
	char err[256];
	int i;

	cfg.dir = dir;
	cfg.queue_bytes = 8u << 20;
	cfg.fsync_ms = 50;
	r = recorder_open(&cfg, err, sizeof(err));
	if (!r || recorder_start(r, msg_utime(0), NULL) < 0)
		_exit(3);
	for (i = 0;; i++) {
		while (write_msg(r, i, 4000) == -EAGAIN)
			usleep(100);
		if (i % 16 == 0)
			usleep(500);
	}
}

/* The single take file in dir, into path. */
static int find_take(const char *dir, char *path, size_t len)
{
	DIR *d = opendir(dir);
	struct dirent *de;
	int found = 0;

	if (!d)
		return 0;
	while ((de = readdir(d)))
		if (strstr(de->d_name, ".lcmlog") &&
		    strlen(dir) + strlen(de->d_name) + 2 <= len) {
			memcpy(path, dir, strlen(dir));
			path[strlen(dir)] = '/';
			memcpy(path + strlen(dir) + 1, de->d_name,
			       strlen(de->d_name) + 1);
			found++;
		}
	closedir(d);
	return found == 1;
}

static int kill9_take(const char *dir, char *path, size_t len, int verbose)
{
	pid_t pid;
	int k, status, n;
	int64_t whole, size = 0;

	pid = fork();
	if (pid == 0)
		writer_child(dir);
	for (k = 0; k < 10000; k++) {
		if (find_take(dir, path, len) && (size = file_size(path)) > 512 * 1024)
			break;
		usleep(1000);
	}
	kill(pid, SIGKILL);
	waitpid(pid, &status, 0);
	if (!verbose)
		return 0;
	CHECK(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL &&
	      size > 512 * 1024, "writer child killed with SIGKILL mid-take, "
	      "file had %lld bytes", (long long)size);
	n = read_back(path, 0, 4000, &whole);
	size = file_size(path);
	CHECK(n > 100, "the killed take reads back: %d whole events, each "
	      "the message sent, numbered 0..%d", n, n - 1);
	CHECK(size - whole >= 0 && size - whole < LCM_EV_HDR + 63 + 4000,
	      "nothing but at most one partial last event follows them "
	      "(%lld of %lld bytes)", (long long)(size - whole),
	      (long long)size);
	return n;
}

/*
 * Copy src to dst cut `cut` bytes before its end: a write torn by a power
 * cut in the middle of the last event. Returns 0 or -1.
 */
static int copy_torn(const char *src, const char *dst, int64_t cut)
{
	static uint8_t buf[1 << 16];
	int in = open(src, O_RDONLY), out;
	int64_t left = file_size(src) - cut;
	ssize_t n;

	out = open(dst, O_WRONLY | O_CREAT | O_TRUNC, 0644);
	if (in < 0 || out < 0 || left < 0)
		return -1;
	while (left > 0 && (n = read(in, buf, left < (int64_t)sizeof(buf) ?
				     (size_t)left : sizeof(buf))) > 0) {
		if (write(out, buf, (size_t)n) != n)
			return -1;
		left -= n;
	}
	close(in);
	close(out);
	return left == 0 ? 0 : -1;
}

static void test_kill9(void)
{
	char dir[64], path[RECORDER_PATH_MAX], torn[RECORDER_PATH_MAX + 8];
	int n, m;
	int64_t whole;

	if (!tmpdir(dir, sizeof(dir)))
		abort();
	n = kill9_take(dir, path, sizeof(path), 1);
	snprintf(torn, sizeof(torn), "%s.torn", path);
	/* tear 10 bytes into the last whole event (the kill may itself have
	 * left a partial one after it) */
	read_back(path, 0, 4000, &whole);
	if (n > 1 && copy_torn(path, torn, file_size(path) - whole + 10) == 0) {
		m = read_back(torn, 0, 4000, &whole);
		CHECK(m == n - 1 && whole < file_size(torn),
		      "the same take torn 10 bytes short of its end (power "
		      "cut mid-write) reads back its %d whole events and stops "
		      "(got %d)", n - 1, m);
	} else {
		CHECK(0, "could not make a torn copy of %s", path);
	}
}

/* ---- modes for the shell tests ---- */

static int run_enospc(const char *dir)
{
	char err[256];
	struct recorder_config cfg = { 0 };
	struct recorder_status st;
	struct recorder *r;
	int i, rc = 0, take;
	int64_t whole;
	int n, k;

	cfg.dir = dir;
	cfg.queue_bytes = 4u << 20;
	r = recorder_open(&cfg, err, sizeof(err));
	if (!CHECK(r != NULL, "open on the small tmpfs %s (%s)", dir,
		   r ? "ok" : err))
		return test_done();
	recorder_start(r, msg_utime(0), &take);
	/* ~4 MB at up to 8 KB per message into a 1 MiB file system. */
	for (i = 0; i < 1000; i++) {
		rc = write_msg(r, i, 8000);
		if (rc != 0 && rc != -EAGAIN)
			break;
		if (i % 8 == 0)
			usleep(500);
	}
	for (k = 0; k < 5000 && rc != -ENOSPC; k++) {
		usleep(1000);
		rc = recorder_write(r, "MOCAP_STATUS", 1, "x", 1);
	}
	CHECK(rc == -ENOSPC, "writes report -ENOSPC once the disk is full "
	      "(rc %d after %d messages)", rc, i);
	recorder_status(r, &st);
	CHECK(st.state == RECORDER_ERROR && st.last_errno == ENOSPC &&
	      strstr(st.error, st.file) && strstr(st.error, strerror(ENOSPC)),
	      "status: take_state 2 (ended on error), ENOSPC, \"%s\"",
	      st.error);
	CHECK(!recorder_recording(r), "the take is no longer recording");
	n = read_back(st.file, 0, 8000, &whole);
	CHECK(n > 0 && n == st.events && whole == file_size(st.file) &&
	      whole == st.bytes,
	      "the file is a clean LCM log of the first %d messages, every "
	      "byte of them kept: %lld bytes, no partial event (status: %lld "
	      "events, %lld bytes)", n, (long long)whole,
	      (long long)st.events, (long long)st.bytes);
	CHECK(st.disk_free >= 0 && st.disk_free < 64 * 1024,
	      "free disk reported: %lld bytes", (long long)st.disk_free);
	CHECK(recorder_stop(r) == 0, "stop after the error: 0");
	recorder_status(r, &st);
	CHECK(st.state == RECORDER_ERROR, "status keeps showing the error "
	      "after stop");
	unlink(st.file);
	rc = recorder_start(r, msg_utime(0) + 1000000, &take);
	CHECK(rc == 0 && write_msg(r, 0, 100) == 0 && recorder_stop(r) == 0 &&
	      wait_events(r, 1), "with room again, a new take (%d) records",
	      take);
	recorder_status(r, &st);
	CHECK(st.state == RECORDER_IDLE && st.last_errno == 0,
	      "and the error is cleared (%d)", st.state);
	recorder_close(r);
	return test_done();
}

/* FNV-1a 64 over channel, NUL, utime (8 bytes LE), data of messages
 * 0..n-1 as sent: what any reader of the take must reproduce. */
static uint64_t sent_digest(int n, size_t maxlen)
{
	static uint8_t buf[1 << 20];
	uint64_t h = 0xcbf29ce484222325ULL;
	int i, k;
	size_t j, len;

	for (i = 0; i < n; i++) {
		const char *c = msg_channel(i);
		int64_t ut = msg_utime(i);

		len = msg_len(i, maxlen);
		msg_fill(i, buf, len);
		for (j = 0; j <= strlen(c); j++)
			h = (h ^ (uint8_t)c[j]) * 0x100000001b3ULL;
		for (k = 0; k < 8; k++)
			h = (h ^ (uint8_t)((uint64_t)ut >> (8 * k))) *
			    0x100000001b3ULL;
		for (j = 0; j < len; j++)
			h = (h ^ buf[j]) * 0x100000001b3ULL;
	}
	return h;
}

static int run_make(const char *dir)
{
	char sub[RECORDER_PATH_MAX], err[256], path[RECORDER_PATH_MAX];
	struct recorder_config cfg = { 0 };
	struct recorder_status st;
	struct recorder *r;
	int i;

	snprintf(sub, sizeof(sub), "%s/done", dir);
	cfg.dir = sub;
	r = recorder_open(&cfg, err, sizeof(err));
	if (!r) {
		fprintf(stderr, "%s\n", err);
		return 1;
	}
	recorder_start(r, msg_utime(0), NULL);
	for (i = 0; i < 500; i++)
		while (write_msg(r, i, 3000) == -EAGAIN)
			usleep(100);
	recorder_status(r, &st);
	recorder_close(r);
	printf("%s %d %llu\n", st.file, 500,
	       (unsigned long long)sent_digest(500, 3000));
	snprintf(sub, sizeof(sub), "%s/killed", dir);
	mkdir(sub, 0755);
	kill9_take(sub, path, sizeof(path), 0);
	/* How many whole events the killed take holds, by liblcm. */
	{
		int64_t whole;
		int n = read_back(path, 0, 4000, &whole);

		if (n < 1)
			return 1;
		printf("%s %d %llu\n", path, n,
		       (unsigned long long)sent_digest(n, 4000));
		snprintf(sub, sizeof(sub), "%s/killed/torn.lcmlog", dir);
		if (n < 2 ||
		    copy_torn(path, sub, file_size(path) - whole + 10) < 0)
			return 1;
		printf("%s %d %llu\n", sub, n - 1,
		       (unsigned long long)sent_digest(n - 1, 4000));
	}
	return 0;
}

int main(int argc, char **argv)
{
	g_seed = test_seed();
	if (argc == 3 && !strcmp(argv[1], "--enospc"))
		return run_enospc(argv[2]);
	if (argc == 3 && !strcmp(argv[1], "--make"))
		return run_make(argv[2]);
	test_take_roundtrip();
	test_overflow();
	test_kill9();
	cleanup_dirs();
	return test_done();
}
