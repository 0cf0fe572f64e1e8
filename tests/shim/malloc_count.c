/*
 * malloc_count.c - an LD_PRELOAD shim that counts heap allocations.
 *
 * Counts malloc, calloc, realloc, posix_memalign, aligned_alloc, memalign
 * and valloc calls made anywhere in the process (our code, OpenCV, FLANN,
 * GLib inside LCM, every thread) while armed. -Wl,--wrap=malloc would only
 * see calls from objects linked statically; the preload sees them all.
 * The program under test finds the control functions with dlsym():
 *   void malloc_count_arm(int on);  long malloc_count_get(void);
 *   void malloc_count_fail(long nth, int persist);
 * malloc_count_fail() injects allocation failures (SQLite's test_malloc
 * does the same): while armed, the nth allocation from now (1 = the next)
 * returns NULL, and with persist every one after it too; nth 0 stops
 * failing. Failures are counted by malloc_count_failed().
 * With MALLOC_COUNT_TRACE=1 the first few armed allocations print a
 * backtrace to stderr, to find who allocated.
 * With MALLOC_COUNT_SIGNALS=FILE a program that knows nothing of the shim
 * (a real tool under test) is counted from outside: SIGUSR1 zeroes the
 * count and arms, SIGUSR2 disarms and writes the count, in decimal and a
 * newline, to FILE (created at load once the handlers are in place).
 */
#include <errno.h>
#include <execinfo.h>
#include <fcntl.h>
#include <signal.h>
#include <stdatomic.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

extern void *__libc_malloc(size_t);
extern void *__libc_calloc(size_t, size_t);
extern void *__libc_realloc(void *, size_t);
extern void *__libc_memalign(size_t, size_t);
extern void __libc_free(void *);

void malloc_count_arm(int on);
long malloc_count_get(void);
void malloc_count_fail(long nth, int persist);
long malloc_count_failed(void);

static atomic_int armed;
static atomic_long count;
static atomic_int traced;
static __thread int in_trace;
static atomic_long fail_at;	/* count value that fails, 0 none */
static atomic_int fail_persist;
static atomic_long failed;

void malloc_count_arm(int on)
{
	atomic_store(&armed, on);
}

long malloc_count_get(void)
{
	return atomic_load(&count);
}

void malloc_count_fail(long nth, int persist)
{
	atomic_store(&fail_persist, persist);
	atomic_store(&fail_at, nth > 0 ? atomic_load(&count) + nth : 0);
}

long malloc_count_failed(void)
{
	return atomic_load(&failed);
}

static int signal_fd = -1;

static void on_usr1(int sig)
{
	(void)sig;
	atomic_store(&count, 0);
	atomic_store(&armed, 1);
}

static void on_usr2(int sig)
{
	char buf[24];
	int i = (int)sizeof(buf);
	long c;

	(void)sig;
	atomic_store(&armed, 0);
	c = atomic_load(&count);
	buf[--i] = '\n';
	do {
		buf[--i] = (char)('0' + c % 10);
		c /= 10;
	} while (c && i > 0);
	if (signal_fd >= 0 && write(signal_fd, buf + i, sizeof(buf) - (size_t)i) < 0)
		return;
}

__attribute__((constructor)) static void signals_init(void)
{
	const char *path = getenv("MALLOC_COUNT_SIGNALS");
	struct sigaction sa;

	if (!path || !*path)
		return;
	memset(&sa, 0, sizeof(sa));
	sa.sa_flags = SA_RESTART;
	sa.sa_handler = on_usr1;
	sigaction(SIGUSR1, &sa, NULL);
	sa.sa_handler = on_usr2;
	sigaction(SIGUSR2, &sa, NULL);
	/* last: once FILE exists, the signals are ours */
	signal_fd = open(path, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
}

/* Count an allocation; 1 when it is to fail. */
static int note(void)
{
	const char *t;
	void *frames[24];
	long c, at;
	int n;

	if (!atomic_load(&armed) || in_trace)
		return 0;
	c = atomic_fetch_add(&count, 1) + 1;
	at = atomic_load(&fail_at);
	if (at && (c == at || (c > at && atomic_load(&fail_persist)))) {
		atomic_fetch_add(&failed, 1);
		errno = ENOMEM;	/* as malloc(3) does */
		return 1;
	}
	t = getenv("MALLOC_COUNT_TRACE");
	if (!t || *t != '1' || atomic_fetch_add(&traced, 1) >= 8)
		return 0;
	in_trace = 1;
	n = backtrace(frames, 24);
	write(2, "malloc_count: allocation while armed:\n", 38);
	backtrace_symbols_fd(frames, n, 2);
	in_trace = 0;
	return 0;
}

void *malloc(size_t n)
{
	return note() ? NULL : __libc_malloc(n);
}

void *calloc(size_t a, size_t b)
{
	return note() ? NULL : __libc_calloc(a, b);
}

void *realloc(void *p, size_t n)
{
	return note() ? NULL : __libc_realloc(p, n);
}

void free(void *p)
{
	__libc_free(p);
}

void *memalign(size_t align, size_t n)
{
	return note() ? NULL : __libc_memalign(align, n);
}

void *aligned_alloc(size_t align, size_t n)
{
	return note() ? NULL : __libc_memalign(align, n);
}

void *valloc(size_t n)
{
	return note() ? NULL
		      : __libc_memalign((size_t)sysconf(_SC_PAGESIZE), n);
}

int posix_memalign(void **out, size_t align, size_t n)
{
	void *p;

	p = note() ? NULL : __libc_memalign(align, n);
	if (!p)
		return 12; /* ENOMEM */
	*out = p;
	return 0;
}
