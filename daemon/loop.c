/*
 * loop.c - see loop.h.
 *
 * Order of work in one turn of the loop: read what the source has ready
 * into the sync's staging buffer, run the tracker on it in place (frames
 * without a skeleton, daemon/tracking.h), complete framesets, fuse and
 * publish each, then the triggers and takes (takes.h), the source's news for the
 * log, status and calibration at 1 Hz (status.h), the watchdog, then sleep
 * in ppoll() until the nearest deadline. Nothing here blocks on a device:
 * a source that must (opening a USB sensor) does it on a thread of its
 * own (drivers/freenect.c).
 */
#include "loop.h"

#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "../drivers/clock.h"
#include "../model/pose.h"
#include "../drivers/source.h"
#include "../fusion/fusion.h"
#include "gate.h"
#include "lcm_out.h"
#include "log.h"
#include "notify.h"
#include "status.h"
#include "sync.h"
#include "takes.h"
#include "tracking.h"
#include "trigger.h"

#define READS_PER_TURN 64	/* bound the work between housekeeping */

struct loop {
	struct conf conf;
	struct source *src;
	struct fusion *fusion;
	struct pose_builder *pose;	/* pose_t beside each skeleton */
	struct body_pose posebuf;
	struct lcm_out *out;
	struct sync *sync;
	struct notify *notify;
	struct takes *takes;
	struct status *status;
	struct tracking *tracking;	/* NULL: [tracker] enable = no */
	struct gate *gate;		/* plausibility at the door */
	int ncameras;
	int64_t period_us;
	int ended;		/* the source has no more frames */
	int ready_sent;
	int started;
	int64_t start_mono;	/* of the first loop_run(): --duration counts
				   from it, across reloads */
	struct frameset fs;
	struct unified_skeleton unified;
	struct skeleton truth;
	struct loop_stats stats;
	char fusion_error[FUSION_ERROR_LEN];	/* as last logged */
	/* the first frameset of the current run of framesets in which no
	 * calibrated camera tracks anyone, -1 when someone is tracked */
	int64_t unfused_since;
	/* of the newest frameset: cameras whose skeleton tracks someone, and
	 * how many of those are calibrated (for the log's "why not") */
	int tracking_cams, tracking_calibrated;
	/* the first frameset of the current run of skeletons published with
	 * no joint TRACKED (all INFERRED: back views only), -1 otherwise */
	int64_t inferred_since;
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

/* The frame number trigger events refer to: the last frameset's. */
static int64_t last_frame(const struct loop *l)
{
	return l->stats.framesets ? l->fs.frame : 0;
}

static void status_input(const struct loop *l, struct status_input *in)
{
	in->framesets = l->stats.framesets;
	in->published = l->stats.published;
	in->fusion_errors = l->stats.fusion_errors;
	in->unfused = l->stats.unfused;
	in->unfused_now = l->unfused_since >= 0;
	in->ended = l->ended;
}

/* The source's news (a Kinect plugged in or out...), for the log. */
static void source_events(struct loop *l)
{
	char line[256];

	for (int i = 0; i < 16 && source_next_event(l->src, line,
						    sizeof(line)) == 1; i++)
		log_info("%s", line);
}

struct loop *loop_create(const struct conf *c, char *err, size_t errlen)
{
	struct loop *l = calloc(1, sizeof(*l));
	struct source_options so = { 0 };
	struct fusion_config fc;
	size_t pixels = (size_t)MOCAP_MAX_WIDTH * MOCAP_MAX_HEIGHT;

	if (!l) {
		snprintf(err, errlen, "out of memory");
		return NULL;
	}
	l->conf = *c;
	l->unfused_since = -1;
	l->inferred_since = -1;
	so.sim = &l->conf.sim;
	so.realtime = c->realtime;
	so.speed = c->replay_speed;
	so.want_images = 1;
	so.lcm_url = c->lcm_url;	/* "lcm" alone listens where we publish */
	l->src = source_open(c->source, &so, err, errlen);
	if (!l->src)
		goto fail;
	l->ncameras = source_ncameras(l->src);
	/* A recording says its own layout: [sim] layout has nothing to do
	 * with it, and [mocapd] layout, if given, must agree. */
	{
		int lay = source_layout(l->src);

		if (lay && lay != l->conf.layout) {
			if (c->layout_given) {
				snprintf(err, errlen, "source %s: its skeletons "
					 "have %d joints, but [mocapd] layout = "
					 "%d: expected the same layout (or "
					 "leave layout unset)", c->source, lay,
					 l->conf.layout);
				goto fail;
			}
			log_info("source %s: skeletons of %d joints (the "
				 "recording's layout)", c->source, lay);
			l->conf.layout = lay;
			l->conf.fusion.layout = lay;
			l->conf.tracker.layout = lay;
		}
	}
	if (c->tracker_enable != CONF_TRACKER_NO) {
		/* every camera's tracker now: fixed memory, none made later */
		l->tracking = tracking_create(&l->conf, l->ncameras, err,
					      errlen);
		if (!l->tracking)
			goto fail;
	}
	/* e.g. depth sensors on Linux come without a skeleton: say whether
	 * the tracker makes up for it */
	if (source_notice(l->src)[0] && l->tracking)
		log_info("%s. The built-in tracker fits a skeleton to each "
			 "camera's depth ([tracker] enable = %s)",
			 source_notice(l->src),
			 c->tracker_enable == CONF_TRACKER_YES ? "yes" : "auto");
	else if (source_notice(l->src)[0])
		log_warnx("%s, and [tracker] enable = no: these cameras give "
			  "fusion no skeleton (docs/sensors.md)",
			  source_notice(l->src));
	l->period_us = source_period_us(l->src);
	fc = l->conf.fusion;
	fc.ncameras = l->ncameras;
	l->fusion = fusion_create(&fc, err, errlen);
	if (!l->fusion)
		goto fail;
	l->conf.fusion = fc;
	l->pose = pose_builder_create(fc.layout, err, errlen);
	if (!l->pose)
		goto fail;
	l->gate = gate_create(l->ncameras, l->period_us);
	if (!l->gate) {
		snprintf(err, errlen, "gate: out of memory");
		goto fail;
	}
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
	l->takes = takes_open(c, l->out, err, errlen);
	if (!l->takes)
		goto fail;
	l->notify = notify_open();
	if (!l->notify) {
		snprintf(err, errlen, "notify: out of memory");
		goto fail;
	}
	l->status = status_create(&(struct status_deps){
		.out = l->out, .notify = l->notify, .src = l->src,
		.sync = l->sync, .fusion = l->fusion, .takes = l->takes,
		.tracking = l->tracking, .gate = l->gate,
		.conf = &l->conf });
	if (!l->status) {
		snprintf(err, errlen, "status: out of memory");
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
	status_destroy(l->status);
	notify_close(l->notify);
	takes_close(l->takes);	/* drains, syncs and closes a running take */
	lcm_out_close(l->out);
	sync_destroy(l->sync);
	gate_destroy(l->gate);
	tracking_destroy(l->tracking);
	fusion_destroy(l->fusion);
	pose_builder_destroy(l->pose);
	source_close(l->src);
	free(l);
}

void loop_get_stats(const struct loop *l, struct loop_stats *out)
{
	*out = l->stats;
	out->malformed = source_malformed(l->src);
	out->refused = gate_refused(l->gate);
	for (int c = 0; l->tracking && c < l->ncameras; c++) {
		struct tracking_camera tc;

		if (tracking_get_camera(l->tracking, c, &tc, 0) < 0)
			continue;
		out->tracked_frames += tc.frames;
		out->tracker_acquisitions += tc.acquisitions;
		out->tracker_losses += tc.losses;
	}
}

static void publish(struct loop *l, int rc, int64_t frame, int64_t t0);

/* For the log when nothing is fused: which cameras of fs track someone,
 * and which of those are calibrated. */
static void count_tracking(struct loop *l, const struct frameset *fs)
{
	l->tracking_cams = l->tracking_calibrated = 0;
	for (int c = 0; c < fs->ncameras; c++) {
		const struct skeleton *s = &fs->cam[c].skel;
		struct fusion_calib_report cr;
		int tracked = 0;

		if (!fs->present[c])
			continue;
		for (int j = 0; j < s->layout && !tracked; j++)
			tracked = s->joint[j].state == JOINT_TRACKED;
		if (!tracked)
			continue;
		l->tracking_cams++;
		if (fusion_calibration_report(l->fusion, c, &cr) == 0 &&
		    cr.state == FUSION_CALIB_CALIBRATED)
			l->tracking_calibrated++;
	}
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
		status_latency(l->status, mono_us() - t0);
		return;
	}
	if (l->conf.publish_truth &&
	    source_truth(l->src, fs->utime, &l->truth) == 0)
		lcm_out_truth(l->out, &l->truth, fs->utime, fs->frame);
	rc = fusion_step(l->fusion, fs, &l->unified);
	if (rc == -EAGAIN)	/* look-ahead filling: no skeleton yet */
		return;
	if (rc == -ENODATA)
		count_tracking(l, fs);
	publish(l, rc, fs->frame, t0);
}

/*
 * What fusion gave for a frameset (rc of fusion_step or fusion_drain,
 * l->unified; frame: the newest frameset, for the log): published, or
 * said why not. No allocation.
 */
static void publish(struct loop *l, int rc, int64_t frame, int64_t t0)
{
	if (rc == -ENODATA) {
		/* Nobody tracked by a calibrated camera, or a new rig's
		 * world frame not placed yet: a skeleton of nothing but
		 * NOT_TRACKED joints, or one in the wrong frame, is not
		 * published (a client would draw a frozen or collapsed body,
		 * or a tilted one). Said once per gap, counted in status. */
		struct fusion_calib_report cr;

		l->stats.unfused++;
		if (l->unfused_since < 0) {
			l->unfused_since = frame;
			if (fusion_calibration_report(l->fusion, 0, &cr) == 0 &&
			    cr.world == 0)	/* a new rig placing itself */
				log_info("frameset %lld: the world frame (floor, "
					 "capture centre) is not placed yet; "
					 "nothing published until it is",
					 (long long)frame);
			else if (!l->tracking_cams)
				log_info("frameset %lld: no camera tracks "
					 "anyone; nothing published until one "
					 "does", (long long)frame);
			else if (!l->tracking_calibrated)
				log_info("frameset %lld: %d camera(s) track "
					 "the person, none of them calibrated "
					 "yet; nothing published until one is",
					 (long long)frame, l->tracking_cams);
			else
				log_info("frameset %lld: none of the %d "
					 "calibrated camera(s) tracking the "
					 "person is judged to see their front; "
					 "nothing published until one is",
					 (long long)frame, l->tracking_calibrated);
		}
		return;
	}
	if (l->unfused_since >= 0) {
		log_info("frameset %lld: fused again after %lld framesets "
			 "with nobody tracked", (long long)frame,
			 (long long)(frame - l->unfused_since));
		l->unfused_since = -1;
	}
	if (rc < 0) {
		/* An exception inside fusion is logged when it first appears
		 * and when its text changes, not every frameset; status counts
		 * every dropped frameset. */
		const char *why = fusion_last_error(l->fusion);

		l->stats.fusion_errors++;
		if (why[0] && strcmp(why, l->fusion_error)) {
			log_err("frameset %lld dropped: %s",
				(long long)frame, why);
			snprintf(l->fusion_error, sizeof(l->fusion_error), "%s",
				 why);
		}
		return;
	}
	{
		/* Published, but said: a skeleton whose every joint is
		 * INFERRED (the calibrated cameras see only the person's back,
		 * its depth not learned yet: docs/fusion.md) is marked so on
		 * the wire, and the log says when such a run begins and ends. */
		int tracked = 0;

		for (int j = 0; j < l->unified.layout && !tracked; j++)
			tracked = l->unified.joint[j].state == JOINT_TRACKED;
		if (!tracked && l->inferred_since < 0) {
			l->inferred_since = frame;
			log_info("frameset %lld: every joint INFERRED (the "
				 "calibrated cameras see only the person's "
				 "back); published marked so",
				 (long long)frame);
		} else if (tracked && l->inferred_since >= 0) {
			log_info("frameset %lld: joints tracked again after "
				 "%lld framesets with every joint inferred",
				 (long long)frame,
				 (long long)(frame - l->inferred_since));
			l->inferred_since = -1;
		}
	}
	if (lcm_out_skeleton(l->out, &l->unified) == 0) {
		l->stats.published++;
		notify_progress(l->notify);
	}
	status_latency(l->status, mono_us() - t0);
	/* MOCAP_POSE after the skeleton (additive: skeleton_t first, as
	 * before), with fusion's bone lengths as they are learned */
	{
		float len[SKELETON_MAX_BONES];

		if (fusion_ideal_bones(l->fusion, len) >= 0)
			pose_builder_set_lengths(l->pose, len);
		if (pose_builder_step(l->pose, &l->unified, &l->posebuf) == 0)
			lcm_out_pose(l->out, &l->posebuf);
	}
}

/* At the end of a replay: what fusion's look-ahead still holds (the last
 * face_lookahead + smooth_lookahead framesets) is fused and published too. */
static void drain(struct loop *l)
{
	int rc, n = 0;

	if (l->conf.role == ROLE_CAPTURE)
		return;
	while ((rc = fusion_drain(l->fusion, &l->unified)) != -ENOENT) {
		publish(l, rc, l->unified.frame, mono_us());
		if (rc < 0 && rc != -ENODATA)
			break;
		n++;
	}
	if (n)
		log_debug("the look-ahead's last %d framesets fused", n);
}

/* Read what the source has ready and complete framesets. */
static int pump(struct loop *l, int64_t *budget)
{
	for (int n = 0; n < READS_PER_TURN && !l->ended; n++) {
		struct frame_buf *slot = sync_slot(l->sync);
		int rc = source_read(l->src, slot);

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
		/* a time far from the stream's is refused at the door, never
		 * waited for (gate.h) */
		if (gate_time(l->gate, &slot->f, mono_us()) < 0)
			continue;
		/* the tracker writes the skeleton into the frame in place:
		 * publish, takes and fusion all see it */
		if (l->tracking)
			tracking_frame(l->tracking, &slot->f, mono_us());
		/* implausible joints never reach sync, fusion or takes */
		gate_joints(l->gate, &slot->f, mono_us());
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
	if (!l->started) {
		l->started = 1;
		l->start_mono = mono_us();
		status_start(l->status, l->start_mono);
		if (l->conf.record_at_start)
			takes_action(l->takes, TRIGGER_ACTION_START,
				     MOCAP_TRIGGER_T_SOURCE_STARTUP, 0,
				     last_frame(l));
	}
	for (;;) {
		struct status_input in;
		int64_t due, timeout_us;
		int nfd = 0, fd;

		end = l->conf.duration_s > 0
			      ? l->start_mono +
					(int64_t)(l->conf.duration_s * 1e6)
			      : 0;
		if (*sig) {
			int s = *sig;
			*sig = 0;
			if (s == SIGHUP)
				return LOOP_RELOAD;
			log_info("signal %d: stopping", s);
			break;
		}
		if (pump(l, NULL) < 0) {
			takes_action(l->takes, TRIGGER_ACTION_STOP,
				     MOCAP_TRIGGER_T_SOURCE_SIGNAL, 0,
				     last_frame(l));
			return -EIO;
		}
		takes_poll(l->takes, last_frame(l));
		source_events(l);
		if (l->tracking)
			tracking_tick(l->tracking, mono_us());
		now = mono_us();
		status_input(l, &in);
		status_watch(l->status, &in, now);
		if (l->stats.published && !l->ready_sent) {
			notify_ready(l->notify, "streaming");
			l->ready_sent = 1;
		}
		status_tick(l->status, &in, now);
		notify_tick(l->notify, now);
		if (l->ended) {
			log_info("source %s ended after %lld framesets",
				 l->conf.source,
				 (long long)l->stats.framesets);
			drain(l);
			break;
		}
		if (end && now >= end) {
			log_info("duration of %.1f s reached",
				 l->conf.duration_s);
			break;
		}
		due = source_next_due(l->src);
		due = min_due(due, sync_deadline(l->sync));
		due = min_due(due, status_next_due(l->status));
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
		pfd[nfd].fd = takes_net_fd(l->takes);
		pfd[nfd++].events = POLLIN;
		if (takes_fd(l->takes) >= 0) {
			pfd[nfd].fd = takes_fd(l->takes);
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
	status_log_sender_drops(l->status);
	takes_action(l->takes, TRIGGER_ACTION_STOP,
		     MOCAP_TRIGGER_T_SOURCE_SIGNAL, 0, last_frame(l));
	notify_stopping(l->notify);
	return LOOP_STOPPED;
}

int loop_reload(struct loop *l, const struct conf *c, char *err,
		size_t errlen)
{
	static struct conf next;	/* 40 kB: not on the stack */
	struct conf_diff d;
	char why[256];
	int rc, retrack;

	next = *c;
	next.fusion.ncameras = l->ncameras;	/* derived as at create */
	conf_diff(&l->conf, &next, &d);
	if (d.nrestart) {
		snprintf(err, errlen, "%s: %s: need a restart; keeping the "
			 "running configuration (nothing applied)",
			 l->conf.path[0] ? l->conf.path : "(defaults)",
			 d.restart);
		return -EPERM;
	}
	if (!d.nlive) {
		log_info("reload: nothing changed");
		notify_ready(l->notify, "streaming");
		return 0;
	}
	notify_reloading(l->notify);
	/* What can fail goes first, and is undone if what follows fails.
	 * The trackers' live keys: new trackers made aside, swapped in last
	 * (enable, and what sizes them, are restart keys: conf_diff). */
	retrack = l->tracking && memcmp(&l->conf.tracker, &next.tracker,
					sizeof(next.tracker));
	if (retrack) {
		rc = tracking_prepare(l->tracking, &next.tracker, why,
				      sizeof(why));
		if (rc < 0) {
			snprintf(err, errlen, "tracker: %s; keeping the running "
				 "configuration", why);
			notify_ready(l->notify, "streaming");
			return rc;
		}
	}
	rc = fusion_reconfigure(l->fusion, &next.fusion, why, sizeof(why));
	if (rc < 0) {
		if (retrack)
			tracking_abort(l->tracking);
		snprintf(err, errlen, "%s; keeping the running configuration",
			 why);
		notify_ready(l->notify, "streaming");
		return rc;
	}
	rc = takes_reconfigure(l->takes, &l->conf, &next, why, sizeof(why));
	if (rc < 0) {
		if (retrack)
			tracking_abort(l->tracking);
		fusion_reconfigure(l->fusion, &l->conf.fusion, NULL, 0);
		snprintf(err, errlen, "%s; keeping the running configuration",
			 why);
		notify_ready(l->notify, "streaming");
		return rc;
	}
	if (retrack)
		tracking_commit(l->tracking);	/* each camera starts over */
	sync_set_deadline(l->sync, (int64_t)(next.sync_deadline_ms * 1000.0));
	lcm_out_set_publish_camera(l->out, next.publish_camera ||
						   next.role == ROLE_CAPTURE);
	lcm_out_set_node(l->out, next.node);	/* conf checked its length */
	log_set_level(next.log_level);
	l->conf = next;	/* the one running configuration */
	log_info("reload: applied %s", d.live);
	notify_status(l->notify, "reloaded");
	/* sd_notify wants READY=1 again after RELOADING=1 */
	notify_ready(l->notify, "streaming");
	return 0;
}

const struct conf *loop_conf(const struct loop *l)
{
	return &l->conf;
}
