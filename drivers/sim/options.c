/*
 * options.c - the simulator's options: defaults, the [sim] configuration
 * keys, and the check of the whole set. See docs/simulator.md for the table.
 */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "../../util/num.h"
#include "sim_internal.h"

/* In enum sim_scenario's order. */
static const char *const scenario_names[] = {
	"walk", "turn", "box", "idle", "crouch",
	"leave", "spin", "figure8", "dance", "reach",
};
#define SCENARIO_LIST "walk, turn, box, idle, crouch, leave, spin, " \
	"figure8, dance, reach"


int sim_scenario_parse(const char *name)
{
	for (size_t i = 0; i < sizeof(scenario_names) / sizeof(*scenario_names);
	     i++)
		if (!strcmp(name, scenario_names[i]))
			return (int)i;
	return -1;
}

/*
 * Body presets: height, girth and limb proportions that go together
 * (average is the nominal actor). The tracker must cope with all of them.
 */
static const struct {
	const char *name;
	double height, girth, leg, arm;
} body_presets[] = {
	{"average", 1.75, 1.0, 1.0, 1.0},
	{"petite", 1.55, 0.85, 0.97, 0.98},
	{"slim", 1.85, 0.78, 1.04, 1.03},
	{"broad", 1.95, 1.3, 0.96, 1.0},
};

int sim_body_preset(const char *name, double *height, double *girth,
		    double *leg_ratio, double *arm_ratio)
{
	for (size_t i = 0; i < sizeof(body_presets) / sizeof(*body_presets);
	     i++) {
		if (strcmp(name, body_presets[i].name))
			continue;
		*height = body_presets[i].height;
		*girth = body_presets[i].girth;
		*leg_ratio = body_presets[i].leg;
		*arm_ratio = body_presets[i].arm;
		return 0;
	}
	return -1;
}

void sim_options_default(struct sim_options *o)
{
	static const int64_t offsets[MOCAP_MAX_CAMERAS] = {
		0, 1500, -2500, 4000, -1000, 2000, -3000, 500,
	};
	/* Fixed sampling phases (issue 17): a real rig's Kinects are up to
	 * half a frame apart. These span 7 ms, the figures of the tests were
	 * measured with them; the daemon's sync takes any phases
	 * (sample_offsets_us up to +-16.7 ms: tests/daemon/test_sync.c and
	 * test_e2e.sh run cameras a quarter period apart). */
	static const int64_t phases[MOCAP_MAX_CAMERAS] = {
		0, 4000, 6000, 2000, 3000, 1000, 7000, 5000,
	};

	memset(o, 0, sizeof(*o));
	strcpy(o->scenario, "walk");
	o->seed = 1;
	o->ncameras = 4;
	o->width = 640;
	o->height = 480;
	o->layout = 20;
	o->fps = 30.0;
	o->frames = 0;
	o->speed = 1.0;
	o->actor_height_m = 1.75;
	o->arm_ratio = 1.0;
	o->leg_ratio = 1.0;
	o->rig_radius_m = 2.5;
	o->camera_height_m = 1.0;
	for (int i = 0; i < MOCAP_MAX_CAMERAS; i++) {
		o->camera_azimuth_deg[i] = NAN;
		o->camera_heights_m[i] = NAN;
		o->camera_tilt_deg[i] = NAN;
		o->clock_offset_us[i] = offsets[i];
		o->sample_offset_us[i] = phases[i];
	}
	o->sample_jitter_us = 1000;
	o->handheld_camera = -1;
	o->jitter_m = 0.008;
	o->drop_rate = 0.005;
	o->failure_rate = 0.1;
	o->view_noise = 1.0;
	o->depth_noise = 1.0;
	o->ir_holes = 1;
	o->render_depth = 1;
	o->render_colour = 1;
	o->start_utime = 0;
	o->face_image[0] = '\0';
	o->walk_radius_m = 0.7;
	o->facing_deg = NAN;
	o->sensor_skeleton = 1;
	o->girth = 1.0;
}

/* Numbers and booleans: util/num.h, the one parser. */
static int get_int(const char *v, long long lo, long long hi, long long *out,
		   char *why, size_t whylen)
{
	int64_t x;

	if (num_int(v, lo, hi, &x) < 0) {
		snprintf(why, whylen, "an integer between %lld and %lld", lo,
			 hi);
		return -EINVAL;
	}
	*out = x;
	return 0;
}

static int get_double(const char *v, double lo, double hi, double *out,
		      char *why, size_t whylen)
{
	if (num_double(v, lo, hi, out) < 0) {
		snprintf(why, whylen, "a number between %g and %g", lo, hi);
		return -EINVAL;
	}
	return 0;
}

static int get_bool(const char *v, int *out, char *why, size_t whylen)
{
	if (num_bool(v, out) < 0) {
		snprintf(why, whylen, "a boolean (yes/no, true/false, 1/0)");
		return -EINVAL;
	}
	return 0;
}

/* A comma-separated list of up to MOCAP_MAX_CAMERAS numbers. */
static int get_list(const char *v, double lo, double hi, double *out,
		    int *n, char *why, size_t whylen)
{
	if (num_list(v, lo, hi, out, MOCAP_MAX_CAMERAS, n) < 0) {
		snprintf(why, whylen,
			 "a comma-separated list of 1 to %d numbers between "
			 "%g and %g", MOCAP_MAX_CAMERAS, lo, hi);
		return -EINVAL;
	}
	return 0;
}

int sim_options_set(struct sim_options *o, const char *key,
		    const char *value, char *why, size_t whylen)
{
	char dummy[8];
	long long i;
	double d, list[MOCAP_MAX_CAMERAS];
	int n, rc, b;

	if (!why) {
		why = dummy;
		whylen = sizeof(dummy);
	}
	if (!key || !value) {
		snprintf(why, whylen, "a key and a value");
		return -EINVAL;
	}
	if (!strcmp(key, "scenario")) {
		if (sim_scenario_parse(value) < 0) {
			snprintf(why, whylen, "one of " SCENARIO_LIST);
			return -EINVAL;
		}
		snprintf(o->scenario, sizeof(o->scenario), "%s", value);
		return 0;
	}
#define INT(name, field, lo, hi) \
	if (!strcmp(key, name)) { \
		rc = get_int(value, lo, hi, &i, why, whylen); \
		if (!rc) \
			o->field = i; \
		return rc; \
	}
#define DBL(name, field, lo, hi) \
	if (!strcmp(key, name)) { \
		rc = get_double(value, lo, hi, &d, why, whylen); \
		if (!rc) \
			o->field = d; \
		return rc; \
	}
#define BOOL(name, field) \
	if (!strcmp(key, name)) { \
		rc = get_bool(value, &b, why, whylen); \
		if (!rc) \
			o->field = b; \
		return rc; \
	}
	if (!strcmp(key, "seed")) {
		uint64_t u;

		if (num_uint64(value, &u) < 0) {
			snprintf(why, whylen,
				 "an unsigned 64-bit integer");
			return -EINVAL;
		}
		o->seed = u;
		return 0;
	}
	INT("cameras", ncameras, 1, MOCAP_MAX_CAMERAS)
	INT("ncameras", ncameras, 1, MOCAP_MAX_CAMERAS)
	INT("width", width, 32, MOCAP_MAX_WIDTH)
	INT("height", height, 24, MOCAP_MAX_HEIGHT)
	if (!strcmp(key, "layout")) {
		rc = get_int(value, 20, 25, &i, why, whylen);
		if (rc || (i != 20 && i != 25)) {
			snprintf(why, whylen,
				 "20 (Kinect v1) or 25 (Kinect v2)");
			return -EINVAL;
		}
		o->layout = (int)i;
		return 0;
	}
	DBL("fps", fps, 1.0, 120.0)
	INT("frames", frames, 0, INT64_MAX)
	DBL("speed", speed, 0.05, 5.0)
	DBL("actor_height", actor_height_m, 1.0, 2.3)
	DBL("actor_height_m", actor_height_m, 1.0, 2.3)
	DBL("girth", girth, 0.6, 1.6)
	DBL("arm_ratio", arm_ratio, 0.7, 1.3)
	DBL("leg_ratio", leg_ratio, 0.7, 1.3)
	DBL("rig_radius", rig_radius_m, 1.0, 3.3)
	DBL("rig_radius_m", rig_radius_m, 1.0, 3.3)
	DBL("camera_height", camera_height_m, 0.2, 2.8)
	DBL("camera_height_m", camera_height_m, 0.2, 2.8)
	DBL("walk_radius", walk_radius_m, 0.0, 1.5)
	DBL("walk_radius_m", walk_radius_m, 0.0, 1.5)
	INT("handheld_camera", handheld_camera, -1, MOCAP_MAX_CAMERAS - 1)
	DBL("jitter_m", jitter_m, 0.0, 0.1)
	DBL("jitter", jitter_m, 0.0, 0.1)
	DBL("drop_rate", drop_rate, 0.0, 0.9)
	DBL("failure_rate", failure_rate, 0.0, 10.0)
	DBL("view_noise", view_noise, 0.0, 10.0)
	DBL("depth_noise", depth_noise, 0.0, 10.0)
	BOOL("ir_holes", ir_holes)
	BOOL("render_depth", render_depth)
	BOOL("render_colour", render_colour)
	BOOL("render_color", render_colour)
	BOOL("sensor_skeleton", sensor_skeleton)
	BOOL("bystander", bystander)
	BOOL("surface_detail", surface_detail)
	INT("start_utime", start_utime, 0, INT64_MAX / 2)
	DBL("sample_jitter_us", sample_jitter_us, 0.0, 5000.0)
	DBL("noise_corr_s", noise_corr_s, 0.0, 5.0)
	DBL("noise_limb_corr", noise_limb_corr, 0.0, 1.0)
	DBL("view_bias_m", view_bias_m, 0.0, 0.2)
	DBL("swap_rate", swap_rate, 0.0, 5.0)
#undef INT
#undef DBL
#undef BOOL
	/* A preset sets the shape keys now; keys that come later override
	 * it, as any INI key overrides an earlier one. */
	if (!strcmp(key, "body")) {
		if (sim_body_preset(value, &o->actor_height_m, &o->girth,
				    &o->leg_ratio, &o->arm_ratio) < 0) {
			snprintf(why, whylen,
				 "one of average, petite, slim, broad");
			return -EINVAL;
		}
		return 0;
	}
	if (!strcmp(key, "facing") || !strcmp(key, "facing_deg")) {
		if (!strcmp(value, "auto")) {
			o->facing_deg = NAN;
			return 0;
		}
		rc = get_double(value, -360.0, 360.0, &d, why, whylen);
		if (rc)
			snprintf(why, whylen,
				 "'auto' or an azimuth between -360 and 360 "
				 "degrees");
		else
			o->facing_deg = d;
		return rc;
	}
	if (!strcmp(key, "camera_azimuths")) {
		if (!strcmp(value, "auto")) {
			for (int c = 0; c < MOCAP_MAX_CAMERAS; c++)
				o->camera_azimuth_deg[c] = NAN;
			return 0;
		}
		rc = get_list(value, -360.0, 360.0, list, &n, why, whylen);
		if (rc)
			return rc;
		for (int c = 0; c < MOCAP_MAX_CAMERAS; c++)
			o->camera_azimuth_deg[c] = c < n ? list[c] : NAN;
		return 0;
	}
	if (!strcmp(key, "camera_heights") || !strcmp(key, "camera_tilts")) {
		int h = key[7] == 'h';
		double *dst = h ? o->camera_heights_m : o->camera_tilt_deg;

		if (!strcmp(value, "auto")) {
			for (int c = 0; c < MOCAP_MAX_CAMERAS; c++)
				dst[c] = NAN;
			return 0;
		}
		rc = h ? get_list(value, 0.2, 2.8, list, &n, why, whylen) :
			 get_list(value, -25.0, 25.0, list, &n, why, whylen);
		if (rc)
			return rc;
		for (int c = 0; c < MOCAP_MAX_CAMERAS; c++)
			dst[c] = c < n ? list[c] : NAN;
		return 0;
	}
	/* A preset of the error shapes, as body is of the shape keys: keys
	 * that come later override it. */
	if (!strcmp(key, "noise_model")) {
		static const struct {
			const char *name;
			double corr_s, limb, bias, swap;
		} m[] = {
			{"white", 0, 0, 0, 0},
			{"correlated", 0.3, 0.6, 0, 0},
			{"biased", 0, 0, 0.04, 0.15},
			{"real", 0.2, 0.5, 0.03, 0.05},
		};
		for (size_t k = 0; k < sizeof(m) / sizeof(m[0]); k++) {
			if (strcmp(value, m[k].name))
				continue;
			o->noise_corr_s = m[k].corr_s;
			o->noise_limb_corr = m[k].limb;
			o->view_bias_m = m[k].bias;
			o->swap_rate = m[k].swap;
			return 0;
		}
		snprintf(why, whylen, "one of white, correlated, biased, real");
		return -EINVAL;
	}
	if (!strcmp(key, "sample_offsets_us")) {
		rc = get_list(value, -16700, 16700, list, &n, why, whylen);
		if (rc)
			return rc;
		for (int c = 0; c < MOCAP_MAX_CAMERAS; c++)
			o->sample_offset_us[c] = c < n ? (int64_t)list[c] : 0;
		return 0;
	}
	if (!strcmp(key, "clock_offsets_us")) {
		rc = get_list(value, -1e6, 1e6, list, &n, why, whylen);
		if (rc)
			return rc;
		for (int c = 0; c < MOCAP_MAX_CAMERAS; c++)
			o->clock_offset_us[c] = c < n ? (int64_t)list[c] : 0;
		return 0;
	}
	if (!strcmp(key, "resolution")) {
		int w, h;
		char tail;

		if (sscanf(value, "%dx%d%c", &w, &h, &tail) != 2 ||
		    w < 32 || w > MOCAP_MAX_WIDTH || h < 24 ||
		    h > MOCAP_MAX_HEIGHT) {
			snprintf(why, whylen,
				 "WIDTHxHEIGHT within 32x24 .. %dx%d, "
				 "e.g. 320x240", MOCAP_MAX_WIDTH,
				 MOCAP_MAX_HEIGHT);
			return -EINVAL;
		}
		o->width = w;
		o->height = h;
		return 0;
	}
	if (!strcmp(key, "face_image")) {
		if (strlen(value) >= sizeof(o->face_image)) {
			snprintf(why, whylen, "a path shorter than %zu bytes",
				 sizeof(o->face_image));
			return -EINVAL;
		}
		snprintf(o->face_image, sizeof(o->face_image), "%s", value);
		return 0;
	}
	snprintf(why, whylen, "a [sim] key (see docs/simulator.md)");
	return -ENOENT;
}

int sim_options_check(const struct sim_options *o, char *why, size_t whylen)
{
	char dummy[8];

	if (!why) {
		why = dummy;
		whylen = sizeof(dummy);
	}
	if (sim_scenario_parse(o->scenario) < 0) {
		snprintf(why, whylen, "scenario to be one of " SCENARIO_LIST
			 ", not '%.16s'", o->scenario);
		return -EINVAL;
	}
	if (o->ncameras < 1 || o->ncameras > MOCAP_MAX_CAMERAS) {
		snprintf(why, whylen, "cameras between 1 and %d, not %d",
			 MOCAP_MAX_CAMERAS, o->ncameras);
		return -EINVAL;
	}
	if (o->width < 32 || o->width > MOCAP_MAX_WIDTH || o->height < 24 ||
	    o->height > MOCAP_MAX_HEIGHT) {
		snprintf(why, whylen, "width x height within 32x24 .. %dx%d, "
			 "not %dx%d", MOCAP_MAX_WIDTH, MOCAP_MAX_HEIGHT,
			 o->width, o->height);
		return -EINVAL;
	}
	if (o->layout != 20 && o->layout != 25) {
		snprintf(why, whylen, "layout 20 or 25, not %d", o->layout);
		return -EINVAL;
	}
	if (!(o->fps >= 1.0 && o->fps <= 120.0)) {
		snprintf(why, whylen, "fps between 1 and 120, not %g", o->fps);
		return -EINVAL;
	}
	if (o->frames < 0) {
		snprintf(why, whylen, "frames >= 0, not %lld",
			 (long long)o->frames);
		return -EINVAL;
	}
	if (!(o->speed >= 0.05 && o->speed <= 5.0) ||
	    !(o->actor_height_m >= 1.0 && o->actor_height_m <= 2.3) ||
	    !(o->arm_ratio >= 0.7 && o->arm_ratio <= 1.3) ||
	    !(o->leg_ratio >= 0.7 && o->leg_ratio <= 1.3) ||
	    !(o->girth >= 0.6 && o->girth <= 1.6)) {
		snprintf(why, whylen, "speed 0.05..5, actor_height 1..2.3 m, "
			 "arm_ratio and leg_ratio 0.7..1.3, girth 0.6..1.6");
		return -EINVAL;
	}
	if (!(o->rig_radius_m >= 1.0 && o->rig_radius_m <= 3.3)) {
		snprintf(why, whylen, "rig_radius between 1 and 3.3 m (inside "
			 "the %.0f m room), not %g", 2 * SIM_ROOM_HALF,
			 o->rig_radius_m);
		return -EINVAL;
	}
	if (!(o->camera_height_m >= 0.2 && o->camera_height_m <= 2.8)) {
		snprintf(why, whylen, "camera_height between 0.2 and 2.8 m, "
			 "not %g", o->camera_height_m);
		return -EINVAL;
	}
	if (!(o->walk_radius_m >= 0.0 &&
	      (o->walk_radius_m <= o->rig_radius_m - 0.8 ||
	       (strcmp(o->scenario, "walk") &&
		strcmp(o->scenario, "leave"))))) {
		snprintf(why, whylen, "walk_radius between 0 and rig_radius - "
			 "0.8 m (%g), not %g", o->rig_radius_m - 0.8,
			 o->walk_radius_m);
		return -EINVAL;
	}
	{
		int nset = 0;

		for (int c = 0; c < MOCAP_MAX_CAMERAS; c++)
			if (!isnan(o->camera_azimuth_deg[c]))
				nset++;
		if (nset && nset < o->ncameras) {
			snprintf(why, whylen, "camera_azimuths with one value "
				 "per camera (cameras = %d), not %d values",
				 o->ncameras, nset);
			return -EINVAL;
		}
	}
	for (int k = 0; k < 2; k++) {
		const double *v = k ? o->camera_tilt_deg : o->camera_heights_m;
		double lo = k ? -25 : 0.2, hi = k ? 25 : 2.8;
		int nset = 0;

		for (int c = 0; c < MOCAP_MAX_CAMERAS; c++) {
			if (isnan(v[c]))
				continue;
			nset++;
			if (!(v[c] >= lo && v[c] <= hi)) {
				snprintf(why, whylen, "%s within %g..%g, not %g "
					 "for camera %d", k ? "camera_tilts" :
					 "camera_heights", lo, hi, v[c], c);
				return -EINVAL;
			}
		}
		if (nset && nset < o->ncameras) {
			snprintf(why, whylen, "%s with one value per camera "
				 "(cameras = %d), not %d values",
				 k ? "camera_tilts" : "camera_heights",
				 o->ncameras, nset);
			return -EINVAL;
		}
	}
	if (o->handheld_camera < -1 || o->handheld_camera >= o->ncameras) {
		snprintf(why, whylen, "handheld_camera -1 (none) or a camera "
			 "between 0 and %d, not %d", o->ncameras - 1,
			 o->handheld_camera);
		return -EINVAL;
	}
	for (int c = 0; c < o->ncameras; c++) {
		if (o->clock_offset_us[c] < -1000000 ||
		    o->clock_offset_us[c] > 1000000) {
			snprintf(why, whylen, "clock_offsets_us within +-1 s, "
				 "not %lld for camera %d",
				 (long long)o->clock_offset_us[c], c);
			return -EINVAL;
		}
	}
	for (int c = 0; c < o->ncameras; c++) {
		if (o->sample_offset_us[c] < -16700 ||
		    o->sample_offset_us[c] > 16700) {
			snprintf(why, whylen, "sample_offsets_us within "
				 "+-16700 (half a frame), not %lld for camera "
				 "%d", (long long)o->sample_offset_us[c], c);
			return -EINVAL;
		}
	}
	if (!(o->noise_corr_s >= 0 && o->noise_corr_s <= 5) ||
	    !(o->noise_limb_corr >= 0 && o->noise_limb_corr <= 1) ||
	    !(o->view_bias_m >= 0 && o->view_bias_m <= 0.2) ||
	    !(o->swap_rate >= 0 && o->swap_rate <= 5)) {
		snprintf(why, whylen, "noise_corr_s 0..5 s, noise_limb_corr "
			 "0..1, view_bias_m 0..0.2, swap_rate 0..5");
		return -EINVAL;
	}
	if (!(o->sample_jitter_us >= 0 && o->sample_jitter_us <= 5000)) {
		snprintf(why, whylen, "sample_jitter_us 0..5000, not %g",
			 o->sample_jitter_us);
		return -EINVAL;
	}
	if (!(o->jitter_m >= 0 && o->jitter_m <= 0.1) ||
	    !(o->drop_rate >= 0 && o->drop_rate <= 0.9) ||
	    !(o->failure_rate >= 0 && o->failure_rate <= 10) ||
	    !(o->view_noise >= 0 && o->view_noise <= 10) ||
	    !(o->depth_noise >= 0 && o->depth_noise <= 10)) {
		snprintf(why, whylen, "jitter_m 0..0.1, drop_rate 0..0.9, "
			 "failure_rate 0..10, view_noise 0..10, depth_noise 0..10");
		return -EINVAL;
	}
	if (o->start_utime < 0) {
		snprintf(why, whylen, "start_utime >= 0 (0 = wall clock)");
		return -EINVAL;
	}
	if (!isnan(o->facing_deg) &&
	    !(o->facing_deg >= -360 && o->facing_deg <= 360)) {
		snprintf(why, whylen, "facing 'auto' or -360..360 degrees");
		return -EINVAL;
	}
	return 0;
}
