/*
 * main.c - mocapd: fuse four Kinects into one 360° skeleton over LCM.
 *
 * Start-up order (and the reverse at exit), as chrony does it:
 *   1. close inherited descriptors; parse flags, load and validate the
 *      configuration (exit 2 if bad);
 *   2. with --check-config: create the LCM instances the configuration
 *      names (lcm_url, and an lcm source's own URL) and refuse one that
 *      liblcm cannot open or gives no fd for (exit 2), else print
 *      "configuration OK" and exit 0;
 *   3. logging, signals (blocked; delivered only inside the loop's ppoll);
 *   4. the loop: source, fusion, sync buffers, LCM, notify - every
 *      allocation the frame loop will need; then mlockall(), so that
 *      none of it is paged out (a warning, not an error, where the
 *      memlock limit forbids it: the unit sets LimitMEMLOCK=infinity);
 *   5. run; SIGHUP reloads (parse, validate, then swap), SIGTERM/SIGINT
 *      stop cleanly with exit 0.
 * The one global is the signal flag.
 */
#include <errno.h>
#include <getopt.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#include "../drivers/lcm_poll.h"
#include "../drivers/lcm_rx.h"
#include "../drivers/lcm_source.h"
#include "../util/num.h"
#include "../util/text.h"
#include "conf.h"
#include "log.h"
#include "loop.h"

static volatile sig_atomic_t g_signal;

static void on_signal(int sig)
{
	g_signal = sig;
}

static void usage(FILE *f)
{
	fprintf(f,
		"usage: mocapd [options]\n"
		"  -f, --config FILE      configuration (default %s)\n"
		"  -n, --check-config     validate the configuration and exit\n"
		"      --source URL       sim[:SCENARIO], replay:FILE, lcm[:URL],\n"
		"                         kinect:SERIAL|*, openni2:URI|FILE.oni\n"
		"      --lcm-url URL      LCM provider URL\n"
		"      --duration SECONDS stop by itself after this long\n"
		"      --record DIR       write takes to DIR\n"
		"      --as-fast-as-possible  do not pace the source\n"
		"  -d, --foreground       stay in the foreground (systemd)\n"
		"  -v, --verbose          log debug messages\n"
		"  -h, --help\n",
		CONF_DEFAULT_PATH);
}

struct flags {
	const char *config;
	int config_given;
	int check;
	const char *source, *lcm_url, *duration, *record;
	int fast, foreground, verbose;
};

/* A flag's value is text: UTF-8 without control bytes. */
static int text_flag(const char *flag, const char *v, char *err,
		     size_t errlen)
{
	char e[256];

	if (!v || text_utf8_check(v, strlen(v), NULL) == 0)
		return 0;
	snprintf(err, errlen, "%s '%s': expected UTF-8 text without control "
		 "bytes", flag, text_escape(v, e, sizeof(e)));
	return -EINVAL;
}

/* Apply command-line overrides to a loaded configuration. */
static int apply_flags(const struct flags *fl, struct conf *c, char *err,
		       size_t errlen)
{
	if (text_flag("--source", fl->source, err, errlen) < 0 ||
	    text_flag("--lcm-url", fl->lcm_url, err, errlen) < 0 ||
	    text_flag("--duration", fl->duration, err, errlen) < 0 ||
	    text_flag("--record", fl->record, err, errlen) < 0)
		return -EINVAL;
	if (fl->source) {
		if (strlen(fl->source) >= sizeof(c->source)) {
			snprintf(err, errlen, "--source: URL too long");
			return -EINVAL;
		}
		snprintf(c->source, sizeof(c->source), "%s", fl->source);
		/* "sim:box" picks the scenario, as the config key would */
		if (!strncmp(fl->source, "sim:", 4)) {
			char why[128];
			if (sim_options_set(&c->sim, "scenario", fl->source + 4,
					    why, sizeof(why)) < 0) {
				snprintf(err, errlen, "--source %s: expected "
					 "%s", fl->source, why);
				return -EINVAL;
			}
		}
	}
	if (fl->lcm_url) {
		if (strlen(fl->lcm_url) >= sizeof(c->lcm_url) ||
		    !strstr(fl->lcm_url, "://")) {
			snprintf(err, errlen, "--lcm-url '%s': expected an LCM "
				 "URL such as %s", fl->lcm_url,
				 CONF_DEFAULT_URL);
			return -EINVAL;
		}
		snprintf(c->lcm_url, sizeof(c->lcm_url), "%s", fl->lcm_url);
	}
	if (fl->duration) {
		double d;

		if (num_double(fl->duration, 0.0, 1e9, &d) < 0) {
			snprintf(err, errlen, "--duration '%s': expected "
				 "seconds >= 0", fl->duration);
			return -EINVAL;
		}
		c->duration_s = d;
	}
	if (fl->record) {
		if (strlen(fl->record) >= sizeof(c->record_dir)) {
			snprintf(err, errlen, "--record: path too long");
			return -EINVAL;
		}
		snprintf(c->record_dir, sizeof(c->record_dir), "%s",
			 fl->record);
		c->record_at_start = 1;
	}
	if (fl->fast)
		c->realtime = 0;
	if (fl->verbose)
		c->log_level = LOG_LEVEL_DEBUG;
	return conf_check(c, err, errlen);
}

/* Load the configuration file (if any) and apply the flags. */
static int load(const struct flags *fl, struct conf *c, char *err,
		size_t errlen)
{
	int rc;

	if (fl->config_given || access(fl->config, F_OK) == 0) {
		rc = conf_load(c, fl->config, err, errlen);
		if (rc < 0)
			return rc;
	} else {
		conf_default(c);
	}
	return apply_flags(fl, c, err, errlen);
}

/* One LCM URL, opened as the loop will open it: 0 or -EINVAL with err. */
static int check_lcm_url(const char *url, char *err, size_t errlen)
{
	lcm_t *lcm = lcm_create(url);
	int rc = lcm_poll_usable(lcm, url, err, errlen);

	if (lcm)
		lcm_destroy(lcm);
	/* udpm is received by mocapd itself (drivers/lcm_rx.h) */
	if (rc == 0 && lcm_rx_url_supported(url)) {
		struct lcm_rx_options ro = { .url = url, .channel = "X" };
		struct lcm_rx *rx = lcm_rx_open(&ro, err, errlen);

		if (!rx)
			return -EINVAL;
		lcm_rx_close(rx);
	}
	return rc;
}

/* --check-config: liblcm's own failures found now, not at run time (a
 * tcpq:// URL that passed, then aborted the daemon in lcm_handle_timeout). */
static int check_lcm(const struct conf *c, char *err, size_t errlen)
{
	struct lcm_source_options o;

	if (check_lcm_url(c->lcm_url, err, errlen) < 0)
		return -EINVAL;
	if (strncmp(c->source, "lcm", 3) || (c->source[3] && c->source[3] != ':'
					     && c->source[3] != '#'))
		return 0;
	if (lcm_source_options_parse(&o, c->source[3] == ':' ? c->source + 4
							   : c->source + 3,
				     err, errlen) < 0)
		return -EINVAL;
	return o.url[0] ? check_lcm_url(o.url, err, errlen) : 0;
}

int main(int argc, char **argv)
{
	enum { OPT_SOURCE = 256, OPT_URL, OPT_DURATION, OPT_RECORD, OPT_FAST };
	static const struct option longopts[] = {
		{ "config", required_argument, NULL, 'f' },
		{ "check-config", no_argument, NULL, 'n' },
		{ "source", required_argument, NULL, OPT_SOURCE },
		{ "lcm-url", required_argument, NULL, OPT_URL },
		{ "duration", required_argument, NULL, OPT_DURATION },
		{ "record", required_argument, NULL, OPT_RECORD },
		{ "as-fast-as-possible", no_argument, NULL, OPT_FAST },
		{ "foreground", no_argument, NULL, 'd' },
		{ "verbose", no_argument, NULL, 'v' },
		{ "help", no_argument, NULL, 'h' },
		{ NULL, 0, NULL, 0 },
	};
	struct flags fl = { .config = CONF_DEFAULT_PATH };
	static struct conf conf;	/* a candidate: the loop keeps the one
					   running configuration */
	char err[512];
	struct sigaction sa;
	sigset_t block;
	struct loop *loop;
	int ch, rc;

	/* Nothing inherited is kept open: liblcm's receive thread select()s
	 * its sockets, which must stay below FD_SETSIZE (1024) however many
	 * descriptors whoever started us left open (issue 13). */
	close_range(3, ~0U, 0);
	while ((ch = getopt_long(argc, argv, "f:ndvh", longopts, NULL)) != -1) {
		switch (ch) {
		case 'f': fl.config = optarg; fl.config_given = 1; break;
		case 'n': fl.check = 1; break;
		case OPT_SOURCE: fl.source = optarg; break;
		case OPT_URL: fl.lcm_url = optarg; break;
		case OPT_DURATION: fl.duration = optarg; break;
		case OPT_RECORD: fl.record = optarg; break;
		case OPT_FAST: fl.fast = 1; break;
		case 'd': fl.foreground = 1; break;
		case 'v': fl.verbose = 1; break;
		case 'h': usage(stdout); return 0;
		default: usage(stderr); return 2;
		}
	}
	if (optind < argc) {
		char e[256];

		fprintf(stderr, "mocapd: unexpected argument '%s'\n",
			text_escape(argv[optind], e, sizeof(e)));
		usage(stderr);
		return 2;
	}
	if (load(&fl, &conf, err, sizeof(err)) < 0) {
		fprintf(stderr, "mocapd: %s\n", err);
		return 2;
	}
	if (fl.check) {
		if (check_lcm(&conf, err, sizeof(err)) < 0) {
			fprintf(stderr, "mocapd: %s: %s\n",
				conf.path[0] ? conf.path : "(defaults)", err);
			return 2;
		}
		printf("configuration OK\n");
		return 0;
	}
	log_init("mocapd", conf.log_level);

	/* Signals only set the flag, and only inside ppoll(). */
	memset(&sa, 0, sizeof(sa));
	sa.sa_handler = on_signal;
	sigemptyset(&sa.sa_mask);
	sigaction(SIGTERM, &sa, NULL);
	sigaction(SIGINT, &sa, NULL);
	sigaction(SIGHUP, &sa, NULL);
	signal(SIGPIPE, SIG_IGN);
	sigemptyset(&block);
	sigaddset(&block, SIGTERM);
	sigaddset(&block, SIGINT);
	sigaddset(&block, SIGHUP);
	sigprocmask(SIG_BLOCK, &block, NULL);

	/* Detach before any thread exists (LCM starts one); systemd runs us
	 * with --foreground, Type=notify. */
	if (!fl.foreground && daemon(1, 1) < 0)
		fatal("daemon");

	loop = loop_create(&conf, err, sizeof(err));
	if (!loop) {
		log_err("%s", err);
		return 1;
	}
	/* Everything is allocated: keep it (and what comes) in RAM. */
	if (mlockall(MCL_CURRENT | MCL_FUTURE) < 0)
		log_warnx("mlockall: %s: memory may be paged out under pressure "
			  "(raise LimitMEMLOCK=, as the unit does)",
			  strerror(errno));
	else
		log_debug("mlockall: memory locked");
	while ((rc = loop_run(loop, &g_signal)) == LOOP_RELOAD) {
		char e[CONF_PATH_LEN + 64];

		log_info("SIGHUP: reloading %s",
			 text_escape(fl.config, e, sizeof(e)));
		if (load(&fl, &conf, err, sizeof(err)) < 0 ||
		    loop_reload(loop, &conf, err, sizeof(err)) < 0) {
			log_err("reload refused: %s", err);
			continue;
		}
		log_info("configuration reloaded");
	}
	{
		struct loop_stats st;
		loop_get_stats(loop, &st);
		log_info("stopped: %lld framesets, %lld skeletons published, "
			 "%lld malformed frames dropped, %lld refused as "
			 "implausible",
			 (long long)st.framesets, (long long)st.published,
			 (long long)st.malformed, (long long)st.refused);
	}
	loop_destroy(loop);
	return rc < 0 ? 1 : 0;
}
