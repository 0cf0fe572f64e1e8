/*
 * test_sim.c - the simulator's options, determinism, frameset stream,
 * extrinsics and the "sim" source.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "drivers/sim/sim.h"
#include "tests/harness.h"

static void face_path(struct sim_options *o)
{
	const char *b = getenv("BUILD");

	snprintf(o->face_image, sizeof(o->face_image), "%s/share/face.ppm",
		 b ? b : "build");
}

static void test_options(void)
{
	struct sim_options o;
	char why[192];
	static const struct {
		const char *key, *value, *expect;
	} bad[] = {
		{"cameras", "9", "an integer between 1 and 8"},
		{"cameras", "two", "an integer between 1 and 8"},
		{"layout", "21", "20 (Kinect v1) or 25 (Kinect v2)"},
		{"scenario", "jump", "one of walk, turn, box, idle, crouch, "
		 "leave, spin, figure8, dance, reach"},
		{"fps", "0", "a number between 1 and 120"},
		{"drop_rate", "1.5", "a number between 0 and 0.9"},
		{"view_noise", "-1", "a number between 0 and 10"},
		{"camera_azimuths", "0,90,x", "a comma-separated list"},
		{"ir_holes", "maybe", "a boolean"},
		{"seed", "-3", "an unsigned 64-bit integer"},
		{"resolution", "640by480", "WIDTHxHEIGHT"},
	};

	sim_options_default(&o);
	CHECK(sim_options_check(&o, why, sizeof(why)) == 0,
	      "defaults are valid");
	CHECK(o.ncameras == 4 && o.width == 640 && o.height == 480 &&
	      !strcmp(o.scenario, "walk") && o.seed == 1,
	      "defaults: 4 cameras, walk, 640x480, seed 1");
	CHECK(sim_options_set(&o, "no_such_key", "1", why, sizeof(why)) ==
	      -ENOENT, "unknown key gives -ENOENT");
	for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		int rc = sim_options_set(&o, bad[i].key, bad[i].value, why,
					 sizeof(why));

		CHECK(rc == -EINVAL && strstr(why, bad[i].expect),
		      "%s = %s rejected: expected %s", bad[i].key,
		      bad[i].value, why);
	}
	CHECK(sim_options_set(&o, "camera_azimuths", "0, 90, 180", why,
			      sizeof(why)) == 0 &&
	      o.camera_azimuth_deg[2] == 180 &&
	      isnan(o.camera_azimuth_deg[3]), "camera_azimuths list parsed");
	CHECK(sim_options_check(&o, why, sizeof(why)) == -EINVAL &&
	      strstr(why, "camera_azimuths"), "3 azimuths for 4 cameras: %s",
	      why);
	CHECK(sim_options_set(&o, "cameras", "3", why, sizeof(why)) == 0 &&
	      sim_options_check(&o, why, sizeof(why)) == 0,
	      "3 cameras with 3 azimuths valid");
	CHECK(sim_options_set(&o, "handheld_camera", "5", why, sizeof(why)) ==
	      0 && sim_options_check(&o, why, sizeof(why)) == -EINVAL &&
	      strstr(why, "handheld_camera"), "handheld_camera past the rig: "
	      "%s", why);
	sim_options_default(&o);
	CHECK(sim_options_set(&o, "resolution", "320x240", why, sizeof(why)) ==
	      0 && o.width == 320 && o.height == 240, "resolution 320x240");
	CHECK(sim_options_set(&o, "clock_offsets_us", "0,-500,250,1000", why,
			      sizeof(why)) == 0 && o.clock_offset_us[1] == -500,
	      "clock_offsets_us parsed");
	strcpy(o.scenario, "bogus");
	CHECK(sim_options_check(&o, why, sizeof(why)) == -EINVAL &&
	      strstr(why, "scenario") && strstr(why, "bogus"),
	      "check names the scenario: %s", why);
}

static void test_create_errors(void)
{
	struct sim_options o;
	char err[256];
	struct sim *s;

	sim_options_default(&o);
	strcpy(o.face_image, "/nonexistent/face.ppm");
	s = sim_create(&o, err, sizeof(err));
	CHECK(!s && strstr(err, "face_image") && strstr(err, "/nonexistent"),
	      "missing face image is a clear error: %s", err);
	o.render_colour = 0;
	s = sim_create(&o, err, sizeof(err));
	CHECK(s != NULL, "no face needed without colour");
	sim_destroy(s);
	sim_destroy(NULL);
	o.ncameras = 0;
	s = sim_create(&o, err, sizeof(err));
	CHECK(!s && strstr(err, "cameras"), "bad option at create: %s", err);
}

/* FNV-1a over everything a frameset carries. */
static uint64_t fnv(uint64_t h, const void *p, size_t n)
{
	const uint8_t *b = p;

	for (size_t i = 0; i < n; i++)
		h = (h ^ b[i]) * 0x100000001b3ull;
	return h;
}

static uint64_t run_hash_kv(uint64_t seed, const char *scenario, int frames,
			    const char *const *kv);

static uint64_t run_hash(uint64_t seed, const char *scenario, int frames)
{
	return run_hash_kv(seed, scenario, frames, NULL);
}

/* kv: NULL or key, value, ..., NULL: more options. */
static uint64_t run_hash_kv(uint64_t seed, const char *scenario, int frames,
			    const char *const *kv)
{
	struct sim_options o;
	char err[256];
	struct sim *s;
	struct frameset fs;
	struct skeleton t;
	uint64_t h = 0xcbf29ce484222325ull;

	sim_options_default(&o);
	face_path(&o);
	o.seed = seed;
	o.width = 160;
	o.height = 120;
	o.frames = frames;
	o.start_utime = 1000000;
	snprintf(o.scenario, sizeof(o.scenario), "%s", scenario);
	for (; kv && kv[0]; kv += 2)
		if (sim_options_set(&o, kv[0], kv[1], err, sizeof(err)) < 0)
			printf("# %s: %s\n", kv[0], err);
	s = sim_create(&o, err, sizeof(err));
	if (!s) {
		printf("# %s\n", err);
		return 0;
	}
	while (sim_next(s, &fs, &t) == 0) {
		h = fnv(h, &fs.utime, sizeof(fs.utime));
		h = fnv(h, fs.present, sizeof(fs.present));
		h = fnv(h, &t, sizeof(t));
		for (int c = 0; c < fs.ncameras; c++) {
			const struct camera_frame *f = &fs.cam[c];

			if (!fs.present[c])
				continue;
			h = fnv(h, &f->utime, 8);
			h = fnv(h, &f->skel, sizeof(f->skel));
			h = fnv(h, f->depth, 160 * 120 * 2);
			h = fnv(h, f->colour, 160 * 120 * 3);
		}
	}
	sim_destroy(s);
	return h;
}

static void test_determinism(uint64_t seed)
{
	uint64_t a = run_hash(seed, "box", 60), b = run_hash(seed, "box", 60);
	uint64_t c = run_hash(seed + 1, "box", 60);

	CHECK(a != 0 && a == b, "same seed: byte-identical framesets "
	      "(%016llx)", (unsigned long long)a);
	CHECK(a != c, "different seed: different framesets");
	{
		static const char *const sc[] = {
			"leave", "spin", "figure8", "dance", "reach",
		};

		for (int i = 0; i < 5; i++) {
			a = run_hash(seed, sc[i], 30);
			b = run_hash(seed, sc[i], 30);
			c = run_hash(seed + 1, sc[i], 30);
			CHECK(a && a == b && a != c, "%s: one seed, one stream; "
			      "another seed, another", sc[i]);
		}
	}
	{
		/* the first crossing is in the room from about 3 s */
		static const char *const kv[] = {
			"surface_detail", "yes", "bystander", "yes",
			"body", "petite", "camera_tilts", "5,-5,10,0", NULL,
		};

		a = run_hash_kv(seed, "walk", 150, kv);
		b = run_hash_kv(seed, "walk", 150, kv);
		c = run_hash_kv(seed + 1, "walk", 150, kv);
		CHECK(a && a == b && a != c, "surface detail, bystander, body, "
		      "tilts: one seed, one stream; another seed, another");
	}
}

static void test_stream(uint64_t seed)
{
	struct sim_options o;
	char err[256];
	struct sim *s;
	struct frameset fs;
	struct skeleton t;
	long frames = 0, drops = 0, bad_utime = 0, bad_pose = 0, jit = 0;
	int64_t prev = -1;
	struct pose p0;

	sim_options_default(&o);
	o.seed = seed;
	o.frames = 300;
	o.drop_rate = 0.05;
	o.render_depth = o.render_colour = 0;
	o.start_utime = 1600000000000000LL;
	s = sim_create(&o, err, sizeof(err));
	if (!CHECK(s, "skeleton-only rig: %s", s ? "ok" : err))
		return;
	while (sim_next(s, &fs, &t) == 0) {
		if (fs.frame != frames)
			break;
		if (fs.utime != o.start_utime + (fs.frame * 1000000 + 15) / 30 &&
		    llabs(fs.utime - o.start_utime - fs.frame * 33333) > 1)
			bad_utime++;
		if (prev >= 0 && fs.utime <= prev)
			bad_utime++;
		prev = fs.utime;
		for (int c = 0; c < fs.ncameras; c++) {
			if (!fs.present[c]) {
				drops++;
				continue;
			}
			struct sim_cam_truth ct;

			/* its sampling instant (issue 17: a fixed phase
			 * and jitter within 3 std) plus its clock offset */
			sim_camera_truth(s, c, &ct);
			if (fs.cam[c].utime != fs.utime + ct.sample_offset_us +
			    o.clock_offset_us[c] ||
			    llabs(ct.sample_offset_us - o.sample_offset_us[c]) >
			    (long long)(3 * o.sample_jitter_us) + 1 ||
			    fs.cam[c].depth || fs.cam[c].camera != c)
				bad_utime++;
			jit += ct.sample_offset_us != o.sample_offset_us[c];
		}
		frames++;
	}
	CHECK(frames == 300, "frames 0..299 in order, then -ENODATA (%ld)",
	      frames);
	CHECK(sim_next(s, &fs, &t) == -ENODATA, "-ENODATA after the end");
	CHECK(bad_utime == 0, "utime per frameset and per camera offset "
	      "(sampling phase + jitter within 3 std + clock offset)");
	CHECK(jit > 1000, "the sampling jitter moves nearly every frame's "
	      "instant (%ld)", jit);
	CHECK(drops > 20 && drops < 110, "about 5%% of frames dropped "
	      "(%ld of 1200)", drops);
	for (int c = 0; c < 4; c++) {
		struct pose p;
		float origin[3] = {0, 0.9f, 0}, pc[3];
		double det;

		sim_extrinsics(s, c, &p);
		pose_apply_inverse(&p, origin, pc);
		det = p.r[0] * (p.r[4] * p.r[8] - p.r[5] * p.r[7]) -
		      p.r[1] * (p.r[3] * p.r[8] - p.r[5] * p.r[6]) +
		      p.r[2] * (p.r[3] * p.r[7] - p.r[4] * p.r[6]);
		if (fabs(det - 1) > 1e-9 || fabsf(pc[0]) > 0.01f ||
		    fabsf(pc[1]) > 0.05f || fabs(pc[2] - 2.5) > 0.01 ||
		    fabs(p.t[1] - 1.0) > 1e-9 ||
		    fabs(atan2(p.t[0], p.t[2]) * 180 / M_PI - 90 * c +
			 (c == 3 ? 360 : 0)) > 1e-6)
			bad_pose++;
	}
	CHECK(bad_pose == 0, "4 cameras 90 deg apart, 2.5 m out, 1 m up, "
	      "looking at the centre");
	CHECK(sim_extrinsics(s, 4, &p0) == -EINVAL,
	      "extrinsics of a camera past the rig: -EINVAL");
	sim_destroy(s);
}

/*
 * Per-camera heights and tilts: each camera stands at its height, aims at
 * the capture centre and is then pitched by its tilt (+ down), upright.
 */
static void test_rig_heights_tilts(void)
{
	static const double hgt[3] = {0.6, 1.4, 2.2}, tilt[3] = {0, 10, -15};
	struct sim_options o;
	char err[256], why[192];
	struct sim *s;
	int bad = 0;

	sim_options_default(&o);
	o.render_depth = o.render_colour = 0;
	o.ncameras = 3;
	CHECK(sim_options_set(&o, "camera_tilts", "0,30", why, sizeof(why)) ==
	      -EINVAL && strstr(why, "between -25 and 25"),
	      "camera_tilts beyond 25 deg rejected: %s", why);
	CHECK(sim_options_set(&o, "camera_heights", "0.6,1.4", why,
			      sizeof(why)) == 0 &&
	      sim_options_check(&o, why, sizeof(why)) == -EINVAL &&
	      strstr(why, "camera_heights"), "2 heights for 3 cameras: %s",
	      why);
	if (!CHECK(sim_options_set(&o, "camera_heights", "0.6, 1.4, 2.2", why,
				   sizeof(why)) == 0 &&
		   sim_options_set(&o, "camera_tilts", "0,10,-15", why,
				   sizeof(why)) == 0,
		   "camera_heights and camera_tilts lists parsed"))
		return;
	s = sim_create(&o, err, sizeof(err));
	if (!CHECK(s, "rig with per-camera heights and tilts: %s",
		   s ? "ok" : err))
		return;
	for (int c = 0; c < 3; c++) {
		struct pose p;
		double fx, fy, fz, want, got, horiz, aim;

		sim_extrinsics(s, c, &p);
		fx = p.r[2], fy = p.r[5], fz = p.r[8];
		horiz = hypot(p.t[0], p.t[2]);
		want = atan2(0.9 - hgt[c], horiz) * 180 / M_PI - tilt[c];
		got = asin(fy) * 180 / M_PI;
		/* the optical axis still points at the centre's vertical */
		aim = fx * p.t[2] - fz * p.t[0];
		if (fabs(p.t[1] - hgt[c]) > 1e-9 || fabs(got - want) > 1e-6 ||
		    fabs(p.r[3]) > 1e-9 || fabs(aim) > 1e-9 ||
		    fx * p.t[0] + fz * p.t[2] >= 0)
			bad++;
		printf("# camera %d: height %.2f m, pitch %.2f deg (want "
		       "%.2f)\n", c, p.t[1], got, want);
	}
	CHECK(bad == 0, "extrinsics: configured heights, pitch = elevation "
	      "of the centre - tilt, no roll, aimed at the centre");
	sim_destroy(s);
}

/*
 * sensor_skeleton = no: every frame carries layout 0, while depth, colour,
 * truth and the Kinect-like skeleton kept for tests are byte for byte those
 * of sensor_skeleton = yes (the same draws).
 */
static void test_no_sensor_skeleton(uint64_t seed)
{
	struct sim_options o;
	char err[256], why[128];
	struct sim *a, *b;
	struct frameset fa, fb;
	struct skeleton ta, tb, k;
	long frames = 0, empty = 0, same_img = 0, same_truth = 0;
	long kin_same = 0, kin_frames = 0, conv_ok = 0, present = 0;

	sim_options_default(&o);
	face_path(&o);
	o.seed = seed;
	o.width = 160;
	o.height = 120;
	o.frames = 45;
	o.start_utime = 1000000;
	o.drop_rate = 0.05;
	a = sim_create(&o, err, sizeof(err));
	CHECK(sim_options_set(&o, "sensor_skeleton", "no", why,
			      sizeof(why)) == 0 && !o.sensor_skeleton,
	      "sensor_skeleton = no parsed");
	b = sim_create(&o, err, sizeof(err));
	if (!CHECK(a && b, "rigs with and without the sensor skeleton")) {
		sim_destroy(a);
		sim_destroy(b);
		return;
	}
	while (sim_next(a, &fa, &ta) == 0 && sim_next(b, &fb, &tb) == 0) {
		frames++;
		same_truth += !memcmp(&ta, &tb, sizeof(ta));
		conv_ok += ta.convention == SKELETON_BODY &&
			   ta.confidence == 1.0f;
		for (int c = 0; c < fa.ncameras; c++) {
			const struct camera_frame *x = &fa.cam[c], *y = &fb.cam[c];
			int zeroed = 1;

			if (fa.present[c] != fb.present[c])
				continue;
			if (!fa.present[c])
				continue;
			present++;
			for (int j = 0; j < SKELETON_MAX_JOINTS; j++)
				if (y->skel.joint[j].state ||
				    y->skel.joint[j].pos[0] ||
				    y->skel.joint[j].pos[1] ||
				    y->skel.joint[j].pos[2])
					zeroed = 0;
			empty += y->skel.layout == 0 && zeroed;
			same_img += !memcmp(x->depth, y->depth, 160 * 120 * 2) &&
				    !memcmp(x->colour, y->colour,
					    160 * 120 * 3);
			kin_frames++;
			kin_same += sim_kinect_skeleton(b, c, &k) == 0 &&
				    !memcmp(&k, &x->skel, sizeof(k)) &&
				    x->skel.layout == 20 &&
				    x->skel.convention == SKELETON_SENSOR &&
				    x->skel.confidence == 1.0f;
		}
	}
	CHECK(frames == 45 && present > 150, "45 framesets each (%ld frames)",
	      present);
	CHECK(empty == present, "sensor_skeleton = no: every frame has layout "
	      "0 and zeroed joints (%ld/%ld)", empty, present);
	CHECK(same_img == present, "depth and colour identical with and "
	      "without the sensor skeleton (%ld/%ld)", same_img, present);
	CHECK(same_truth == frames && conv_ok == frames, "truth identical, "
	      "SKELETON_BODY, confidence 1 (%ld/%ld)", same_truth, frames);
	CHECK(kin_same == kin_frames, "sim_kinect_skeleton() of the no-skeleton "
	      "rig is what the other rig's frames carry (SKELETON_SENSOR, "
	      "confidence 1) (%ld/%ld)", kin_same, kin_frames);
	CHECK(sim_kinect_skeleton(b, 4, &k) == -EINVAL &&
	      sim_kinect_skeleton(b, -1, &k) == -EINVAL,
	      "sim_kinect_skeleton of a bad camera: -EINVAL");
	sim_destroy(a);
	sim_destroy(b);
}

static void test_source(void)
{
	struct sim_options o;
	struct source_options so = {0};
	char err[256];
	void *impl = NULL;
	static uint16_t depth[160 * 120];
	static uint8_t colour[160 * 120 * 3];
	struct frame_buf fb = {.depth_buf = depth, .depth_cap = 160 * 120,
			       .colour_buf = colour,
			       .colour_cap = sizeof(colour)};
	const struct source_ops *ops = &sim_source_ops;
	int n = 0, rc, last_cam = -1, order_ok = 1;
	struct skeleton t;
	struct pose p;

	sim_options_default(&o);
	face_path(&o);
	o.width = 160;
	o.height = 120;
	o.frames = 10;
	o.drop_rate = 0;
	o.start_utime = 5000000;
	so.sim = &o;
	so.want_images = 1;
	CHECK(!strcmp(ops->scheme, "sim"), "scheme is sim");
	CHECK(ops->open(&impl, "jump", &so, err, sizeof(err)) == -EINVAL &&
	      strstr(err, "jump"), "sim:jump rejected: %s", err);
	rc = ops->open(&impl, "box", &so, err, sizeof(err));
	if (!CHECK(rc == 0, "sim:box opens (%s)", rc ? err : "ok"))
		return;
	CHECK(ops->ncameras(impl) == 4 && ops->period_us(impl) == 33333 &&
	      ops->fd(impl) == -1 && ops->next_due(impl) == 0,
	      "4 cameras, 33333 us, no fd, not paced");
	while ((rc = ops->read(impl, &fb)) == 1) {
		if (fb.f.camera != (last_cam + 1) % 4 || fb.f.depth != depth ||
		    fb.f.colour != colour)
			order_ok = 0;
		last_cam = fb.f.camera;
		n++;
	}
	CHECK(rc == -ENODATA && n == 40, "one camera per read, 40 frames then "
	      "-ENODATA (%d, rc %d)", n, rc);
	CHECK(order_ok, "cameras in order, images copied into the caller's "
	      "buffers");
	CHECK(ops->truth(impl, 5000000 + 9 * 33333 + 2000, &t) == 0 &&
	      t.layout == 20, "truth of the nearest frameset");
	CHECK(ops->truth(impl, 5000000 - 100000000, &t) == -ENOENT,
	      "no truth far from any frameset");
	CHECK(ops->extrinsics(impl, 1, &p) == 0 &&
	      ops->extrinsics(impl, 7, &p) == -ENOENT, "extrinsics");
	ops->close(impl);

	/* realtime pacing: next_due is a CLOCK_MONOTONIC deadline */
	so.realtime = 1;
	so.want_images = 0;
	rc = ops->open(&impl, "", &so, err, sizeof(err));
	if (!CHECK(rc == 0, "sim opens paced"))
		return;
	n = 0;
	while (ops->read(impl, &fb) == 1)
		n++;
	CHECK(n == 4 && ops->next_due(impl) > 0 && ops->read(impl, &fb) == 0,
	      "paced: one frameset now, the next when due (%d)", n);
	CHECK(fb.f.depth == NULL, "want_images = 0: no images");
	ops->close(impl);
}

/* The mocap-sim tool: byte-identical logs for one seed; clear errors.
 * The commands see the tool as $SIMBIN and a scratch directory as $D. */
static void test_tool(void)
{
	const char *b = getenv("BUILD");
	char bin[256], dir[] = "/tmp/test_sim_XXXXXX", path[300];
	FILE *f;

	snprintf(bin, sizeof(bin), "%s/bin/mocap-sim", b ? b : "build");
	if (!mkdtemp(dir)) {
		CHECK(0, "mkdtemp");
		return;
	}
	setenv("SIMBIN", bin, 1);
	setenv("D", dir, 1);
	CHECK(system("$SIMBIN --frames 40 --seed 7 -o $D/a.lcmlog 2>/dev/null "
		     "&& $SIMBIN --frames 40 --seed 7 -o $D/b.lcmlog "
		     "2>/dev/null && cmp -s $D/a.lcmlog $D/b.lcmlog") == 0,
	      "mocap-sim: one seed, byte-identical LCM logs");
	CHECK(system("$SIMBIN --frames 40 --seed 8 -o $D/c.lcmlog 2>/dev/null "
		     "&& test -s $D/c.lcmlog && "
		     "! cmp -s $D/a.lcmlog $D/c.lcmlog") == 0,
	      "mocap-sim: another seed, another log");
	snprintf(path, sizeof(path), "%s/bad.ini", dir);
	f = fopen(path, "w");
	if (f) {
		fputs("[sim]\ncameras = 4\ndrop_rate = lots\n", f);
		fclose(f);
	}
	CHECK(system("$SIMBIN --config $D/bad.ini -o $D/d.lcmlog 2>$D/err; "
		     "test $? -eq 2 && grep -q 'bad.ini:3: .sim. drop_rate = "
		     ".lots.: expected a number' $D/err") == 0,
	      "mocap-sim: a bad config value names file, line, key, value, "
	      "expectation");
	snprintf(path, sizeof(path), "%s/depth_only.ini", dir);
	f = fopen(path, "w");
	if (f) {
		fputs("[sim]\nsensor_skeleton = no\nbystander = yes\n", f);
		fclose(f);
	}
	CHECK(system("$SIMBIN --config $D/depth_only.ini --frames 20 "
		     "-o $D/e.lcmlog 2>/dev/null && test -s $D/e.lcmlog") == 0,
	      "mocap-sim: frames without a skeleton are recorded (all "
	      "NOT_TRACKED on the wire)");
	snprintf(path, sizeof(path), "rm -rf %s", dir);
	if (system(path) != 0)
		printf("# could not remove %s\n", dir);
}

int main(void)
{
	uint64_t seed = test_seed();

	test_options();
	test_create_errors();
	test_determinism(seed);
	test_stream(seed);
	test_rig_heights_tilts();
	test_no_sensor_skeleton(seed);
	test_source();
	test_tool();
	return test_done();
}
