/*
 * gate.c - see gate.h.
 */
#include "gate.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../util/sat.h"
#include "log.h"

struct gate_cam {
	int64_t adj;		/* mapped = utime + adj */
	int have_jump;		/* the last frame was refused for its time */
	int64_t jump_utime, jump_mapped;
	float last[SKELETON_MAX_JOINTS][3];	/* where each joint was seen */
	int64_t last_t[SKELETON_MAX_JOINTS];	/* when (mapped), */
	uint8_t have_last[SKELETON_MAX_JOINTS];	/* if at all */
	struct gate_camera_stats st;
	int64_t since[GATE_NREASONS];	/* refused since the last log line */
};

struct gate {
	int ncameras;
	int64_t period, jump;
	int have_stream;
	int64_t stream_last;	/* newest mapped time accepted */
	int64_t stream_mono;	/* when it arrived, CLOCK_MONOTONIC µs */
	struct gate_cam cam[MOCAP_MAX_CAMERAS];
	int64_t next_log;	/* mono µs: the next line may be logged */
	int pending;		/* refusals not logged yet */
	char detail[200];	/* the first of them, in words */
	int64_t steps;		/* clock steps mapped */
	int64_t next_step_log;
};

static const char *const reason_names[GATE_NREASONS] = {
	"depth", "lateral", "bone", "speed", "skeleton", "time",
};

const char *gate_reason_name(int reason)
{
	if (reason < 0 || reason >= GATE_NREASONS)
		return "?";
	return reason_names[reason];
}

struct gate *gate_create(int ncameras, int64_t period_us)
{
	struct gate *g;

	if (ncameras < 1 || ncameras > MOCAP_MAX_CAMERAS || period_us <= 0)
		return NULL;
	g = calloc(1, sizeof(*g));
	if (!g)
		return NULL;
	g->ncameras = ncameras;
	g->period = period_us;
	g->jump = 4 * period_us > GATE_TIME_JUMP_US ? 4 * period_us
						   : GATE_TIME_JUMP_US;
	return g;
}

void gate_destroy(struct gate *g)
{
	free(g);
}

int gate_camera_stats(const struct gate *g, int camera,
		      struct gate_camera_stats *out)
{
	if (camera < 0 || camera >= g->ncameras)
		return -EINVAL;
	*out = g->cam[camera].st;
	return 0;
}

static void refuse(struct gate *g, int c, int reason, const char *fmt, ...)
	__attribute__((format(printf, 4, 5)));

static void refuse(struct gate *g, int c, int reason, const char *fmt, ...)
{
	g->cam[c].st.refused[reason]++;
	g->cam[c].since[reason]++;
	if (!g->pending++) {
		va_list ap;
		int n = snprintf(g->detail, sizeof(g->detail), "camera %d: ",
				 c);

		va_start(ap, fmt);
		vsnprintf(g->detail + n, sizeof(g->detail) - (size_t)n, fmt,
			  ap);
		va_end(ap);
	}
}

/* At most one line a second: the first refusal since the last line, in
 * words, and every camera's refusals since, by reason. */
static void maybe_log(struct gate *g, int64_t now_mono)
{
	char line[512];
	size_t n = 0;

	if (!g->pending || now_mono < g->next_log)
		return;
	line[0] = '\0';
	for (int c = 0; c < g->ncameras; c++) {
		struct gate_cam *k = &g->cam[c];
		int first = 1;

		for (int r = 0; r < GATE_NREASONS; r++) {
			if (!k->since[r])
				continue;
			if (first && n < sizeof(line))
				n += (size_t)snprintf(line + n, sizeof(line) - n,
						      "%scamera %d:",
						      n ? "; " : "", c);
			if (n < sizeof(line))
				n += (size_t)snprintf(line + n, sizeof(line) - n,
						      "%s %s %lld",
						      first ? "" : ",",
						      reason_names[r],
						      (long long)k->since[r]);
			first = 0;
			k->since[r] = 0;
		}
	}
	log_warnx("gate: refused %s (at most one line a second; refused "
		  "since the last line: %s)", g->detail, line);
	g->pending = 0;
	g->next_log = now_mono + GATE_LOG_PERIOD_US;
}

/* The frame's time onto the stream's: 0, or -ETIME refused. */
static int check_time(struct gate *g, int c, struct camera_frame *f,
		      int64_t now_mono)
{
	struct gate_cam *k = &g->cam[c];
	int64_t utime = f->utime;
	int64_t mapped = sat_add64(utime, k->adj);
	int64_t du = sat_sub64(mapped, g->stream_last);
	int64_t dm = sat_sub64(now_mono, g->stream_mono);

	if (dm < 0)
		dm = 0;
	if (!g->have_stream) {
		g->have_stream = 1;
		g->stream_last = mapped;
		g->stream_mono = now_mono;
	} else if (du < -g->jump || du > sat_add64(dm, g->jump)) {
		int64_t step = sat_sub64(utime, k->jump_utime);

		int64_t adj = sat_sub64(k->jump_mapped, k->jump_utime);

		/* a step the arithmetic cannot map (years before 1970...)
		 * is no clock step */
		if (!k->have_jump || step <= 0 || step > g->jump ||
		    adj == INT64_MAX || adj == INT64_MIN) {
			/* a corrupt stamp, or the first frame after a step:
			 * the next frame tells which */
			k->have_jump = 1;
			k->jump_utime = utime;
			k->jump_mapped = sat_add64(g->stream_last, g->period);
			refuse(g, c, GATE_TIME, "utime %lld is %.3f s from the "
			       "stream's time %lld, expected within %.3f s "
			       "(a corrupt time stamp or a clock step)",
			       (long long)utime,
			       (double)sat_sub64(mapped, g->stream_last) / 1e6,
			       (long long)g->stream_last,
			       (double)g->jump / 1e6);
			return -ETIME;
		}
		/* it continues from the refused one: the camera's clock
		 * stepped; its times are mapped onto the stream's */
		k->adj = adj;
		mapped = sat_add64(utime, k->adj);
		g->steps++;
		if (now_mono >= g->next_step_log) {
			log_warnx("gate: camera %d: its clock stepped by %.3f "
				  "s; its times are mapped onto the stream's "
				  "from now on (%lld steps so far, at most one "
				  "line a second)", c,
				  (double)sat_sub64(k->jump_utime,
						    g->stream_last) / 1e6,
				  (long long)g->steps);
			g->next_step_log = now_mono + GATE_LOG_PERIOD_US;
		}
	}
	k->have_jump = 0;
	if (mapped > g->stream_last) {
		g->stream_last = mapped;
		g->stream_mono = now_mono;
	}
	f->utime = mapped;
	return 0;
}

static void check_joints(struct gate *g, int c, struct camera_frame *f)
{
	struct gate_cam *k = &g->cam[c];
	struct skeleton *s = &f->skel;
	const struct skeleton_layout *lay = skeleton_layout_get(s->layout);
	uint8_t ok[SKELETON_MAX_JOINTS] = { 0 };
	int nb[SKELETON_MAX_JOINTS] = { 0 }, bad[SKELETON_MAX_JOINTS] = { 0 };
	int valid = 0, refused = 0;

	if (!lay)
		return;	/* layout 0: no skeleton */
	for (int j = 0; j < lay->njoints; j++) {
		struct joint_sample *js = &s->joint[j];
		const float *p = js->pos;
		float lat = GATE_LATERAL_SLOPE * p[2] + GATE_LATERAL_MARGIN_M;

		if (js->state == JOINT_NOT_TRACKED)
			continue;
		valid++;
		if (!(p[2] >= GATE_MIN_DEPTH_M && p[2] <= GATE_MAX_DEPTH_M)) {
			refuse(g, c, GATE_DEPTH, "%s at z = %.2f m, expected "
			       "%.1f..%.1f m (the sensor's working range)",
			       lay->joint_names[j], (double)p[2],
			       (double)GATE_MIN_DEPTH_M,
			       (double)GATE_MAX_DEPTH_M);
			continue;
		}
		if (!(fabsf(p[0]) <= lat && fabsf(p[1]) <= lat)) {
			refuse(g, c, GATE_LATERAL, "%s at x = %.2f, y = %.2f m, "
			       "expected within +-%.2f m at z = %.2f m",
			       lay->joint_names[j], (double)p[0], (double)p[1],
			       (double)lat, (double)p[2]);
			continue;
		}
		if (k->have_last[j] && f->utime > k->last_t[j] &&
		    f->utime - k->last_t[j] <= GATE_SPEED_WINDOW_US) {
			double dt = (double)(f->utime - k->last_t[j]) / 1e6;
			double dx = p[0] - k->last[j][0],
			       dy = p[1] - k->last[j][1],
			       dz = p[2] - k->last[j][2];
			double d = sqrt(dx * dx + dy * dy + dz * dz);
			double lim = GATE_MAX_SPEED_MPS * dt + GATE_SPEED_SLACK_M;

			if (d > lim) {
				refuse(g, c, GATE_SPEED, "%s moved %.2f m in "
				       "%.0f ms, expected at most %.2f m (%.0f "
				       "m/s)", lay->joint_names[j], d,
				       dt * 1e3, lim,
				       (double)GATE_MAX_SPEED_MPS);
				memcpy(k->last[j], p, sizeof(k->last[j]));
				k->last_t[j] = f->utime;
				continue;
			}
		}
		memcpy(k->last[j], p, sizeof(k->last[j]));
		k->last_t[j] = f->utime;
		k->have_last[j] = 1;
		ok[j] = 1;
	}
	for (int b = 0; b < lay->nbones; b++) {
		int pa = lay->bones[b].parent, ch = lay->bones[b].child;
		const float *p = s->joint[pa].pos, *q = s->joint[ch].pos;
		float dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];

		if (!ok[pa] || !ok[ch])
			continue;
		nb[pa]++;
		nb[ch]++;
		if (dx * dx + dy * dy + dz * dz >
		    GATE_MAX_BONE_M * GATE_MAX_BONE_M) {
			bad[pa]++;
			bad[ch]++;
		}
	}
	for (int j = 0; j < lay->njoints; j++) {
		if (ok[j] && 2 * bad[j] > nb[j]) {
			refuse(g, c, GATE_BONE, "%s: %d of its %d bones longer "
			       "than %.1f m", lay->joint_names[j], bad[j],
			       nb[j], (double)GATE_MAX_BONE_M);
			ok[j] = 0;
		}
		if (s->joint[j].state != JOINT_NOT_TRACKED && !ok[j]) {
			s->joint[j].state = JOINT_NOT_TRACKED;
			refused++;
		}
	}
	if (valid && 2 * refused > valid) {
		refuse(g, c, GATE_SKELETON, "skeleton dropped: %d of its %d "
		       "joints implausible", refused, valid);
		for (int j = 0; j < lay->njoints; j++)
			s->joint[j].state = JOINT_NOT_TRACKED;
	}
}

int gate_time(struct gate *g, struct camera_frame *f, int64_t now_mono)
{
	int c = f->camera, rc;

	if (c < 0 || c >= g->ncameras)
		return -EINVAL;
	rc = check_time(g, c, f, now_mono);
	maybe_log(g, now_mono);
	return rc;
}

void gate_joints(struct gate *g, struct camera_frame *f, int64_t now_mono)
{
	int c = f->camera;

	if (c < 0 || c >= g->ncameras)
		return;
	check_joints(g, c, f);
	g->cam[c].st.frames++;
	maybe_log(g, now_mono);
}

int gate_frame(struct gate *g, struct camera_frame *f, int64_t now_mono)
{
	int rc = gate_time(g, f, now_mono);

	if (rc == 0)
		gate_joints(g, f, now_mono);
	return rc;
}

int64_t gate_refused(const struct gate *g)
{
	int64_t n = 0;

	for (int c = 0; c < g->ncameras; c++)
		for (int r = 0; r < GATE_NREASONS; r++)
			n += g->cam[c].st.refused[r];
	return n;
}
