/*
 * driver.c - runs a fuzz target without libFuzzer: every file of the
 * corpus directories given, then FUZZ_RUNS (default 2000) mutations of
 * them (bit flips, byte overwrites with boundary values, big-endian
 * length fields set to extremes, truncation, extension), seeded by
 * FUZZ_SEED. A crash or a sanitizer report is the failure; at the end it
 * prints "N passed, 0 failed" where N is the inputs run.
 */
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "fuzz.h"

#define FUZZ_MAX_INPUT (1 << 20)
#define MAX_SEEDS 4096

static uint64_t rng_state;

static uint64_t next(void)
{
	rng_state ^= rng_state << 13;
	rng_state ^= rng_state >> 7;
	rng_state ^= rng_state << 17;
	return rng_state;
}

static uint8_t *seeds[MAX_SEEDS];
static size_t seed_len[MAX_SEEDS];
static int nseeds;

static void load_file(const char *path)
{
	FILE *f = fopen(path, "rb");
	uint8_t *buf;
	size_t n;

	if (!f)
		return;
	if (nseeds >= MAX_SEEDS) {
		/* never a seed left out unsaid: the replay is the test */
		fprintf(stderr, "driver: more than %d seeds (at %s)\n",
			MAX_SEEDS, path);
		exit(2);
	}
	buf = malloc(FUZZ_MAX_INPUT);
	n = fread(buf, 1, FUZZ_MAX_INPUT, f);
	fclose(f);
	seeds[nseeds] = realloc(buf, n ? n : 1);	/* only what it holds */
	seed_len[nseeds++] = n;
}

static void load(const char *path)
{
	struct stat st;
	DIR *d;
	struct dirent *e;
	char p[1024];

	if (stat(path, &st) < 0)
		return;
	if (!S_ISDIR(st.st_mode)) {
		load_file(path);
		return;
	}
	d = opendir(path);
	while (d && (e = readdir(d))) {
		if (e->d_name[0] == '.')
			continue;
		snprintf(p, sizeof(p), "%s/%s", path, e->d_name);
		load(p);
	}
	if (d)
		closedir(d);
}

static size_t mutate(uint8_t *b, size_t n)
{
	static const uint32_t extremes[] = { 0, 1, 0x7fffffff, 0x80000000,
					     0xffffffff, 0xfffffff0, 614400 };
	int ops = 1 + (int)(next() % 4);

	for (int i = 0; i < ops; i++) {
		size_t at = n ? next() % n : 0;
		switch (next() % 6) {
		case 0: if (n) b[at] ^= (uint8_t)(1u << (next() % 8)); break;
		case 1: if (n) b[at] = (uint8_t)next(); break;
		case 2:
			if (n >= 4 && at + 4 <= n) {
				uint32_t v = extremes[next() % 7];
				b[at] = (uint8_t)(v >> 24);
				b[at + 1] = (uint8_t)(v >> 16);
				b[at + 2] = (uint8_t)(v >> 8);
				b[at + 3] = (uint8_t)v;
			}
			break;
		case 3: n = at; break;
		case 4:
			if (n + 16 < FUZZ_MAX_INPUT) {
				for (int k = 0; k < 16; k++)
					b[n + (size_t)k] = (uint8_t)next();
				n += 16;
			}
			break;
		default: if (n) b[at] = b[next() % n]; break;
		}
	}
	return n;
}

int main(int argc, char **argv)
{
	const char *r = getenv("FUZZ_RUNS"), *s = getenv("FUZZ_SEED");
	long runs = r ? atol(r) : 2000, done = 0;
	uint8_t *buf = malloc(FUZZ_MAX_INPUT);

	rng_state = s ? strtoull(s, NULL, 0) : 0x9e3779b97f4a7c15ULL;
	for (int i = 1; i < argc; i++)
		load(argv[i]);
	if (!nseeds) {
		seeds[0] = calloc(1, 64);
		seed_len[0] = 64;
		nseeds = 1;
	}
	for (int i = 0; i < nseeds; i++, done++)
		LLVMFuzzerTestOneInput(seeds[i], seed_len[i]);
	for (long i = 0; i < runs; i++, done++) {
		int k = (int)(next() % (uint64_t)nseeds);
		memcpy(buf, seeds[k], seed_len[k]);
		size_t n = mutate(buf, seed_len[k]);
		LLVMFuzzerTestOneInput(buf, n);
	}
	printf("%ld passed, 0 failed\n", done);
	for (int i = 0; i < nseeds; i++)
		free(seeds[i]);
	free(buf);
	return 0;
}
