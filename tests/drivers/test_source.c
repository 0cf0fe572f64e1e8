/*
 * test_source.c - what a source says about itself through source.h, so
 * the loop needs no URL scheme: caps (SOURCE_CAP_*), the start-up notice,
 * and "lcm" alone listening on the caller's LCM URL.
 */
#include <string.h>

#include "drivers/freenect.h"
#include "drivers/openni2.h"
#include "drivers/sim/sim.h"
#include "drivers/source.h"
#include "tests/harness.h"

int main(void)
{
	struct sim_options sim;
	struct source_options so = { 0 };
	struct source *s;
	char err[512];

	sim_options_default(&sim);
	sim.render_depth = sim.render_colour = 0;
	so.sim = &sim;
	s = source_open("sim", &so, err, sizeof(err));
	CHECK(s != NULL, "source_open(sim) (%s)", s ? "" : err);
	if (s) {
		CHECK(source_caps(s) & SOURCE_CAP_TRUTH_EXTRINSICS,
		      "the simulator's extrinsics are ground truth");
		CHECK(!(source_caps(s) & SOURCE_CAP_USB_HOTPLUG),
		      "the simulator wants no USB hotplug");
		CHECK(source_notice(s)[0] == '\0',
		      "the simulator has nothing to say at start-up");
		source_close(s);
	}
	/* Kinect and OpenNI2 cannot be opened here: the provider's ops. */
	CHECK(!kinect_source_ops.caps && kinect_source_ops.next_event,
	      "the kinect source claims no truth and asks the daemon for no "
	      "USB hotplug: its supervisor thread watches it, and tells of it "
	      "through next_event()");
	CHECK(kinect_source_ops.notice &&
		      strstr(kinect_source_ops.notice(NULL), "skeleton"),
	      "the kinect source says why its frames have no skeleton");
	CHECK(openni2_source_ops.notice &&
		      strstr(openni2_source_ops.notice(NULL), "OpenNI2") &&
		      strstr(openni2_source_ops.notice(NULL), "NiTE2") &&
		      !strstr(openni2_source_ops.notice(NULL), "libfreenect") &&
		      !strstr(openni2_source_ops.notice(NULL), "Kinect v1"),
	      "the openni2 source says why its frames have no skeleton, in "
	      "its own words, not libfreenect's: %.60s...",
	      openni2_source_ops.notice ? openni2_source_ops.notice(NULL) : "");
	/* "lcm" alone: the caller's URL. A bad one shows it was used. */
	so.lcm_url = "bogus://nowhere";
	s = source_open("lcm", &so, err, sizeof(err));
	CHECK(!s && strstr(err, "bogus://nowhere"),
	      "\"lcm\" alone listens on source_options.lcm_url (%s)", err);
	source_close(s);
	so.lcm_url = "memq://";
	s = source_open("lcm#cameras=2", &so, err, sizeof(err));
	CHECK(s && source_ncameras(s) == 2,
	      "\"lcm#cameras=2\" keeps its options with the caller's URL (%s)",
	      s ? "" : err);
	source_close(s);
	so.lcm_url = "bogus://nowhere";
	s = source_open("lcm:memq://", &so, err, sizeof(err));
	CHECK(s != NULL, "an lcm URL of its own wins over the caller's (%s)",
	      s ? "" : err);
	source_close(s);
	return test_done();
}
