/*
 * status.c - see status.h.
 */
#include "status.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../drivers/clock.h"
#include "log.h"

_Static_assert(GATE_NREASONS == 6, "camera_status_t.refused[] has one "
	       "entry per gate reason");

struct status {
	struct status_deps d;
	int ncameras;
	int64_t period_us;
	unsigned caps;		/* the source's SOURCE_CAP_* */
	int64_t start_mono;
	int64_t next;		/* next 1 Hz tick */
	/* fusion latency (frameset complete -> published), µs */
	int64_t lat[STATUS_LAT_RING];
	int nlat, lat_head;
	int64_t last_frames[MOCAP_MAX_CAMERAS];	/* for fps */
	int64_t last_mono;			/* of the last status */
	int cam_state[MOCAP_MAX_CAMERAS];	/* as last published */
	int calib_state[MOCAP_MAX_CAMERAS];	/* as last logged, -1 never */
	unsigned side_on_said;	/* cameras whose side-on wait was logged */
	/* status strings live here: status_t points into them */
	char cam_error[MOCAP_MAX_CAMERAS][128];
	char message[192];
	char take_file[RECORDER_PATH_MAX];
	char node[32];
	mocap_status_t msg;
	mocap_calibration_t calib;
	struct recorder_status rst;
	struct source_camera_status cst;
	struct source_sender_status sst;
	struct tracking_camera tcs;
	struct gate_camera_stats gst;
	int64_t gate_seen[MOCAP_MAX_CAMERAS];	/* refusals at the last status */
	unsigned gate_now;	/* cameras with refusals since the last status */
	int64_t sender_logged[SOURCE_MAX_SENDERS];	/* drops already logged */
	long arena_logged;	/* face arena overflows already logged */
};

struct status *status_create(const struct status_deps *d)
{
	struct status *s = calloc(1, sizeof(*s));

	if (!s)
		return NULL;
	s->d = *d;
	s->ncameras = source_ncameras(d->src);
	s->period_us = source_period_us(d->src);
	s->caps = source_caps(d->src);
	for (int i = 0; i < MOCAP_MAX_CAMERAS; i++)
		s->calib_state[i] = -1;
	for (int i = 0; i < 8; i++)
		s->msg.cameras[i].last_error =
			s->cam_error[i < MOCAP_MAX_CAMERAS ? i : 0];
	s->msg.take_file = s->take_file;
	s->msg.message = s->message;
	s->msg.node = s->node;
	return s;
}

void status_destroy(struct status *s)
{
	free(s);
}

void status_start(struct status *s, int64_t start_mono)
{
	s->start_mono = start_mono;
	s->next = start_mono;
}

void status_latency(struct status *s, int64_t us)
{
	s->lat[s->lat_head] = us;
	s->lat_head = (s->lat_head + 1) % STATUS_LAT_RING;
	if (s->nlat < STATUS_LAT_RING)
		s->nlat++;
}

/* p50 and p99 of the kept latencies, ms (insertion sort: n <= 64). */
static void latency_percentiles(const struct status *s, float *p50,
				float *p99)
{
	int64_t v[STATUS_LAT_RING];
	int n = s->nlat;

	*p50 = *p99 = 0.0f;
	if (!n)
		return;
	memcpy(v, s->lat, sizeof(v[0]) * (size_t)n);
	for (int i = 1; i < n; i++) {
		int64_t x = v[i];
		int j = i - 1;
		while (j >= 0 && v[j] > x) {
			v[j + 1] = v[j];
			j--;
		}
		v[j + 1] = x;
	}
	*p50 = (float)v[n / 2] / 1000.0f;
	*p99 = (float)v[(n * 99) / 100 < n ? (n * 99) / 100 : n - 1] / 1000.0f;
}

/* A camera's calibration state is logged when it changes. */
static void log_calibration_state(struct status *s, int c,
				  const struct fusion_calib_report *cr)
{
	static const char *const name[] = { "uncalibrated", "converging",
					    "calibrated", "drifted" };

	if (cr->state == s->calib_state[c] || cr->state < 0 || cr->state > 3)
		return;
	if (cr->state == FUSION_CALIB_CALIBRATED && !cr->joints_used)
		log_info("camera %d calibrated: %s", c,
			 c == s->d.conf->fusion.reference_camera
				 ? "the reference camera" : "pose given");
	else if (cr->state == FUSION_CALIB_CALIBRATED)
		log_info("camera %d calibrated: %.1f cm RMS over %d joints, "
			 "%d agreeing framesets; its joints are used", c,
			 (double)cr->residual_m * 100.0, cr->joints_used,
			 cr->frames);
	else if (cr->state == FUSION_CALIB_DRIFTED)
		log_warnx("camera %d drifted: its skeletons no longer agree "
			  "with its pose (moved?); solving again, its joints "
			  "not used meanwhile", c);
	else if (s->calib_state[c] >= 0)
		log_info("camera %d %s (was %s): its joints are not used", c,
			 name[cr->state], name[s->calib_state[c]]);
	s->calib_state[c] = cr->state;
}

/* Framesets a camera waits side-on before status and the log say so. */
static int side_on_say_frames(const struct status *s)
{
	return s->period_us > 0 ? (int)(3000000 / s->period_us) : 90;
}

/* A camera kept uncalibrated because its tracker sees the actor only
 * side-on while they stand still is said once until it is calibrated
 * (fusion.h, side_on_wait): otherwise an installer sees "calibrated 2 of
 * 4" and no reason, and the cure (the actor walks or turns) is nowhere. */
static void log_side_on_wait(struct status *s, int c,
			     const struct fusion_calib_report *cr)
{
	const unsigned bit = 1u << c;

	if (cr->side_on_wait == 0 || cr->state == FUSION_CALIB_CALIBRATED) {
		s->side_on_said &= ~bit;
	} else if (cr->side_on_wait >= side_on_say_frames(s) &&
		   !(s->side_on_said & bit)) {
		log_info("camera %d not calibrating: it sees the actor only "
			 "side-on while they stand still, where its tracker's "
			 "fit is pulled toward it; it calibrates once they "
			 "walk or turn", c);
		s->side_on_said |= bit;
	}
}

static void publish_calibration(struct status *s, int64_t now_real)
{
	mocap_calibration_t *m = &s->calib;
	const struct fusion_config *fc = &s->d.conf->fusion;
	int truth = 0;

	/* The source's extrinsics (truth when simulated) ... */
	memset(m, 0, sizeof(*m));
	m->utime = now_real;
	m->source = MOCAP_CALIBRATION_T_SOURCE_TRUTH;
	m->ncameras = (int8_t)s->ncameras;
	for (int c = 0; c < s->ncameras; c++) {
		struct pose p;

		m->cameras[c].camera = (int8_t)c;
		if (source_extrinsics(s->d.src, c, &p) < 0)
			continue;
		m->cameras[c].valid = 1;
		memcpy(m->cameras[c].rotation, p.r, sizeof(p.r));
		memcpy(m->cameras[c].translation, p.t, sizeof(p.t));
		truth++;
	}
	if (truth && (s->caps & SOURCE_CAP_TRUTH_EXTRINSICS))
		lcm_out_calibration(s->d.out, m);
	/* ... and what fusion works with. */
	m->source = fc->calibration == FUSION_CALIB_FIXED
			    ? MOCAP_CALIBRATION_T_SOURCE_FILE
			    : MOCAP_CALIBRATION_T_SOURCE_SKELETON;
	m->reference = (int8_t)fc->reference_camera;
	for (int c = 0; c < s->ncameras; c++) {
		struct pose p;
		float res = 0.0f;
		int used = 0;

		struct fusion_calib_report cr;

		m->cameras[c].valid = 0;
		if (fusion_calibration_report(s->d.fusion, c, &cr) == 0) {
			m->cameras[c].state = (int8_t)cr.state;
			m->cameras[c].frames = cr.frames;
			log_calibration_state(s, c, &cr);
			log_side_on_wait(s, c, &cr);
		}
		if (fusion_get_extrinsics(s->d.fusion, c, &p, &res, &used) < 0)
			continue;
		m->cameras[c].valid = 1;
		memcpy(m->cameras[c].rotation, p.r, sizeof(p.r));
		memcpy(m->cameras[c].translation, p.t, sizeof(p.t));
		m->cameras[c].residual_m = res;
		m->cameras[c].joints_used = used;
	}
	lcm_out_calibration(s->d.out, m);
}

/*
 * 0 absent (never seen), 1 streaming, 2 lost: nothing for 2.5 frame
 * periods, so a camera that stops is marked lost within 3 frames.
 */
static int camera_state(const struct status *s, const struct status_input *in,
			const struct sync_camera_stats *st, int64_t now_mono)
{
	if (!st->last_mono)
		return 0;
	if (!in->ended && now_mono - st->last_mono > 5 * s->period_us / 2)
		return 2;
	return 1;
}

void status_log_sender_drops(struct status *s)
{
	for (int i = 0; i < SOURCE_MAX_SENDERS &&
			source_get_sender_status(s->d.src, i, &s->sst) == 0;
	     i++) {
		if (s->sst.dropped <= s->sender_logged[i])
			continue;
		log_warnx("sender %s: %lld of %lld frames dropped (%s)",
			  s->sst.name, (long long)s->sst.dropped,
			  (long long)s->sst.received, s->sst.why);
		s->sender_logged[i] = s->sst.dropped;
	}
}

/* "streaming 4 of 4 cameras; calibrated 2 of 4; tracker on 4, tracking a
 * person on 3; nobody tracked: nothing published" */
static void status_message(struct status *s, const struct status_input *in,
			   int streaming, int tracked, int tracking)
{
	struct fusion_calib_report cr;
	int calibrated = 0, n = 0, len;
	unsigned waiting = 0;

	for (int c = 0; c < s->ncameras; c++)
		if (fusion_calibration_report(s->d.fusion, c, &cr) == 0) {
			n++;
			calibrated += cr.state == FUSION_CALIB_CALIBRATED;
			if (cr.side_on_wait >= side_on_say_frames(s) &&
			    cr.state != FUSION_CALIB_CALIBRATED)
				waiting |= 1u << c;
		}
	len = snprintf(s->message, sizeof(s->message), "streaming %d of %d "
		       "cameras", streaming, s->ncameras);
	if (n && calibrated < n && s->d.conf->role != ROLE_CAPTURE)
		len += snprintf(s->message + len, sizeof(s->message) - len,
				"; calibrated %d of %d", calibrated, n);
	for (int c = 0; c < s->ncameras && len < (int)sizeof(s->message) &&
			s->d.conf->role != ROLE_CAPTURE; c++)
		if (waiting & (1u << c))
			len += snprintf(s->message + len,
					sizeof(s->message) - len, "%s %d",
					(waiting & ((1u << c) - 1))
						? ","
						: " (side-on, the actor still:"
						  " camera",
					c);
	if (waiting && len < (int)sizeof(s->message) &&
	    s->d.conf->role != ROLE_CAPTURE)
		len += snprintf(s->message + len, sizeof(s->message) - len,
				")");
	if (tracked && len < (int)sizeof(s->message))
		len += snprintf(s->message + len, sizeof(s->message) - len,
				"; tracker on %d, tracking a person on %d",
				tracked, tracking);
	if (in->unfused_now && len < (int)sizeof(s->message))
		len += snprintf(s->message + len, sizeof(s->message) - len,
				"; nobody tracked: nothing published");
	/* "streaming 4 of 4" alone hid a camera whose every skeleton was
	 * refused (issue 13) */
	for (int c = 0; c < s->ncameras && len < (int)sizeof(s->message); c++)
		if (s->gate_now & (1u << c))
			len += snprintf(s->message + len,
					sizeof(s->message) - len, "%s %d",
					(s->gate_now & ((1u << c) - 1))
						? ","
						: "; implausible input refused "
						  "from camera",
					c);
	s->gate_now = 0;
}

static void publish_status(struct status *s, const struct status_input *in,
			   int64_t now_mono)
{
	mocap_status_t *m = &s->msg;
	int streaming = 0, tracked = 0, tracking = 0;

	m->utime = real_us();
	m->uptime_us = now_mono - s->start_mono;
	/* the node's name and role: from the running configuration (a
	 * reload may rename the node) */
	snprintf(s->node, sizeof(s->node), "%s", s->d.conf->node);
	m->role = (int8_t)s->d.conf->role;
	m->framesets = in->framesets;
	m->published = in->published;
	m->dropped = in->fusion_errors;
	m->unfused = in->unfused;
	m->malformed = source_malformed(s->d.src);
	latency_percentiles(s, &m->fusion_p50_ms, &m->fusion_p99_ms);
	m->ncameras = (int8_t)s->ncameras;
	for (int c = 0; c < s->ncameras; c++) {
		struct sync_camera_stats st;
		mocap_camera_status_t *cs = &m->cameras[c];

		sync_camera_stats(s->d.sync, c, &st);
		source_get_camera_status(s->d.src, c, &s->cst);
		cs->camera = (int8_t)c;
		cs->clock_offset_us = s->cst.have_offset ? s->cst.clock_offset_us
							 : 0;
		/* A camera's problem is logged when it appears and when it
		 * clears, not every second (its text may count retries). */
		if (s->cst.error[0] && !s->cam_error[c][0])
			log_warnx("camera %d: %s", c, s->cst.error);
		else if (!s->cst.error[0] && s->cam_error[c][0])
			log_info("camera %d: ok again (was: %s)", c,
				 s->cam_error[c]);
		snprintf(s->cam_error[c], sizeof(s->cam_error[c]), "%s",
			 s->cst.error);
		cs->fps = s->last_mono && now_mono > s->last_mono
				  ? (float)((double)(st.frames - s->last_frames[c]) *
					    1e6 / (double)(now_mono - s->last_mono))
				  : 0.0f;
		s->last_frames[c] = st.frames;
		cs->frames = st.frames;
		cs->dropped = st.late + st.overflow + st.missing +
			      s->cst.dropped;
		cs->state = (int8_t)camera_state(s, in, &st, now_mono);
		memset(cs->refused, 0, sizeof(cs->refused));
		if (s->d.gate &&
		    gate_camera_stats(s->d.gate, c, &s->gst) == 0) {
			int64_t n = 0;

			for (int r = 0; r < GATE_NREASONS; r++)
				n += cs->refused[r] = s->gst.refused[r];
			if (n > s->gate_seen[c])
				s->gate_now |= 1u << c;
			s->gate_seen[c] = n;
		}
		streaming += cs->state == 1;
		cs->tracker_state = -1;
		cs->tracker_confidence = 0.0f;
		cs->tracker_ms = cs->tracker_max_ms = 0.0f;
		cs->tracker_acquisitions = cs->tracker_losses = 0;
		cs->tracker_no_depth = 0;
		if (tracking_get_camera(s->d.tracking, c, &s->tcs, 1) == 0) {
			cs->tracker_state = (int8_t)s->tcs.state;
			cs->tracker_confidence = s->tcs.confidence;
			cs->tracker_ms = s->tcs.cost_ms;
			cs->tracker_max_ms = s->tcs.cost_max_ms;
			cs->tracker_acquisitions = s->tcs.acquisitions;
			cs->tracker_losses = s->tcs.losses;
			cs->tracker_no_depth = s->tcs.no_depth;
			tracked += s->tcs.state >= 0;
			tracking += s->tcs.state == TRACKER_TRACKING;
		}
	}
	m->take_state = 0;
	m->disk_free_bytes = -1;
	m->malformed += takes_malformed(s->d.takes);
	m->commands_refused = takes_refused(s->d.takes);
	if (takes_status(s->d.takes, &s->rst) == 0) {
		m->take_state = (int8_t)s->rst.state;
		m->take_number = s->rst.take;
		snprintf(s->take_file, sizeof(s->take_file), "%s", s->rst.file);
		m->take_bytes = s->rst.bytes;
		m->take_dropped = s->rst.drops;
		m->disk_free_bytes = s->rst.disk_free;
	}
	status_log_sender_drops(s);
	s->last_mono = now_mono;
	status_message(s, in, streaming, tracked, tracking);
	lcm_out_status(s->d.out, m);
	notify_status(s->d.notify, s->message);
}

void status_watch(struct status *s, const struct status_input *in,
		  int64_t now_mono)
{
	int changed = 0;

	for (int c = 0; c < s->ncameras; c++) {
		struct sync_camera_stats st;
		int state;

		sync_camera_stats(s->d.sync, c, &st);
		state = camera_state(s, in, &st, now_mono);
		if (state == s->cam_state[c])
			continue;
		if (state == 2)
			log_warnx("camera %d lost: nothing for %lld ms", c,
				  (long long)(now_mono - st.last_mono) / 1000);
		else if (s->cam_state[c] == 2)
			log_info("camera %d back", c);
		s->cam_state[c] = state;
		changed = 1;
	}
	if (changed)
		publish_status(s, in, now_mono);
}

/* The face test's OpenCV allocations belong in its arena: say when some
 * did not fit and went to the heap (fusion.h, fusion_face_arena()). */
static void check_arena(struct status *s)
{
	struct fusion_arena_stats a;

	if (fusion_face_arena(s->d.fusion, &a) < 0 ||
	    a.overflows <= s->arena_logged)
		return;
	log_warnx("face test: %ld allocations did not fit its %zu KiB arena "
		  "and went to the heap; raise [fusion] face_arena_kb",
		  a.overflows - s->arena_logged, a.bytes >> 10);
	s->arena_logged = a.overflows;
}

void status_tick(struct status *s, const struct status_input *in,
		 int64_t now_mono)
{
	if (now_mono < s->next)
		return;
	publish_status(s, in, now_mono);
	publish_calibration(s, real_us());
	check_arena(s);
	log_debug("status: %lld framesets, %lld published, %lld fusion "
		  "errors, %s, fusion p50 %.2f ms p99 %.2f ms",
		  (long long)in->framesets, (long long)in->published,
		  (long long)in->fusion_errors, s->message,
		  (double)s->msg.fusion_p50_ms, (double)s->msg.fusion_p99_ms);
	s->next += STATUS_PERIOD_US;
	if (s->next < now_mono)
		s->next = now_mono + STATUS_PERIOD_US;
}

int64_t status_next_due(const struct status *s)
{
	return s->next;
}
