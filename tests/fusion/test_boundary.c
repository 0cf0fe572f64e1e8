/*
 * test_boundary.c - no C++ exception crosses fusion.h. Compiled as C: what
 * a C caller (the daemon) sees when the core or OpenCV throws.
 *
 *  - a corrupt cascade file (frontal, then profile): OpenCV's XML parser
 *    throws cv::Exception inside fusion_create(); it returns NULL with the
 *    error in one printable line;
 *  - an allocation failure at every allocation of fusion_create() (face
 *    detection on: a throwing new in our code, cv::Exception "Failed to
 *    allocate" and std::bad_alloc in OpenCV's cascade loading);
 *  - an allocation failure at every allocation of a fusion_step() that runs
 *    the face test without its arena (face_arena_kb = 0: the allocations
 *    inside detectMultiScale are the heap's): -ENOMEM or -EIO with
 *    fusion_last_error(), and the object still works;
 *  - every other entry point with every allocation failing;
 *  - a frame too large for the face test is refused before OpenCV sees it.
 * The failures come from the LD_PRELOAD shim (tests/shim/malloc_count.c,
 * malloc_count_fail()); the test re-executes itself under it.
 */
#include <dlfcn.h>
#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "drivers/sim/sim.h"
#include "fusion/fusion.h"
#include "tests/harness.h"

#define CASCADES "/usr/share/opencv4/haarcascades"

typedef void (*arm_fn)(int);
typedef long (*get_fn)(void);
typedef void (*fail_fn)(long, int);

static arm_fn arm;
static get_fn count;
static fail_fn fail;

static void reexec(char **argv)
{
	const char *build = getenv("BUILD") ? getenv("BUILD") : "build";
	char shim[512];

	snprintf(shim, sizeof(shim), "%s/lib/malloc_count.so", build);
	if (access(shim, R_OK) != 0) {
		printf("FAIL - malloc-counting shim %s not built\n", shim);
		printf("0 passed, 1 failed\n");
		exit(1);
	}
	setenv("LD_PRELOAD", shim, 1);
	setenv("MALLOC_COUNT_ACTIVE", "1", 1);
	execv("/proc/self/exe", argv);
	perror("execv");
	exit(1);
}

/* One printable line (what the daemon will log). */
static int printable(const char *s)
{
	for (; *s; s++)
		if ((unsigned char)*s < 0x20 || (unsigned char)*s == 0x7f)
			return 0;
	return 1;
}

static void config(struct fusion_config *c, int face, const char *dir)
{
	fusion_config_default(c, 4, 20);
	c->face_detection = face;
	if (dir)
		snprintf(c->cascade_dir, sizeof(c->cascade_dir), "%s", dir);
}

/* dir/name: the first `keep` bytes of the shipped file (0: all of it). */
static void copy_cascade(const char *dir, const char *name, long keep)
{
	char src[512], dst[512], buf[65536];
	FILE *in, *out;
	size_t n;
	long left = keep ? keep : -1;

	snprintf(src, sizeof(src), "%s/%s", CASCADES, name);
	snprintf(dst, sizeof(dst), "%s/%s", dir, name);
	in = fopen(src, "rb");
	out = fopen(dst, "wb");
	while (in && out && left != 0 &&
	       (n = fread(buf, 1, left > 0 && left < (long)sizeof(buf)
					  ? (size_t)left : sizeof(buf), in)) > 0) {
		fwrite(buf, 1, n, out);
		if (left > 0)
			left -= (long)n;
	}
	if (in)
		fclose(in);
	if (out)
		fclose(out);
}

static void test_corrupt_cascades(void)
{
	char dir[] = "/tmp/mocap-boundary-XXXXXX", err[512];
	struct fusion_config c;
	struct fusion *f;

	if (!mkdtemp(dir))
		return;
	/* frontal cut short, profile whole: the first load throws */
	copy_cascade(dir, "haarcascade_frontalface_alt2.xml", 3000);
	copy_cascade(dir, "haarcascade_profileface.xml", 0);
	config(&c, 1, dir);
	err[0] = '\0';
	f = fusion_create(&c, err, sizeof(err));
	CHECK(!f && strstr(err, "fusion_create") && strstr(err, "OpenCV") &&
		      strstr(err, "frontalface") && printable(err),
	      "a truncated frontal cascade: cv::Exception caught, NULL and one "
	      "line (%s)", err);
	fusion_destroy(f);
	/* frontal whole, profile garbage: the second load throws */
	copy_cascade(dir, "haarcascade_frontalface_alt2.xml", 0);
	{
		char p[600];
		FILE *g;

		snprintf(p, sizeof(p), "%s/haarcascade_profileface.xml", dir);
		g = fopen(p, "w");
		if (g) {
			fputs("<?xml version=\"1.0\"?>\n<opencv_storage>\n<cascade"
			      "><width>x\x01\x02</width>\n", g);
			fclose(g);
		}
	}
	err[0] = '\0';
	f = fusion_create(&c, err, sizeof(err));
	CHECK(!f && strstr(err, "fusion_create") && strstr(err, "OpenCV") &&
		      printable(err),
	      "a garbage profile cascade: cv::Exception caught, NULL and one "
	      "line (%s)", err);
	fusion_destroy(f);
	/* a missing file is no exception: the detector's own message */
	snprintf(c.cascade_dir, sizeof(c.cascade_dir), "%s/none", dir);
	f = fusion_create(&c, err, sizeof(err));
	CHECK(!f && strstr(err, "cannot load the frontal face cascade"),
	      "a missing cascade: NULL and the detector's message (%s)", err);
	{
		char p[600];

		snprintf(p, sizeof(p), "%s/haarcascade_frontalface_alt2.xml",
			 dir);
		unlink(p);
		snprintf(p, sizeof(p), "%s/haarcascade_profileface.xml", dir);
		unlink(p);
		rmdir(dir);
	}
}

/*
 * fusion_create() with its nth allocation failing, for every n up to the
 * first that does not fail (stepping past the first 400: the cascades'
 * XML parse makes thousands).
 */
static void test_create_failing(void)
{
	struct fusion_config c;
	struct fusion *f;
	char err[512];
	long total, before;
	int runs = 0, nulls = 0, caught = 0, silent = 0, bad_text = 0;

	config(&c, 1, NULL);
	before = count();
	arm(1);
	f = fusion_create(&c, err, sizeof(err));
	arm(0);
	total = count() - before;
	fusion_destroy(f);
	CHECK(f && total > 0, "fusion_create with face detection makes %ld "
	      "allocations", total);
	for (long n = 1; n <= total; n += n < 400 ? 1 : total / 200 + 1) {
		err[0] = '\0';
		arm(1);
		fail(n, 0);
		f = fusion_create(&c, err, sizeof(err));
		fail(0, 0);
		arm(0);
		runs++;
		if (f) {
			fusion_destroy(f);
			continue;
		}
		nulls++;
		if (!err[0])
			silent++;
		if (!printable(err))
			bad_text++;
		if (strstr(err, "bad_alloc") || strstr(err, "OpenCV"))
			caught++;
	}
	CHECK(runs > 0 && silent == 0 && bad_text == 0,
	      "fusion_create, allocation %d of %ld failing in turn: returned "
	      "every time, %d NULL, each with a printable message", runs, total,
	      nulls);
	CHECK(caught > 0, "of those, %d failures were exceptions caught at the "
	      "boundary (std::bad_alloc or cv::Exception)", caught);
}

/* Framesets with colour and a head in view: the face test runs. */
static int sim_framesets(struct sim **s)
{
	struct sim_options o;
	char err[256], why[128];
	const char *build = getenv("BUILD") ? getenv("BUILD") : "build";

	sim_options_default(&o);
	sim_options_set(&o, "width", "320", why, sizeof(why));
	sim_options_set(&o, "height", "240", why, sizeof(why));
	snprintf(o.face_image, sizeof(o.face_image), "%s/share/face.ppm", build);
	*s = sim_create(&o, err, sizeof(err));
	if (!*s)
		printf("# sim_create: %s\n", err);
	return *s != NULL;
}

static void test_step_failing(void)
{
	static struct frameset fs;
	static struct unified_skeleton u;
	struct fusion_config c;
	struct fusion *f;
	struct sim *s;
	char err[512];
	long before, total = 0;
	int errs = 0, texts = 0, named = 0, codes = 1, k = 0;

	if (!sim_framesets(&s))
		return;
	config(&c, 1, NULL);
	c.face_rotate = 0;	/* the cascades on every camera, every step */
	/* Without its arena (fusion/arena.h) the face test's OpenCV
	 * allocations are the heap's, which is where failures are injected;
	 * with it there are none (tests/fusion/test_noalloc.cpp). */
	c.face_arena_kb = 0;
	f = fusion_create(&c, err, sizeof(err));
	CHECK(f != NULL, "fusion with face detection (%s)", f ? "" : err);
	if (!f) {
		sim_destroy(s);
		return;
	}
	for (int i = 0; i < 10; i++) {
		sim_next(s, &fs, NULL);
		fusion_step(f, &fs, &u);
	}
	/* Count the allocations of one step; then fail each in turn. */
	for (int tries = 0; tries < 20 && !total; tries++) {
		sim_next(s, &fs, NULL);
		before = count();
		arm(1);
		fusion_step(f, &fs, &u);
		arm(0);
		total = count() - before;
	}
	CHECK(total > 0, "a step with the face test allocates (%ld, inside "
	      "OpenCV's detectMultiScale)", total);
	for (long n = 1; n <= total; n++) {
		int rc;

		sim_next(s, &fs, NULL);
		arm(1);
		fail(n, 0);
		rc = fusion_step(f, &fs, &u);
		fail(0, 0);
		arm(0);
		if (rc == 0)
			continue;
		errs++;
		if (rc != -ENOMEM && rc != -EIO)
			codes = 0;
		if (fusion_last_error(f)[0] && printable(fusion_last_error(f)))
			texts++;
		if (strstr(fusion_last_error(f), "fusion_step:"))
			named++;
		if (k++ < 2)
			printf("# allocation %ld failing: rc %d, %s\n", n, rc,
			       fusion_last_error(f));
	}
	CHECK(errs > 0 && codes && texts == errs && named == errs,
	      "fusion_step, each of its %ld allocations failing in turn: %d "
	      "steps returned -ENOMEM or -EIO with fusion_last_error() naming "
	      "fusion_step, none aborted", total, errs);
	sim_next(s, &fs, NULL);
	CHECK(fusion_step(f, &fs, &u) == 0 && !fusion_last_error(f)[0],
	      "the next step succeeds and clears fusion_last_error()");
	/* A frame too large for the face test never reaches OpenCV. */
	sim_next(s, &fs, NULL);
	fs.cam[0].k.width = 4000;
	fs.cam[0].k.height = 3000;
	CHECK(fusion_step(f, &fs, &u) == -EINVAL,
	      "a 4000x3000 colour frame is refused (-EINVAL) before OpenCV");
	fusion_destroy(f);
	sim_destroy(s);
}

/* Every other entry point with every allocation failing. */
static void test_others_failing(void)
{
	struct fusion_config c;
	struct fusion *f;
	struct fusion_camera_report rep;
	struct fusion_timing tm;
	struct pose p = { { 1, 0, 0, 0, 1, 0, 0, 0, 1 }, { 0, 1, 2 } }, q;
	float bones[SKELETON_MAX_BONES];
	char err[512], why[128];
	int ok = 1, rc[10];

	config(&c, 0, NULL);
	f = fusion_create(&c, err, sizeof(err));
	if (!CHECK(f != NULL, "fusion without face detection (%s)",
		   f ? "" : err))
		return;
	arm(1);
	fail(1, 1);
	fusion_config_default(&c, 4, 20);
	rc[0] = fusion_config_set(&c, "sigma", "1.5", why, sizeof(why)) == 0;
	rc[1] = fusion_config_check(&c, why, sizeof(why)) == 0;
	rc[2] = fusion_set_extrinsics(f, 1, &p) == 0;
	rc[3] = fusion_get_extrinsics(f, 1, &q, NULL, NULL) == 0;
	rc[4] = fusion_camera_report(f, 0, &rep) == 0;
	rc[5] = fusion_last_timing(f, &tm) == -ENODATA;
	rc[6] = fusion_ideal_bones(f, bones) == 0;
	rc[7] = fusion_save_calibration(f, "/tmp/mocap-boundary-calib", err,
					sizeof(err)) < 0;	/* no fopen */
	rc[8] = fusion_load_calibration(f, "/tmp/mocap-boundary-calib", why,
					sizeof(why)) < 0;
	rc[9] = fusion_create(&c, why, sizeof(why)) == NULL;
	fusion_destroy(f);
	fail(0, 0);
	arm(0);
	for (int i = 0; i < 10; i++) {
		if (!rc[i])
			printf("# call %d did not return its code\n", i);
		ok &= rc[i];
	}
	CHECK(ok, "every other entry point returns its code with every "
	      "allocation failing (save: %s)", err);
	unlink("/tmp/mocap-boundary-calib");
}

int main(int argc, char **argv)
{
#if defined(__SANITIZE_ADDRESS__)
	test_skip("ASan replaces malloc: the failing shim cannot preload");
#endif
	if (!getenv("MALLOC_COUNT_ACTIVE"))
		reexec(argv);
	arm = (arm_fn)(uintptr_t)dlsym(RTLD_DEFAULT, "malloc_count_arm");
	count = (get_fn)(uintptr_t)dlsym(RTLD_DEFAULT, "malloc_count_get");
	fail = (fail_fn)(uintptr_t)dlsym(RTLD_DEFAULT, "malloc_count_fail");
	if (!CHECK(arm && count && fail, "the failing shim is preloaded"))
		return test_done();
	test_corrupt_cascades();
	test_create_failing();
	test_step_failing();
	test_others_failing();
	return test_done();
}
