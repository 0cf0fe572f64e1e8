/*
 * conf.h - mocapd's configuration: one INI file (inih), then flags.
 *
 * conf_load() parses into a fresh struct and validates it as a whole; the
 * caller swaps it in only on success (that is how SIGHUP reloads, and how
 * --check-config works). Errors name the file, the line, the section and
 * key, the value found and what was expected, in `err`.
 *
 * Sections: [mocapd] (this module), [sim] (drivers/sim/sim.h),
 * [fusion] (fusion/fusion.h), [tracker] (enable here, the rest
 * tracker/tracker.h; the stage is daemon/tracking.h), [trigger] (a GPIO
 * line, daemon/trigger.h) and [recorder] (takes, daemon/recorder.h).
 * The shipped, commented default is etc/mocapd.conf.
 */
#ifndef MOCAP_CONF_H
#define MOCAP_CONF_H

#include <stddef.h>

#include "../drivers/sim/sim.h"
#include "../fusion/fusion.h"
#include "../tracker/tracker.h"
#include "cmdauth.h"

#define CONF_PATH_LEN 512
#define CONF_MAX_BYTES 65536	/* largest configuration file read */
#define CONF_DEFAULT_PATH "/etc/mocapd/mocapd.conf"
#define CONF_DEFAULT_URL "udpm://239.255.76.67:7667?ttl=0"

enum conf_role { ROLE_ALL = 0, ROLE_CAPTURE = 1, ROLE_FUSE = 2 };

/* [tracker] enable: where the built-in skeleton tracker runs. */
enum conf_tracker {
	CONF_TRACKER_NO = 0,	/* never */
	CONF_TRACKER_AUTO = 1,	/* on every frame that brings no skeleton
				   (layout 0: a depth-only camera) */
	CONF_TRACKER_YES = 2,	/* on every frame with depth, replacing the
				   sensor's skeleton */
};

struct conf {
	char path[CONF_PATH_LEN];	/* file it came from, "" for none */
	char source[CONF_PATH_LEN];	/* source URL: sim, sim:box, replay:F */
	char lcm_url[CONF_PATH_LEN];
	int role;			/* enum conf_role */
	unsigned capture_mask;		/* cameras this node handles (bit c) */
	char node[32];			/* capture node name: frames go out on
					   MOCAP_CAMERA/<node>; "" = plain */
	int layout;			/* 20 or 25 */
	int layout_given;		/* [mocapd] layout was set, not derived */
	int realtime;			/* pace the source at capture rate */
	double replay_speed;
	int log_level;			/* enum log_level */
	double duration_s;		/* stop after this long, 0 = never */
	double sync_deadline_ms;	/* a frameset waits at most this */
	int publish_camera;		/* publish MOCAP_CAMERA frames */
	int camera_images;		/* images in published/recorded frames */
	int publish_truth;		/* publish MOCAP_TRUTH when known */
	char calibration_file[CONF_PATH_LEN];	/* stored extrinsics, "" */
	char record_dir[CONF_PATH_LEN];	/* where takes go, "" = no recording */
	int record_at_start;		/* start a take at launch */
	/* MOCAP_TRIGGER requests must carry an HMAC under this key (issue
	 * 13, daemon/cmdauth.h); "" / !command_key.set: not required */
	char command_key_file[CONF_PATH_LEN];
	struct cmdauth_key command_key;
	/* [trigger]: a GPIO line (daemon/trigger.h); off unless configured */
	int trigger_enabled;
	char trigger_chip[CONF_PATH_LEN];
	char trigger_line[64];		/* name, or "" to use the offset */
	int trigger_offset;
	int trigger_active_low;
	int trigger_bias;		/* enum trigger_bias */
	int trigger_edge;		/* enum trigger_edge */
	int trigger_action;		/* enum trigger_action */
	int trigger_debounce_ms;
	char trigger_tally[64];		/* tally output line, "" = none */
	/* [recorder] (daemon/recorder.h) */
	int recorder_queue_mb;
	int recorder_fsync_ms;
	int recorder_lz4;		/* LZ4-compress images in takes */
	struct sim_options sim;
	struct fusion_config fusion;
	/* [tracker]: enable, then every tracker_config_set() key (its layout
	   is derived: [mocapd] layout) */
	int tracker_enable;		/* enum conf_tracker */
	struct tracker_config tracker;
};

/* Fill *c with the built-in defaults. Never fails. */
void conf_default(struct conf *c);

/*
 * Load path into *c (which conf_load fills from the defaults first).
 * The file must be a regular file (a directory, FIFO or device is refused
 * before a byte is read; nothing here blocks), of at most CONF_MAX_BYTES,
 * and UTF-8 text without control bytes other than tab and line ends.
 * Whatever a message echoes from the file or its name is escaped
 * (util/text.h). Returns 0, or -EINVAL / -ENOENT / -ENOMEM with the
 * message in err.
 */
int conf_load(struct conf *c, const char *path, char *err, size_t errlen);

/*
 * Parse INI text as if it came from a file called `name` (tests, fuzzing).
 * Same contract as conf_load (the text is checked as UTF-8 the same way).
 */
int conf_parse_string(struct conf *c, const char *name, const char *text,
		      char *err, size_t errlen);

/* Validate the whole configuration (after flags were applied). */
int conf_check(const struct conf *c, char *err, size_t errlen);

/*
 * What a reload would change: the keys whose values differ between the
 * running configuration and the next, as "[section] key" lists, split by
 * what applying them takes. Live on SIGHUP (daemon/loop.c applies them):
 *   [mocapd] log_level duration sync_deadline_ms publish_camera
 *            publish_truth capture_cameras node record_dir
 *   [trigger] every key (the line is reopened)
 *   [recorder] queue_mb fsync_ms (the recorder is reopened between takes)
 *   [fusion] the selection and scoring parameters (fusion_config_diff())
 *   [tracker] max_points iterations learn_s use_colour min_region_px
 *            (the trackers are made anew with them: each forgets its
 *            room and person and acquires again)
 * A restart (they size or open what was allocated at start):
 *   [mocapd] source lcm_url role layout realtime replay_speed
 *            camera_images calibration_file record_at_start
 *            command_key_file
 *   [recorder] compress; [sim] every key (the source's settings);
 *   [tracker] enable (which cameras have a tracker), work_width and
 *            max_range (they size the tracker's buffers);
 *   [fusion] face_detection cascade_dir face_lookahead smooth_lookahead
 *            learn_frames ideal_bones calibration reference_camera
 *            calib_min_score (and the derived ncameras, layout).
 * Never fails; lists that do not fit end in "...".
 */
#define CONF_DIFF_LEN 768
struct conf_diff {
	int nlive, nrestart;
	char live[CONF_DIFF_LEN];
	char restart[CONF_DIFF_LEN];
};
void conf_diff(const struct conf *running, const struct conf *next,
	       struct conf_diff *out);

#endif /* MOCAP_CONF_H */
