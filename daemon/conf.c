/*
 * conf.c - see conf.h.
 *
 * inih gives no line numbers unless built with INI_HANDLER_LINENO, which
 * Debian's is not: we feed it through ini_parse_stream() with a reader that
 * counts lines, so every error can name its line.
 *
 * The file is input like any other: it must be a regular file (open with
 * O_NONBLOCK, so a FIFO cannot hang us, then fstat before reading a byte:
 * a directory, FIFO or device is refused), at most CONF_MAX_BYTES, and
 * UTF-8 text (util/text.h); it is read whole, checked, then parsed. What
 * an error message echoes from it is escaped.
 */
#include "conf.h"

#include <ctype.h>
#include <errno.h>
#include <fcntl.h>
#include <ini.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../drivers/source.h"
#include "../util/num.h"
#include "../util/text.h"
#include "cmdauth.h"
#include "log.h"
#include "trigger.h"

struct parse {
	struct conf *c;
	const char *name;
	int line;
	int failed;
	int layout_set;		/* [mocapd] layout was given */
	char *err;
	size_t errlen;
	/* reader state */
	const char *text;
};

static void set_err(struct parse *p, const char *section, const char *key,
		    const char *value, const char *fmt, ...)
	__attribute__((format(printf, 5, 6)));

static void set_err(struct parse *p, const char *section, const char *key,
		    const char *value, const char *fmt, ...)
{
	char what[256], ewhat[320], name[CONF_PATH_LEN + 64], sec[96], k[96],
		v[256];
	va_list ap;

	if (p->failed)
		return;
	p->failed = 1;
	va_start(ap, fmt);
	vsnprintf(what, sizeof(what), fmt, ap);
	va_end(ap);
	snprintf(p->err, p->errlen, "%s:%d: [%s] %s = '%s': %s",
		 text_escape(p->name, name, sizeof(name)), p->line,
		 text_escape(section, sec, sizeof(sec)),
		 text_escape(key, k, sizeof(k)), text_escape(value, v, sizeof(v)),
		 text_escape(what, ewhat, sizeof(ewhat)));
}

/* Numbers and booleans: util/num.h, the one parser. */
static int parse_int(const char *v, long lo, long hi, long *out)
{
	int64_t n;

	if (num_int(v, lo, hi, &n) < 0)
		return -EINVAL;
	*out = (long)n;
	return 0;
}

static int parse_double(const char *v, double lo, double hi, double *out)
{
	return num_double(v, lo, hi, out) < 0 ? -EINVAL : 0;
}

static int parse_bool(const char *v, int *out)
{
	return num_bool(v, out) < 0 ? -EINVAL : 0;
}

static int copy_str(char *dst, size_t cap, const char *v)
{
	if (strlen(v) >= cap)
		return -EINVAL;
	memcpy(dst, v, strlen(v) + 1);
	return 0;
}

/* One key of [mocapd]. */
static void main_key(struct parse *p, const char *k, const char *v)
{
	struct conf *c = p->c;
	long n;
	double d;
	char msg[64];

	if (!strcmp(k, "source")) {
		if (copy_str(c->source, sizeof(c->source), v) < 0 ||
		    !source_known(v))
			set_err(p, "mocapd", k, v, "expected %s",
				SOURCE_SCHEMES);
	} else if (!strcmp(k, "lcm_url")) {
		if (copy_str(c->lcm_url, sizeof(c->lcm_url), v) < 0 ||
		    !strstr(v, "://"))
			set_err(p, "mocapd", k, v, "expected an LCM URL such "
				"as udpm://239.255.76.67:7667?ttl=0");
	} else if (!strcmp(k, "role")) {
		if (!strcmp(v, "all"))
			c->role = ROLE_ALL;
		else if (!strcmp(v, "capture"))
			c->role = ROLE_CAPTURE;
		else if (!strcmp(v, "fuse"))
			c->role = ROLE_FUSE;
		else
			set_err(p, "mocapd", k, v,
				"expected all, capture or fuse");
	} else if (!strcmp(k, "capture_cameras")) {
		unsigned mask = 0;
		char buf[128], *tok, *save;

		if (copy_str(buf, sizeof(buf), v) < 0)
			buf[0] = '\0';
		for (tok = strtok_r(buf, ", ", &save); tok;
		     tok = strtok_r(NULL, ", ", &save)) {
			if (parse_int(tok, 0, MOCAP_MAX_CAMERAS - 1, &n) < 0) {
				mask = 0;
				break;
			}
			mask |= 1u << n;
		}
		if (!mask)
			set_err(p, "mocapd", k, v, "expected camera ids 0..%d, "
				"comma-separated", MOCAP_MAX_CAMERAS - 1);
		else
			c->capture_mask = mask;
	} else if (!strcmp(k, "node")) {
		size_t len = strlen(v);
		int ok = len > 0 && len < sizeof(c->node);

		for (size_t i = 0; ok && i < len; i++)
			ok = isalnum((unsigned char)v[i]) || v[i] == '_' ||
			     v[i] == '-';
		if (!ok)
			set_err(p, "mocapd", k, v, "expected a node name of 1..%zu "
				"letters, digits, '_' or '-'",
				sizeof(c->node) - 1);
		else
			copy_str(c->node, sizeof(c->node), v);
	} else if (!strcmp(k, "layout")) {
		if (parse_int(v, 20, 25, &n) < 0 || (n != 20 && n != 25))
			set_err(p, "mocapd", k, v, "expected 20 (Kinect v1) or "
				"25 (Kinect v2)");
		else
			c->layout = (int)n;
		p->layout_set = 1;
	} else if (!strcmp(k, "realtime")) {
		if (parse_bool(v, &c->realtime) < 0)
			set_err(p, "mocapd", k, v, "expected yes or no");
	} else if (!strcmp(k, "replay_speed")) {
		if (parse_double(v, 0.01, 100.0, &c->replay_speed) < 0)
			set_err(p, "mocapd", k, v,
				"expected a number between 0.01 and 100");
	} else if (!strcmp(k, "log_level")) {
		if (log_level_parse(v, &c->log_level) < 0)
			set_err(p, "mocapd", k, v,
				"expected err, warning, info or debug");
	} else if (!strcmp(k, "duration")) {
		if (parse_double(v, 0.0, 1e9, &c->duration_s) < 0)
			set_err(p, "mocapd", k, v,
				"expected seconds >= 0 (0 = run until stopped)");
	} else if (!strcmp(k, "sync_deadline_ms")) {
		if (parse_double(v, 1.0, 1000.0, &d) < 0)
			set_err(p, "mocapd", k, v, "expected milliseconds "
				"between 1 and 1000");
		else
			c->sync_deadline_ms = d;
	} else if (!strcmp(k, "publish_camera")) {
		if (parse_bool(v, &c->publish_camera) < 0)
			set_err(p, "mocapd", k, v, "expected yes or no");
	} else if (!strcmp(k, "camera_images")) {
		if (parse_bool(v, &c->camera_images) < 0)
			set_err(p, "mocapd", k, v, "expected yes or no");
	} else if (!strcmp(k, "publish_truth")) {
		if (parse_bool(v, &c->publish_truth) < 0)
			set_err(p, "mocapd", k, v, "expected yes or no");
	} else if (!strcmp(k, "calibration_file")) {
		if (copy_str(c->calibration_file, sizeof(c->calibration_file),
			     v) < 0)
			set_err(p, "mocapd", k, v, "expected a path shorter "
				"than %d bytes", CONF_PATH_LEN);
	} else if (!strcmp(k, "record_dir")) {
		if (copy_str(c->record_dir, sizeof(c->record_dir), v) < 0)
			set_err(p, "mocapd", k, v, "expected a path shorter "
				"than %d bytes", CONF_PATH_LEN);
	} else if (!strcmp(k, "record_at_start")) {
		if (parse_bool(v, &c->record_at_start) < 0)
			set_err(p, "mocapd", k, v, "expected yes or no");
	} else if (!strcmp(k, "command_key_file")) {
		char why[CONF_PATH_LEN + 200];

		if (copy_str(c->command_key_file, sizeof(c->command_key_file),
			     v) < 0)
			set_err(p, "mocapd", k, v, "expected a path shorter "
				"than %d bytes", CONF_PATH_LEN);
		else if (!v[0])
			c->command_key.set = 0;
		else if (cmdauth_key_load(v, &c->command_key, why,
					  sizeof(why)) < 0)
			set_err(p, "mocapd", k, v, "%s", why);
	} else {
		snprintf(msg, sizeof(msg), "unknown key in [mocapd]");
		set_err(p, "mocapd", k, v, "%s", msg);
	}
}

/* Whether a GPIO line name is a number (an offset). */
static int is_offset(const char *v, long *n)
{
	return parse_int(v, 0, 1023, n) == 0;
}

/* One key of [trigger]. */
static void trigger_key(struct parse *p, const char *k, const char *v)
{
	struct conf *c = p->c;
	long n;

	c->trigger_enabled = 1;
	if (!strcmp(k, "chip")) {
		if (copy_str(c->trigger_chip, sizeof(c->trigger_chip), v) < 0
		    || !*v)
			set_err(p, "trigger", k, v, "expected a chip name, path, "
				"label or number, or fifo:/path");
	} else if (!strcmp(k, "line")) {
		if (is_offset(v, &n)) {
			c->trigger_offset = (int)n;
			c->trigger_line[0] = '\0';
		} else if (copy_str(c->trigger_line, sizeof(c->trigger_line),
				    v) < 0 || !*v) {
			set_err(p, "trigger", k, v, "expected a line offset "
				"0..1023 or a line name");
		}
	} else if (!strcmp(k, "active_low")) {
		if (parse_bool(v, &c->trigger_active_low) < 0)
			set_err(p, "trigger", k, v, "expected yes or no");
	} else if (!strcmp(k, "bias")) {
		if (trigger_parse_bias(v, &c->trigger_bias) < 0)
			set_err(p, "trigger", k, v, "expected as-is, disable, "
				"pull-up or pull-down");
	} else if (!strcmp(k, "edge")) {
		if (trigger_parse_edge(v, &c->trigger_edge) < 0)
			set_err(p, "trigger", k, v,
				"expected rising, falling or both");
	} else if (!strcmp(k, "action")) {
		if (trigger_parse_action(v, &c->trigger_action) < 0 ||
		    c->trigger_action == TRIGGER_ACTION_NONE)
			set_err(p, "trigger", k, v,
				"expected start, stop or toggle");
	} else if (!strcmp(k, "debounce_ms")) {
		if (parse_int(v, 0, 1000, &n) < 0)
			set_err(p, "trigger", k, v, "expected milliseconds "
				"between 0 and 1000");
		else
			c->trigger_debounce_ms = (int)n;
	} else if (!strcmp(k, "tally_line")) {
		if (copy_str(c->trigger_tally, sizeof(c->trigger_tally), v) < 0)
			set_err(p, "trigger", k, v, "expected a line offset or "
				"name");
	} else {
		set_err(p, "trigger", k, v, "unknown key in [trigger]");
	}
}

/* One key of [recorder]. */
static void recorder_key(struct parse *p, const char *k, const char *v)
{
	struct conf *c = p->c;
	long n;

	if (!strcmp(k, "queue_mb")) {
		if (parse_int(v, 1, 4096, &n) < 0)
			set_err(p, "recorder", k, v, "expected MiB between 1 "
				"and 4096");
		else
			c->recorder_queue_mb = (int)n;
	} else if (!strcmp(k, "fsync_ms")) {
		if (parse_int(v, 10, 60000, &n) < 0)
			set_err(p, "recorder", k, v, "expected milliseconds "
				"between 10 and 60000");
		else
			c->recorder_fsync_ms = (int)n;
	} else if (!strcmp(k, "compress")) {
		if (!strcmp(v, "lz4"))
			c->recorder_lz4 = 1;
		else if (!strcmp(v, "none"))
			c->recorder_lz4 = 0;
		else
			set_err(p, "recorder", k, v, "expected lz4 or none");
	} else {
		set_err(p, "recorder", k, v, "unknown key in [recorder]");
	}
}

/*
 * One key of [tracker]: enable here, every other key is the tracker's
 * (tracker_config_set()). Its numbers and booleans are read by util/num.h
 * first, the house's one syntax (decimal or 0x hex, never octal, blanks
 * around, finite; yes/no/on/off/true/false), and handed to the tracker in
 * a form its own parser reads the same way; the tracker checks the range.
 */
static void tracker_key(struct parse *p, const char *k, const char *v)
{
	struct conf *c = p->c;
	char why[192] = "", canon[64];
	const char *val = v;
	int64_t n;
	double d;
	int b, rc;

	if (!strcmp(k, "enable")) {
		if (!strcmp(v, "auto"))
			c->tracker_enable = CONF_TRACKER_AUTO;
		else if (num_bool(v, &b) == 0)
			c->tracker_enable = b ? CONF_TRACKER_YES
					      : CONF_TRACKER_NO;
		else
			set_err(p, "tracker", k, v, "expected auto (on cameras "
				"whose frames bring no skeleton), yes (on every "
				"camera, replacing its sensor's skeleton) or no");
		return;
	}
	if (num_int(v, INT32_MIN, INT32_MAX, &n) == 0) {
		snprintf(canon, sizeof(canon), "%lld", (long long)n);
		val = canon;
	} else if (num_double(v, -1e300, 1e300, &d) == 0) {
		snprintf(canon, sizeof(canon), "%.17g", d);
		val = canon;
	} else if (num_bool(v, &b) == 0) {
		val = b ? "yes" : "no";
	}
	rc = tracker_config_set(&c->tracker, k, val, why, sizeof(why));
	if (rc == -ENOENT)
		set_err(p, "tracker", k, v, "unknown key in [tracker], expected "
			"enable, work_width, max_points, iterations, max_range, "
			"learn_s, use_colour or min_region_px");
	else if (rc < 0)
		set_err(p, "tracker", k, v, "expected %s", why);
}

static int handler(void *user, const char *section, const char *key,
		   const char *value)
{
	struct parse *p = user;
	char why[192] = "";
	int rc;

	if (p->failed)
		return 0;
	if (!strcmp(section, "mocapd")) {
		main_key(p, key, value);
	} else if (!strcmp(section, "sim")) {
		rc = sim_options_set(&p->c->sim, key, value, why, sizeof(why));
		if (rc == -ENOENT)
			set_err(p, section, key, value, "unknown key in [sim]");
		else if (rc < 0)
			set_err(p, section, key, value, "expected %s", why);
	} else if (!strcmp(section, "fusion")) {
		rc = fusion_config_set(&p->c->fusion, key, value, why,
				       sizeof(why));
		if (rc == -ENOENT)
			set_err(p, section, key, value,
				"unknown key in [fusion]");
		else if (rc < 0)
			set_err(p, section, key, value, "expected %s", why);
	} else if (!strcmp(section, "tracker")) {
		tracker_key(p, key, value);
	} else if (!strcmp(section, "trigger")) {
		trigger_key(p, key, value);
	} else if (!strcmp(section, "recorder")) {
		recorder_key(p, key, value);
	} else {
		set_err(p, section, key, value, "unknown section [%s], "
			"expected mocapd, sim, fusion, tracker, trigger or "
			"recorder", section);
	}
	return p->failed ? 0 : 1;
}

/* ini_reader over the text, counting lines. */
static char *reader(char *str, int num, void *stream)
{
	struct parse *p = stream;
	char *r = NULL;

	if (p->text && *p->text) {
		const char *nl = strchr(p->text, '\n');
		size_t n = nl ? (size_t)(nl - p->text) + 1 : strlen(p->text);

		if (n > (size_t)num - 1)
			n = (size_t)num - 1;
		memcpy(str, p->text, n);
		str[n] = '\0';
		p->text += n;
		r = str;
	}
	if (r)
		p->line++;
	return r;
}

void conf_default(struct conf *c)
{
	memset(c, 0, sizeof(*c));
	snprintf(c->source, sizeof(c->source), "sim");
	snprintf(c->lcm_url, sizeof(c->lcm_url), "%s", CONF_DEFAULT_URL);
	c->role = ROLE_ALL;
	c->capture_mask = (1u << MOCAP_MAX_CAMERAS) - 1;
	c->layout = SKELETON_LAYOUT_V1;
	c->realtime = 1;
	c->replay_speed = 1.0;
	c->log_level = LOG_LEVEL_INFO;
	c->sync_deadline_ms = 50.0;
	c->publish_truth = 1;
	snprintf(c->trigger_chip, sizeof(c->trigger_chip), "gpiochip0");
	c->trigger_edge = TRIGGER_EDGE_RISING;
	c->trigger_action = TRIGGER_ACTION_TOGGLE;
	c->trigger_debounce_ms = 20;
	c->recorder_queue_mb = 64;
	c->recorder_fsync_ms = 1000;
	c->recorder_lz4 = 1;
	sim_options_default(&c->sim);
	fusion_config_default(&c->fusion, c->sim.ncameras, c->layout);
	c->tracker_enable = CONF_TRACKER_AUTO;
	tracker_config_default(&c->tracker, c->layout);
}

/* The text is UTF-8 without control bytes (but tab and line ends). */
static int check_text(struct parse *p, size_t len)
{
	char name[CONF_PATH_LEN + 64];
	size_t bad, col = 0;
	int line = 1;

	if (text_utf8_check(p->text, len, &bad) == 0)
		return 0;
	for (size_t i = 0; i < bad; i++) {
		col++;
		if (p->text[i] == '\n') {
			line++;
			col = 0;
		}
	}
	snprintf(p->err, p->errlen, "%s:%d: byte %zu of the line is 0x%02x, "
		 "expected UTF-8 text without control bytes (is this a "
		 "configuration file?)", text_escape(p->name, name,
						     sizeof(name)),
		 line, col + 1, (unsigned char)p->text[bad]);
	return -EINVAL;
}

static int run(struct parse *p, struct conf *c, size_t len)
{
	char name[CONF_PATH_LEN + 64];
	int rc;

	conf_default(c);
	snprintf(c->path, sizeof(c->path), "%s", p->name);
	if (check_text(p, len) < 0)
		return -EINVAL;
	text_escape(p->name, name, sizeof(name));
	rc = ini_parse_stream(reader, p, handler, p);
	if (p->failed)
		return -EINVAL;
	if (rc != 0) {
		/* inih reports the first line it could not parse. */
		snprintf(p->err, p->errlen, "%s:%d: not an INI line, expected "
			 "[section] or key = value", name, rc > 0 ? rc :
			 p->line);
		return -EINVAL;
	}
	/* [mocapd] layout is the rig's; [sim] layout alone sets it too. */
	c->layout_given = p->layout_set;
	if (!p->layout_set)
		c->layout = c->sim.layout;
	if (c->sim.layout != c->layout) {
		snprintf(p->err, p->errlen, "%s: [sim] layout = %d but [mocapd] "
			 "layout = %d: expected the same joint layout",
			 name, c->sim.layout, c->layout);
		return -EINVAL;
	}
	c->fusion.layout = c->layout;
	c->fusion.ncameras = c->sim.ncameras;
	c->tracker.layout = c->layout;	/* it reports the rig's layout */
	return conf_check(c, p->err, p->errlen);
}

/* What a file that is not a regular file is, for the message. */
static const char *file_kind(mode_t m)
{
	if (S_ISDIR(m))
		return "a directory";
	if (S_ISFIFO(m))
		return "a FIFO";
	if (S_ISCHR(m))
		return "a character device";
	if (S_ISBLK(m))
		return "a block device";
	if (S_ISSOCK(m))
		return "a socket";
	return "not a regular file";
}

/*
 * Read a regular file of at most CONF_MAX_BYTES into a new NUL-terminated
 * buffer (*out, freed by the caller) without ever blocking on it.
 */
static int read_file(const char *path, char **out, size_t *len, char *err,
		     size_t errlen)
{
	char name[CONF_PATH_LEN + 64];
	struct stat st;
	char *buf = NULL;
	size_t n = 0;
	int fd, e;

	text_escape(path, name, sizeof(name));
	fd = open(path, O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
	if (fd < 0) {
		e = errno;
		snprintf(err, errlen, "%s: cannot open: %s", name, strerror(e));
		return e == ENOENT ? -ENOENT : -EINVAL;
	}
	if (fstat(fd, &st) < 0) {
		e = errno;
		snprintf(err, errlen, "%s: cannot stat: %s", name, strerror(e));
		close(fd);
		return -EINVAL;
	}
	if (!S_ISREG(st.st_mode)) {
		snprintf(err, errlen, "%s: is %s, expected a configuration file "
			 "(a regular file)", name, file_kind(st.st_mode));
		close(fd);
		return -EINVAL;
	}
	if (st.st_size > CONF_MAX_BYTES) {
		snprintf(err, errlen, "%s: %lld bytes, expected a configuration "
			 "file of at most %d bytes", name,
			 (long long)st.st_size, CONF_MAX_BYTES);
		close(fd);
		return -EINVAL;
	}
	buf = malloc(CONF_MAX_BYTES + 1);
	if (!buf) {
		snprintf(err, errlen, "%s: out of memory", name);
		close(fd);
		return -ENOMEM;
	}
	/* st_size can lie (procfs) or grow: read at most one byte more */
	for (;;) {
		ssize_t r = read(fd, buf + n, CONF_MAX_BYTES + 1 - n);

		if (r < 0 && errno == EINTR)
			continue;
		if (r < 0) {
			e = errno;
			snprintf(err, errlen, "%s: cannot read: %s", name,
				 strerror(e));
			free(buf);
			close(fd);
			return -EINVAL;
		}
		if (r == 0)
			break;
		n += (size_t)r;
		if (n > CONF_MAX_BYTES) {
			snprintf(err, errlen, "%s: more than %d bytes, expected "
				 "a configuration file of at most %d bytes",
				 name, CONF_MAX_BYTES, CONF_MAX_BYTES);
			free(buf);
			close(fd);
			return -EINVAL;
		}
	}
	close(fd);
	buf[n] = '\0';
	*out = buf;
	*len = n;
	return 0;
}

int conf_load(struct conf *c, const char *path, char *err, size_t errlen)
{
	struct parse p = { .c = c, .name = path, .err = err,
			   .errlen = errlen };
	char *buf;
	size_t len;
	int rc;

	rc = read_file(path, &buf, &len, err, errlen);
	if (rc < 0)
		return rc;
	p.text = buf;
	rc = run(&p, c, len);
	free(buf);
	return rc;
}

int conf_parse_string(struct conf *c, const char *name, const char *text,
		      char *err, size_t errlen)
{
	struct parse p = { .c = c, .name = name, .err = err,
			   .errlen = errlen, .text = text };

	return run(&p, c, strlen(text));
}

int conf_check(const struct conf *c, char *err, size_t errlen)
{
	char why[192] = "", file[CONF_PATH_LEN + 64], v[CONF_PATH_LEN + 64];

	text_escape(c->path[0] ? c->path : "(defaults)", file, sizeof(file));
	if (!source_known(c->source)) {
		snprintf(err, errlen, "%s: [mocapd] source = '%s': expected "
			 "%s", file, text_escape(c->source, v, sizeof(v)),
			 SOURCE_SCHEMES);
		return -EINVAL;
	}
	if (sim_options_check(&c->sim, why, sizeof(why)) < 0) {
		snprintf(err, errlen, "%s: [sim]: expected %s", file, why);
		return -EINVAL;
	}
	if (fusion_config_check(&c->fusion, why, sizeof(why)) < 0) {
		snprintf(err, errlen, "%s: [fusion] %s", file, why);
		return -EINVAL;
	}
	if (c->tracker_enable < CONF_TRACKER_NO ||
	    c->tracker_enable > CONF_TRACKER_YES) {
		snprintf(err, errlen, "%s: [tracker] enable = %d: expected "
			 "auto, yes or no", file, c->tracker_enable);
		return -EINVAL;
	}
	if (tracker_config_check(&c->tracker, why, sizeof(why)) < 0) {
		snprintf(err, errlen, "%s: [tracker]: expected %s", file, why);
		return -EINVAL;
	}
	if (c->record_at_start && !c->record_dir[0]) {
		snprintf(err, errlen, "%s: [mocapd] record_at_start = yes: "
			 "expected record_dir to be set too", file);
		return -EINVAL;
	}
	return 0;
}

/* Append "[sec] key" to one of the diff's lists. */
static void diff_add(struct conf_diff *d, int restart, const char *sec,
		     const char *key)
{
	char *list = restart ? d->restart : d->live;
	int *n = restart ? &d->nrestart : &d->nlive;
	size_t used = strlen(list);

	if (used + 3 >= CONF_DIFF_LEN)
		return;
	if (used + strlen(sec) + strlen(key) + 6 >= CONF_DIFF_LEN - 4) {
		if (!strstr(list, "..."))
			snprintf(list + used, CONF_DIFF_LEN - used, ", ...");
		(*n)++;
		return;
	}
	snprintf(list + used, CONF_DIFF_LEN - used, "%s[%s] %s",
		 used ? ", " : "", sec, key);
	(*n)++;
}

#define DIFF_NUM(sec, key, field, restart)                                   \
	do {                                                                 \
		if (memcmp(&a->field, &b->field, sizeof(a->field)))          \
			diff_add(d, restart, sec, key);                      \
	} while (0)
#define DIFF_STR(sec, key, field, restart)                                   \
	do {                                                                 \
		if (strcmp(a->field, b->field))                              \
			diff_add(d, restart, sec, key);                      \
	} while (0)

/* [sim]: every key is the source's, applied by opening it: a restart. */
static void diff_sim(const struct sim_options *a, const struct sim_options *b,
		     struct conf_diff *d)
{
	int before = d->nrestart;

	DIFF_STR("sim", "scenario", scenario, 1);
	DIFF_NUM("sim", "seed", seed, 1);
	DIFF_NUM("sim", "cameras", ncameras, 1);
	DIFF_NUM("sim", "width", width, 1);
	DIFF_NUM("sim", "height", height, 1);
	DIFF_NUM("sim", "layout", layout, 1);
	DIFF_NUM("sim", "fps", fps, 1);
	DIFF_NUM("sim", "frames", frames, 1);
	DIFF_NUM("sim", "speed", speed, 1);
	DIFF_NUM("sim", "actor_height_m", actor_height_m, 1);
	DIFF_NUM("sim", "arm_ratio", arm_ratio, 1);
	DIFF_NUM("sim", "leg_ratio", leg_ratio, 1);
	DIFF_NUM("sim", "rig_radius_m", rig_radius_m, 1);
	DIFF_NUM("sim", "camera_height_m", camera_height_m, 1);
	DIFF_NUM("sim", "camera_azimuths", camera_azimuth_deg, 1);
	DIFF_NUM("sim", "handheld_camera", handheld_camera, 1);
	DIFF_NUM("sim", "jitter_m", jitter_m, 1);
	DIFF_NUM("sim", "drop_rate", drop_rate, 1);
	DIFF_NUM("sim", "clock_offsets_us", clock_offset_us, 1);
	DIFF_NUM("sim", "failure_rate", failure_rate, 1);
	DIFF_NUM("sim", "depth_noise", depth_noise, 1);
	DIFF_NUM("sim", "ir_holes", ir_holes, 1);
	DIFF_NUM("sim", "render_depth", render_depth, 1);
	DIFF_NUM("sim", "render_colour", render_colour, 1);
	DIFF_NUM("sim", "start_utime", start_utime, 1);
	DIFF_STR("sim", "face_image", face_image, 1);
	DIFF_NUM("sim", "walk_radius_m", walk_radius_m, 1);
	DIFF_NUM("sim", "facing_deg", facing_deg, 1);
	DIFF_NUM("sim", "view_noise", view_noise, 1);
	DIFF_NUM("sim", "sample_offsets_us", sample_offset_us, 1);
	DIFF_NUM("sim", "sample_jitter_us", sample_jitter_us, 1);
	DIFF_NUM("sim", "noise_corr_s", noise_corr_s, 1);
	DIFF_NUM("sim", "noise_limb_corr", noise_limb_corr, 1);
	DIFF_NUM("sim", "view_bias_m", view_bias_m, 1);
	DIFF_NUM("sim", "swap_rate", swap_rate, 1);
	/* a key added to struct sim_options since: still a restart */
	if (d->nrestart == before) {
		struct sim_options x = *a, y = *b;

		memset(x.scenario, 0, sizeof(x.scenario));
		memset(y.scenario, 0, sizeof(y.scenario));
		memset(x.face_image, 0, sizeof(x.face_image));
		memset(y.face_image, 0, sizeof(y.face_image));
		if (memcmp(&x, &y, sizeof(x)))
			diff_add(d, 1, "sim", "(a key)");
	}
}

/*
 * [tracker]: enable decides which cameras get a tracker at start, and
 * work_width and max_range size its buffers (the working image, the plan
 * view of the room): a restart. The others are read per frame, but only
 * at tracker_create(): live, by making the trackers anew (loop_reload()).
 */
static void diff_tracker(const struct conf *a, const struct conf *b,
			 struct conf_diff *d)
{
	const struct tracker_config *x = &a->tracker, *y = &b->tracker;
	struct tracker_config xs = *x, ys = *y;
	int before = d->nlive + d->nrestart;

	DIFF_NUM("tracker", "enable", tracker_enable, 1);
	DIFF_NUM("tracker", "work_width", tracker.work_width, 1);
	DIFF_NUM("tracker", "max_range", tracker.max_range_m, 1);
	DIFF_NUM("tracker", "max_points", tracker.max_points, 0);
	DIFF_NUM("tracker", "iterations", tracker.iterations, 0);
	DIFF_NUM("tracker", "learn_s", tracker.learn_s, 0);
	DIFF_NUM("tracker", "use_colour", tracker.use_colour, 0);
	DIFF_NUM("tracker", "min_region_px", tracker.min_region_px, 0);
	/* a key added to struct tracker_config since: a restart until it is
	 * named here (layout is [mocapd] layout's, named there) */
	xs.layout = ys.layout = 0;
	if (d->nlive + d->nrestart == before && memcmp(&xs, &ys, sizeof(xs)))
		diff_add(d, 1, "tracker", "(a key)");
}

void conf_diff(const struct conf *a, const struct conf *b,
	       struct conf_diff *d)
{
	char live[CONF_DIFF_LEN], restart[CONF_DIFF_LEN], *save;
	struct fusion_config fa, fb;

	memset(d, 0, sizeof(*d));
	DIFF_STR("mocapd", "source", source, 1);
	DIFF_STR("mocapd", "lcm_url", lcm_url, 1);
	DIFF_NUM("mocapd", "role", role, 1);
	DIFF_NUM("mocapd", "capture_cameras", capture_mask, 0);
	DIFF_STR("mocapd", "node", node, 0);
	DIFF_NUM("mocapd", "layout", layout, 1);
	DIFF_NUM("mocapd", "realtime", realtime, 1);
	DIFF_NUM("mocapd", "replay_speed", replay_speed, 1);
	DIFF_NUM("mocapd", "log_level", log_level, 0);
	DIFF_NUM("mocapd", "duration", duration_s, 0);
	DIFF_NUM("mocapd", "sync_deadline_ms", sync_deadline_ms, 0);
	DIFF_NUM("mocapd", "publish_camera", publish_camera, 0);
	DIFF_NUM("mocapd", "camera_images", camera_images, 1);
	DIFF_NUM("mocapd", "publish_truth", publish_truth, 0);
	DIFF_STR("mocapd", "calibration_file", calibration_file, 1);
	DIFF_STR("mocapd", "record_dir", record_dir, 0);
	DIFF_NUM("mocapd", "record_at_start", record_at_start, 1);
	DIFF_STR("mocapd", "command_key_file", command_key_file, 1);
	if (a->trigger_enabled != b->trigger_enabled)
		diff_add(d, 0, "trigger", "(the section)");
	DIFF_STR("trigger", "chip", trigger_chip, 0);
	DIFF_STR("trigger", "line", trigger_line, 0);
	DIFF_NUM("trigger", "line", trigger_offset, 0);
	DIFF_NUM("trigger", "active_low", trigger_active_low, 0);
	DIFF_NUM("trigger", "bias", trigger_bias, 0);
	DIFF_NUM("trigger", "edge", trigger_edge, 0);
	DIFF_NUM("trigger", "action", trigger_action, 0);
	DIFF_NUM("trigger", "debounce_ms", trigger_debounce_ms, 0);
	DIFF_STR("trigger", "tally_line", trigger_tally, 0);
	DIFF_NUM("recorder", "queue_mb", recorder_queue_mb, 0);
	DIFF_NUM("recorder", "fsync_ms", recorder_fsync_ms, 0);
	DIFF_NUM("recorder", "compress", recorder_lz4, 1);
	diff_sim(&a->sim, &b->sim, d);
	diff_tracker(a, b, d);
	/* fusion's ncameras and layout are derived ([sim], [mocapd] layout,
	 * or the source's rig), named where they come from */
	fa = a->fusion;
	fb = b->fusion;
	fb.ncameras = fa.ncameras;
	fb.layout = fa.layout;
	if (fusion_config_diff(&fa, &fb, live, sizeof(live), restart,
			       sizeof(restart)) > 0) {
		for (char *k = strtok_r(live, ", ", &save); k;
		     k = strtok_r(NULL, ", ", &save))
			diff_add(d, 0, "fusion", k);
		for (char *k = strtok_r(restart, ", ", &save); k;
		     k = strtok_r(NULL, ", ", &save))
			diff_add(d, 1, "fusion", k);
	}
}
