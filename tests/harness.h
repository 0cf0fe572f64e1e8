/*
 * harness.h - the one test harness, for C and C++ tests alike.
 *
 * Each check prints "ok - what" or "FAIL - what (file:line)"; test_done()
 * prints "N passed, N failed" and returns the exit status (1 on any
 * failure). A test that cannot run here calls test_skip(why), which prints
 * "SKIP - why" and exits 77: the runner reports it as skipped, never passed.
 * TEST_SEED (environment) sets the seed tests use for random inputs.
 */
#ifndef MOCAP_TEST_HARNESS_H
#define MOCAP_TEST_HARNESS_H

#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

static int test_passed_, test_failed_;

static inline int test_check_(int ok, const char *file, int line,
			      const char *fmt, ...)
	__attribute__((format(printf, 4, 5)));

static inline int test_check_(int ok, const char *file, int line,
			      const char *fmt, ...)
{
	va_list ap;

	fputs(ok ? "ok - " : "FAIL - ", stdout);
	va_start(ap, fmt);
	vprintf(fmt, ap);
	va_end(ap);
	if (!ok)
		printf(" (%s:%d)", file, line);
	putchar('\n');
	fflush(stdout);
	if (ok)
		test_passed_++;
	else
		test_failed_++;
	return ok;
}

/* CHECK(condition, "printf-style description", ...) */
#define CHECK(cond, ...) test_check_(!!(cond), __FILE__, __LINE__, __VA_ARGS__)

static inline uint64_t test_seed(void)
{
	const char *s = getenv("TEST_SEED");
	uint64_t seed = s ? strtoull(s, NULL, 0) : 20261212u;

	printf("# seed %llu (set TEST_SEED to change)\n",
	       (unsigned long long)seed);
	return seed;
}

static inline void test_skip(const char *why)
{
	printf("SKIP - %s\n", why);
	printf("0 passed, 0 failed, 1 skipped\n");
	fflush(stdout);
	exit(77);
}

/* Re-runs the test (argv[0]) in a private network namespace with loopback
 * multicast routed, once (MOCAP_TEST_NETNS marks the second run), so its
 * LCM traffic meets no other test's; skipped where unshare -n is refused. */
static inline void test_private_netns(char **argv)
{
	if (getenv("MOCAP_TEST_NETNS"))
		return;
	setenv("MOCAP_TEST_NETNS", "1", 1);
	execlp("unshare", "unshare", "-n", "sh", "-c",
	       "ip link set lo up && ip route add 224.0.0.0/4 dev lo "
	       "&& exec \"$0\"", argv[0], (char *)NULL);
	test_skip("cannot enter a network namespace (unshare -n)");
}

static inline int test_done(void)
{
	printf("%d passed, %d failed\n", test_passed_, test_failed_);
	fflush(stdout);
	return test_failed_ ? 1 : 0;
}

#endif /* MOCAP_TEST_HARNESS_H */
