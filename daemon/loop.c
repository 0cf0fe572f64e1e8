/*
 * loop.c - see loop.h.
 *
 * Order of work in one turn of the loop: read what the source has ready
 * into the sync's staging buffer, complete framesets, fuse and publish
 * each, then the fixed-rate housekeeping (status and calibration at 1 Hz,
 * the watchdog), then sleep in ppoll() until the nearest deadline.
 */
#include "loop.h"

#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/statvfs.h>
#include <time.h>
#include <unistd.h>

#include "../drivers/clock.h"
#include "../drivers/freenect.h"
#include "../drivers/source.h"
#include "../drivers/usb_hotplug.h"
#include "../fusion/fusion.h"
#include "lcm_out.h"
#include "log.h"
#include "notify.h"
#include "recorder.h"
#include "sync.h"
#include "trigger.h"

#define LAT_RING 64		/* latencies kept for the 1 Hz percentiles */
#define STATUS_PERIOD_US 1000000
#define READS_PER_TURN 64	/* bound the work between housekeeping */
#define REQUESTS 8		/* MOCAP_TRIGGER requests kept per turn */

struct loop {
	struct conf conf;
	struct source *src;
	struct fusion *fusion;
	struct lcm_out *out;
	struct sync *sync;
	struct notify *notify;
	struct recorder *rec;	/* NULL without record_dir */
	struct trigger *trig;	/* NULL without [trigger] */
	struct usb_hotplug *usb;	/* Kinect plug/unplug, kinect source */
	int take_active;	/* we started a take that has not stopped */
	int ncameras;
	int64_t period_us;
	int ended;		/* the source has no more frames */
	int ready_sent;
	int64_t start_mono, start_real;
	int64_t next_status;
	struct frameset fs;
	struct unified_skeleton unified;
	struct skeleton truth;
	struct loop_stats stats;
	/* fusion latency (frameset complete -> published), µs */
	int64_t lat[LAT_RING];
	int nlat, lat_head;
	int64_t last_frames[MOCAP_MAX_CAMERAS];	/* for fps */
	int64_t last_status_mono;
	int cam_state[MOCAP_MAX_CAMERAS];	/* as last published */
	/* status strings live here: status_t points into them */
	char cam_error[MOCAP_MAX_CAMERAS][128];
	char message[128];
	char take_file[RECORDER_PATH_MAX];
	mocap_status_t status;
	mocap_calibration_t calib;
	/* trigger requests heard on MOCAP_TRIGGER, handled in the loop */
	struct { int action, source; int64_t utime; } req[REQUESTS];
	int nreq;
	int64_t malformed_requests;
	struct recorder_status rst;
	struct source_camera_status cst;
	struct source_sender_status sst;
	int64_t sender_logged[SOURCE_MAX_SENDERS];	/* drops already logged */
};

/* Give fusion the extrinsics the source knows (the simulator's truth, a
 * recording's calibration). Without them fusion calibrates itself. */
static int seed_extrinsics(struct loop *l)
{
	int known = 0;

	for (int c = 0; c < l->ncameras; c++) {
		struct pose p;

		if (source_extrinsics(l->src, c, &p) == 0 &&
		    fusion_set_extrinsics(l->fusion, c, &p) == 0)
			known++;
	}
	return known;
}

/*
 * A message on MOCAP_TRIGGER: a request (from mocapctl or any client) is
 * queued for the loop; our own events echo back and are ignored. Untrusted:
 * trigger_t is fixed-size, so the generated decoder allocates nothing, and
 * every field is checked before use.
 */
static void on_trigger_request(const lcm_recv_buf_t *rbuf,
			       const char *channel, void *user)
{
	struct loop *l = user;
	mocap_trigger_t t;

	if (mocap_trigger_t_decode(rbuf->data, 0, (int)rbuf->data_size, &t) !=
	    (int)rbuf->data_size) {
		l->malformed_requests++;
		return;
	}
	if (t.kind != MOCAP_TRIGGER_T_KIND_REQUEST)
		return;
	if (t.action < MOCAP_TRIGGER_T_ACTION_START ||
	    t.action > MOCAP_TRIGGER_T_ACTION_TOGGLE ||
	    t.source < MOCAP_TRIGGER_T_SOURCE_GPIO ||
	    t.source > MOCAP_TRIGGER_T_SOURCE_SIGNAL) {
		l->malformed_requests++;
		return;
	}
	if (l->nreq >= REQUESTS) {
		l->malformed_requests++;	/* a flood: dropped, counted */
		return;
	}
	l->req[l->nreq].action = t.action;
	l->req[l->nreq].source = t.source;
	l->req[l->nreq].utime = t.utime;
	l->nreq++;
}

/* Publish a trigger event (into the take too, while one is recording). */
static void trigger_event(struct loop *l, int action, int source,
			  int64_t utime, int take)
{
	mocap_trigger_t t;

	memset(&t, 0, sizeof(t));
	t.utime = utime ? utime : real_us();
	t.kind = MOCAP_TRIGGER_T_KIND_EVENT;
	t.source = (int8_t)source;
	t.action = (int8_t)action;
	t.take = take;
	t.frame = l->stats.framesets ? l->fs.frame : 0;
	lcm_out_trigger(l->out, &t);
}

/*
 * Do what a trigger asks: start or stop a take. Every start and stop is a
 * trigger event on MOCAP_TRIGGER and inside the take: the start event is
 * the take's first message, the stop event its last.
 */
static void take_action(struct loop *l, int action, int source, int64_t utime)
{
	int a, take = 0;

	if (!l->rec) {
		if (source != MOCAP_TRIGGER_T_SOURCE_SIGNAL)
			log_warnx("trigger: no record_dir configured, %s "
				  "ignored", action == TRIGGER_ACTION_STOP
						     ? "stop" : "start");
		return;
	}
	a = trigger_resolve(action, recorder_recording(l->rec));
	if (a == TRIGGER_ACTION_START) {
		if (recorder_start(l->rec, utime ? utime : real_us(), &take) < 0) {
			log_warnx("take: cannot start (writer busy)");
			return;
		}
		l->take_active = 1;
		lcm_out_set_tap(l->out, recorder_tap, l->rec);
		trigger_event(l, a, source, utime, take);
		if (l->trig)
			trigger_set_tally(l->trig, 1);
		log_info("take %d started", take);
	} else if (a == TRIGGER_ACTION_STOP) {
		recorder_status(l->rec, &l->rst);
		trigger_event(l, a, source, utime, l->rst.take);
		recorder_stop(l->rec);
		lcm_out_set_tap(l->out, NULL, NULL);
		l->take_active = 0;
		if (l->trig)
			trigger_set_tally(l->trig, 0);
		log_info("take %d stopped", l->rst.take);
	}
}

/* A take that ended by itself (full disk, I/O error) is stopped here. */
static void take_check(struct loop *l)
{
	if (!l->take_active || recorder_recording(l->rec))
		return;
	recorder_status(l->rec, &l->rst);
	if (l->rst.state != RECORDER_ERROR)
		return;
	log_err("take %d: %s", l->rst.take, l->rst.error);
	lcm_out_set_tap(l->out, NULL, NULL);
	trigger_event(l, TRIGGER_ACTION_STOP, MOCAP_TRIGGER_T_SOURCE_SIGNAL, 0,
		      l->rst.take);
	recorder_stop(l->rec);
	l->take_active = 0;
	if (l->trig)
		trigger_set_tally(l->trig, 0);
}

/* Log Kinects that arrived or left; an arrival sends the source looking
 * for its missing sensors at once. */
static void usb_events(struct loop *l)
{
	struct usb_hotplug_event e;

	if (!l->usb)
		return;
	usb_hotplug_handle(l->usb);
	while (usb_hotplug_next(l->usb, &e) == 1) {
		log_info("usb: Kinect %04x:%04x %s on bus %d address %d%s%s",
			 e.vid, e.pid, e.arrived ? "arrived" : "left", e.bus,
			 e.address, e.serial[0] ? ", serial " : "", e.serial);
		if (e.arrived)
			source_device_arrived(l->src);
	}
}

/* Handle the trigger fd and the queued LCM requests. */
static void triggers(struct loop *l)
{
	struct trigger_event ev[8];
	int n;

	lcm_handle_timeout(lcm_out_lcm(l->out), 0);
	for (int i = 0; i < l->nreq; i++)
		take_action(l, l->req[i].action, l->req[i].source,
			    l->req[i].utime);
	l->nreq = 0;
	if (!l->trig)
		return;
	n = trigger_read(l->trig, ev, 8);
	if (n < 0 && n != -EAGAIN)
		log_warnx("trigger: %s", strerror(-n));
	for (int i = 0; i < n; i++)
		take_action(l, ev[i].action, MOCAP_TRIGGER_T_SOURCE_GPIO,
			    ev[i].utime);
}

struct loop *loop_create(const struct conf *c, char *err, size_t errlen)
{
	struct loop *l = calloc(1, sizeof(*l));
	struct source_options so = { 0 };
	struct fusion_config fc;
	size_t pixels = (size_t)MOCAP_MAX_WIDTH * MOCAP_MAX_HEIGHT;
	char url[2 * CONF_PATH_LEN + 8];

	if (!l) {
		snprintf(err, errlen, "out of memory");
		return NULL;
	}
	l->conf = *c;
	so.sim = &l->conf.sim;
	so.realtime = c->realtime;
	so.speed = c->replay_speed;
	so.want_images = 1;
	/* "lcm" alone listens where this node publishes: [mocapd] lcm_url. */
	if (!strcmp(c->source, "lcm") || !strncmp(c->source, "lcm#", 4)) {
		snprintf(url, sizeof(url), "lcm:%s%s", c->lcm_url,
			 c->source + 3);
		l->src = source_open(url, &so, err, errlen);
	} else {
		l->src = source_open(c->source, &so, err, errlen);
	}
	if (!l->src)
		goto fail;
	l->ncameras = source_ncameras(l->src);
	/* Depth sensors on Linux come without a skeleton tracker: say so. */
	if (!strcmp(source_scheme(l->src), "kinect") ||
	    !strcmp(source_scheme(l->src), "openni2"))
		log_warnx("%s", kinect_no_skeleton_reason());
	/* Kinects plugged in or out are news for the installer's journal; the
	 * kinect source itself reopens a lost sensor by serial. */
	if (!strcmp(source_scheme(l->src), "kinect")) {
		char why[256];

		l->usb = usb_hotplug_open(NULL, why, sizeof(why));
		if (!l->usb)
			log_warnx("usb hotplug: %s", why);
	}
	l->period_us = source_period_us(l->src);
	fc = c->fusion;
	fc.ncameras = l->ncameras;
	l->fusion = fusion_create(&fc, err, errlen);
	if (!l->fusion)
		goto fail;
	l->conf.fusion = fc;
	l->sync = sync_create(l->ncameras, l->period_us,
			      (int64_t)(c->sync_deadline_ms * 1000.0), pixels,
			      pixels * 3);
	if (!l->sync) {
		snprintf(err, errlen, "sync: cannot allocate frame buffers for "
			 "%d cameras", l->ncameras);
		goto fail;
	}
	l->out = lcm_out_open(c->lcm_url,
			      (c->publish_camera || c->role == ROLE_CAPTURE
				       ? LCM_OUT_PUBLISH_CAMERA : 0) |
			      (c->camera_images ? LCM_OUT_IMAGES
						: LCM_OUT_PATCHES) |
			      (c->recorder_lz4 ? LCM_OUT_LZ4 : 0),
			      err, errlen);
	if (!l->out)
		goto fail;
	if (lcm_out_set_node(l->out, c->node) < 0) {	/* conf checks length */
		snprintf(err, errlen, "node '%s': name too long", c->node);
		goto fail;
	}
	if (c->record_dir[0]) {
		struct recorder_config rc = { 0 };

		rc.dir = c->record_dir;
		rc.queue_bytes = (size_t)c->recorder_queue_mb << 20;
		rc.fsync_ms = (unsigned)c->recorder_fsync_ms;
		l->rec = recorder_open(&rc, err, errlen);
		if (!l->rec)
			goto fail;
	}
	if (c->trigger_enabled) {
		struct trigger_config tc;

		trigger_config_default(&tc);
		tc.chip = c->trigger_chip;
		tc.line = c->trigger_line[0] ? c->trigger_line : NULL;
		tc.offset = c->trigger_offset;
		tc.active_low = c->trigger_active_low;
		tc.bias = c->trigger_bias;
		tc.debounce_ms = c->trigger_debounce_ms;
		if (c->trigger_tally[0]) {
			char *end;
			long off = strtol(c->trigger_tally, &end, 10);
			if (*end == '\0' && end != c->trigger_tally)
				tc.tally_offset = (int)off;
			else
				tc.tally_line = c->trigger_tally;
		}
		trigger_config_set_edges(&tc, c->trigger_edge,
					 c->trigger_action);
		l->trig = trigger_open(&tc, err, errlen);
		if (!l->trig)
			goto fail;
		log_info("trigger: %s", trigger_describe(l->trig));
	}
	lcm_subscribe(lcm_out_lcm(l->out), CH_TRIGGER, on_trigger_request, l);
	l->notify = notify_open();
	if (!l->notify) {
		snprintf(err, errlen, "notify: out of memory");
		goto fail;
	}
	if (c->calibration_file[0] && access(c->calibration_file, R_OK) == 0) {
		/* a stored calibration wins: it is this rig's */
		if (fusion_load_calibration(l->fusion, c->calibration_file, err,
					    errlen) < 0)
			goto fail;
		log_info("extrinsics from %s", c->calibration_file);
	} else if (seed_extrinsics(l) < l->ncameras) {
		log_info("source knows no extrinsics for some cameras: fusion "
			 "calibrates them from skeletons");
	}
	for (int i = 0; i < 8; i++)
		l->status.cameras[i].last_error =
			l->cam_error[i < MOCAP_MAX_CAMERAS ? i : 0];
	l->status.take_file = l->take_file;
	l->status.message = l->message;
	log_info("source %s: %d cameras, %.1f fps; publishing on %s",
		 c->source, l->ncameras, 1e6 / (double)l->period_us,
		 c->lcm_url);
	return l;
fail:
	loop_destroy(l);
	return NULL;
}

void loop_destroy(struct loop *l)
{
	char err[256];

	if (!l)
		return;
	/* Keep what was calibrated (or refined) for the next start. */
	if (l->fusion && l->conf.calibration_file[0] &&
	    l->conf.role != ROLE_CAPTURE &&
	    fusion_save_calibration(l->fusion, l->conf.calibration_file, err,
				    sizeof(err)) < 0)
		log_warnx("calibration not saved: %s", err);
	notify_close(l->notify);
	usb_hotplug_close(l->usb);
	trigger_close(l->trig);
	recorder_close(l->rec);	/* drains, syncs and closes a running take */
	lcm_out_close(l->out);
	sync_destroy(l->sync);
	fusion_destroy(l->fusion);
	source_close(l->src);
	free(l);
}

void loop_get_stats(const struct loop *l, struct loop_stats *out)
{
	*out = l->stats;
	out->malformed = source_malformed(l->src);
}

static void note_latency(struct loop *l, int64_t us)
{
	l->lat[l->lat_head] = us;
	l->lat_head = (l->lat_head + 1) % LAT_RING;
	if (l->nlat < LAT_RING)
		l->nlat++;
}

/* p50 and p99 of the kept latencies, ms (insertion sort: n <= 64). */
static void latency_percentiles(const struct loop *l, float *p50, float *p99)
{
	int64_t v[LAT_RING];
	int n = l->nlat;

	*p50 = *p99 = 0.0f;
	if (!n)
		return;
	memcpy(v, l->lat, sizeof(v[0]) * (size_t)n);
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

/* Fuse one frameset and publish what it gives. No allocation. */
static void process(struct loop *l, const struct frameset *fs)
{
	int64_t t0 = mono_us();
	int rc;

	l->stats.framesets++;
	for (int c = 0; c < fs->ncameras; c++)
		if (fs->present[c] && (l->conf.capture_mask & (1u << c)))
			lcm_out_camera(l->out, &fs->cam[c]);
	if (l->conf.role == ROLE_CAPTURE) {
		/* a capture node only sends its cameras to the fusion node */
		l->stats.published++;
		notify_progress(l->notify);
		note_latency(l, mono_us() - t0);
		return;
	}
	if (l->conf.publish_truth &&
	    source_truth(l->src, fs->utime, &l->truth) == 0)
		lcm_out_truth(l->out, &l->truth, fs->utime, fs->frame);
	rc = fusion_step(l->fusion, fs, &l->unified);
	if (rc == -EAGAIN)	/* look-ahead filling: no skeleton yet */
		return;
	if (rc < 0) {
		l->stats.fusion_errors++;
		return;
	}
	if (lcm_out_skeleton(l->out, &l->unified) == 0) {
		l->stats.published++;
		notify_progress(l->notify);
	}
	note_latency(l, mono_us() - t0);
}

static void publish_calibration(struct loop *l, int64_t now_real)
{
	mocap_calibration_t *m = &l->calib;
	int truth = 0;

	/* The source's extrinsics (truth when simulated) ... */
	memset(m, 0, sizeof(*m));
	m->utime = now_real;
	m->source = MOCAP_CALIBRATION_T_SOURCE_TRUTH;
	m->ncameras = (int8_t)l->ncameras;
	for (int c = 0; c < l->ncameras; c++) {
		struct pose p;

		m->cameras[c].camera = (int8_t)c;
		if (source_extrinsics(l->src, c, &p) < 0)
			continue;
		m->cameras[c].valid = 1;
		memcpy(m->cameras[c].rotation, p.r, sizeof(p.r));
		memcpy(m->cameras[c].translation, p.t, sizeof(p.t));
		truth++;
	}
	if (truth && !strncmp(l->conf.source, "sim", 3))
		lcm_out_calibration(l->out, m);
	/* ... and what fusion works with. */
	m->source = l->conf.fusion.calibration == FUSION_CALIB_FIXED
			    ? MOCAP_CALIBRATION_T_SOURCE_FILE
			    : MOCAP_CALIBRATION_T_SOURCE_SKELETON;
	m->reference = (int8_t)l->conf.fusion.reference_camera;
	for (int c = 0; c < l->ncameras; c++) {
		struct pose p;
		float res = 0.0f;
		int used = 0;

		m->cameras[c].valid = 0;
		if (fusion_get_extrinsics(l->fusion, c, &p, &res, &used) < 0)
			continue;
		m->cameras[c].valid = 1;
		memcpy(m->cameras[c].rotation, p.r, sizeof(p.r));
		memcpy(m->cameras[c].translation, p.t, sizeof(p.t));
		m->cameras[c].residual_m = res;
		m->cameras[c].joints_used = used;
	}
	lcm_out_calibration(l->out, m);
}

/*
 * 0 absent (never seen), 1 streaming, 2 lost: nothing for 2.5 frame
 * periods, so a camera that stops is marked lost within 3 frames.
 */
static int camera_state(const struct loop *l,
			const struct sync_camera_stats *st, int64_t now_mono)
{
	if (!st->last_mono)
		return 0;
	if (!l->ended && now_mono - st->last_mono > 5 * l->period_us / 2)
		return 2;
	return 1;
}

static void publish_status(struct loop *l, int64_t now_mono);

/*
 * A camera lost or back is news: log it and publish status now rather
 * than at the next 1 Hz tick.
 */
static void watch_cameras(struct loop *l, int64_t now_mono)
{
	int changed = 0;

	for (int c = 0; c < l->ncameras; c++) {
		struct sync_camera_stats st;
		int state;

		sync_camera_stats(l->sync, c, &st);
		state = camera_state(l, &st, now_mono);
		if (state == l->cam_state[c])
			continue;
		if (state == 2)
			log_warnx("camera %d lost: nothing for %lld ms", c,
				  (long long)(now_mono - st.last_mono) / 1000);
		else if (l->cam_state[c] == 2)
			log_info("camera %d back", c);
		l->cam_state[c] = state;
		changed = 1;
	}
	if (changed)
		publish_status(l, now_mono);
}

/* Remote senders whose frames were dropped since the last call, with the
 * counts by reason: from the 1 Hz status, and once more at stop. */
static void log_sender_drops(struct loop *l)
{
	for (int i = 0; i < SOURCE_MAX_SENDERS &&
			source_get_sender_status(l->src, i, &l->sst) == 0; i++) {
		if (l->sst.dropped <= l->sender_logged[i])
			continue;
		log_warnx("sender %s: %lld of %lld frames dropped (%s)",
			  l->sst.name, (long long)l->sst.dropped,
			  (long long)l->sst.received, l->sst.why);
		l->sender_logged[i] = l->sst.dropped;
	}
}

static void publish_status(struct loop *l, int64_t now_mono)
{
	mocap_status_t *s = &l->status;
	int streaming = 0;
	struct statvfs vfs;

	s->utime = real_us();
	s->uptime_us = now_mono - l->start_mono;
	s->framesets = l->stats.framesets;
	s->published = l->stats.published;
	s->dropped = l->stats.fusion_errors;
	s->malformed = source_malformed(l->src);
	latency_percentiles(l, &s->fusion_p50_ms, &s->fusion_p99_ms);
	s->ncameras = (int8_t)l->ncameras;
	for (int c = 0; c < l->ncameras; c++) {
		struct sync_camera_stats st;
		mocap_camera_status_t *cs = &s->cameras[c];

		sync_camera_stats(l->sync, c, &st);
		source_get_camera_status(l->src, c, &l->cst);
		cs->camera = (int8_t)c;
		cs->clock_offset_us = l->cst.have_offset ? l->cst.clock_offset_us
							 : 0;
		/* A camera's problem is logged when it appears and when it
		 * clears, not every second (its text may count retries). */
		if (l->cst.error[0] && !l->cam_error[c][0])
			log_warnx("camera %d: %s", c, l->cst.error);
		else if (!l->cst.error[0] && l->cam_error[c][0])
			log_info("camera %d: ok again (was: %s)", c,
				 l->cam_error[c]);
		snprintf(l->cam_error[c], sizeof(l->cam_error[c]), "%s",
			 l->cst.error);
		cs->fps = l->last_status_mono && now_mono > l->last_status_mono
				  ? (float)((double)(st.frames - l->last_frames[c]) *
					    1e6 / (double)(now_mono -
							   l->last_status_mono))
				  : 0.0f;
		l->last_frames[c] = st.frames;
		cs->frames = st.frames;
		cs->dropped = st.late + st.overflow + st.missing +
			      l->cst.dropped;
		cs->state = (int8_t)camera_state(l, &st, now_mono);
		streaming += cs->state == 1;
	}
	s->take_state = 0;
	s->disk_free_bytes = -1;
	s->malformed += l->malformed_requests;
	if (l->rec) {
		recorder_status(l->rec, &l->rst);
		s->take_state = (int8_t)l->rst.state;
		s->take_number = l->rst.take;
		snprintf(l->take_file, sizeof(l->take_file), "%s",
			 l->rst.file);
		s->take_bytes = l->rst.bytes;
		s->take_dropped = l->rst.drops;
		s->disk_free_bytes = l->rst.disk_free;
	} else if (l->conf.record_dir[0] &&
		   statvfs(l->conf.record_dir, &vfs) == 0) {
		s->disk_free_bytes = (int64_t)vfs.f_bavail * (int64_t)vfs.f_frsize;
	}
	log_sender_drops(l);
	l->last_status_mono = now_mono;
	snprintf(l->message, sizeof(l->message), "streaming %d of %d cameras",
		 streaming, l->ncameras);
	lcm_out_status(l->out, s);
	notify_status(l->notify, l->message);
}

/* Read what the source has ready and complete framesets. */
static int pump(struct loop *l, int64_t *budget)
{
	for (int n = 0; n < READS_PER_TURN && !l->ended; n++) {
		int rc = source_read(l->src, sync_slot(l->sync));

		if (rc == 0)
			break;
		if (rc < 0) {
			const char *why = source_error(l->src);

			l->ended = 1;
			if (rc == -ENODATA) {
				/* the end; a source may say why (cut short) */
				if (why[0])
					log_warnx("source %s: %s",
						  l->conf.source, why);
				break;
			}
			log_err("source %s: %s", l->conf.source,
				why[0] ? why : strerror(-rc));
			return -EIO;
		}
		sync_push(l->sync, mono_us());
		while ((!budget || *budget > 0) &&
		       sync_pop(l->sync, mono_us(), 0, &l->fs) == 1) {
			process(l, &l->fs);
			if (budget)
				(*budget)--;
		}
		if (budget && *budget <= 0)
			return 0;
	}
	while ((!budget || *budget > 0) &&
	       sync_pop(l->sync, mono_us(), l->ended, &l->fs) == 1) {
		process(l, &l->fs);
		if (budget)
			(*budget)--;
	}
	return 0;
}

int64_t loop_run_framesets(struct loop *l, int64_t n)
{
	int64_t budget = n;

	while (budget > 0 && !l->ended) {
		int64_t due = source_next_due(l->src);
		int64_t now = mono_us();
		if (due > now) {
			struct timespec ts = { (due - now) / 1000000,
					       ((due - now) % 1000000) * 1000 };
			nanosleep(&ts, NULL);
		}
		if (pump(l, &budget) < 0)
			return -EIO;
	}
	return n - budget;
}

static int64_t min_due(int64_t a, int64_t b)
{
	if (a < 0)
		return b;
	if (b < 0)
		return a;
	return a < b ? a : b;
}

int loop_run(struct loop *l, volatile sig_atomic_t *sig)
{
	int64_t end = 0, now;
	sigset_t unblocked;
	struct pollfd pfd[4];

	sigemptyset(&unblocked);
	if (!l->start_mono) {
		l->start_mono = mono_us();
		l->start_real = real_us();
		l->next_status = l->start_mono;
		if (l->conf.record_at_start)
			take_action(l, TRIGGER_ACTION_START,
				    MOCAP_TRIGGER_T_SOURCE_STARTUP, 0);
	}
	if (l->conf.duration_s > 0)
		end = mono_us() + (int64_t)(l->conf.duration_s * 1e6);
	for (;;) {
		int64_t due, timeout_us;
		int nfd = 0, fd;

		if (*sig) {
			int s = *sig;
			*sig = 0;
			if (s == SIGHUP)
				return LOOP_RELOAD;
			log_info("signal %d: stopping", s);
			break;
		}
		if (pump(l, NULL) < 0) {
			take_action(l, TRIGGER_ACTION_STOP,
				    MOCAP_TRIGGER_T_SOURCE_SIGNAL, 0);
			return -EIO;
		}
		triggers(l);
		usb_events(l);
		take_check(l);
		now = mono_us();
		watch_cameras(l, now);
		if (l->stats.published && !l->ready_sent) {
			notify_ready(l->notify, "streaming");
			l->ready_sent = 1;
		}
		if (now >= l->next_status) {
			publish_status(l, now);
			publish_calibration(l, real_us());
			l->next_status += STATUS_PERIOD_US;
			if (l->next_status < now)
				l->next_status = now + STATUS_PERIOD_US;
		}
		notify_tick(l->notify, now);
		if (l->ended) {
			log_info("source %s ended after %lld framesets",
				 l->conf.source,
				 (long long)l->stats.framesets);
			break;
		}
		if (end && now >= end) {
			log_info("duration of %.1f s reached",
				 l->conf.duration_s);
			break;
		}
		due = source_next_due(l->src);
		due = min_due(due, sync_deadline(l->sync));
		due = min_due(due, l->next_status);
		due = min_due(due, notify_next_due(l->notify));
		if (end)
			due = min_due(due, end);
		timeout_us = due < 0 ? 1000000 : due - now;
		if (timeout_us < 0)
			timeout_us = 0;
		fd = source_fd(l->src);
		if (fd >= 0) {
			pfd[nfd].fd = fd;
			pfd[nfd++].events = POLLIN;
		}
		pfd[nfd].fd = lcm_get_fileno(lcm_out_lcm(l->out));
		pfd[nfd++].events = POLLIN;
		if (l->trig) {
			pfd[nfd].fd = trigger_fd(l->trig);
			pfd[nfd++].events = POLLIN;
		}
		if (l->usb) {
			pfd[nfd].fd = usb_hotplug_fd(l->usb);
			pfd[nfd++].events = POLLIN;
		}
		struct timespec ts = { timeout_us / 1000000,
				       (timeout_us % 1000000) * 1000 };
		if (ppoll(pfd, (nfds_t)nfd, &ts, &unblocked) < 0 &&
		    errno != EINTR) {
			log_warn("ppoll");
			return -errno;
		}
	}
	/* Stop: the take gets its stop event and is flushed and closed. */
	log_sender_drops(l);
	take_action(l, TRIGGER_ACTION_STOP, MOCAP_TRIGGER_T_SOURCE_SIGNAL, 0);
	notify_stopping(l->notify);
	return LOOP_STOPPED;
}

int loop_reload(struct loop *l, const struct conf *c, char *err,
		size_t errlen)
{
	if (strcmp(c->source, l->conf.source) ||
	    strcmp(c->lcm_url, l->conf.lcm_url) ||
	    c->sim.ncameras != l->conf.sim.ncameras ||
	    c->sim.width != l->conf.sim.width ||
	    c->sim.height != l->conf.sim.height || c->layout != l->conf.layout ||
	    strcmp(c->record_dir, l->conf.record_dir) ||
	    c->trigger_enabled != l->conf.trigger_enabled ||
	    strcmp(c->trigger_chip, l->conf.trigger_chip) ||
	    strcmp(c->trigger_line, l->conf.trigger_line) ||
	    c->trigger_offset != l->conf.trigger_offset) {
		snprintf(err, errlen, "%s: source, lcm_url, cameras, image size, "
			 "layout, record_dir and the trigger line need a "
			 "restart; keeping the running configuration",
			 c->path);
		return -EPERM;
	}
	notify_reloading(l->notify);
	l->conf.duration_s = c->duration_s;
	l->conf.publish_truth = c->publish_truth;
	log_set_level(c->log_level);
	l->conf.log_level = c->log_level;
	notify_status(l->notify, "reloaded");
	/* sd_notify wants READY=1 again after RELOADING=1 */
	notify_ready(l->notify, "streaming");
	return 0;
}
