/*
 * fuzz_lcmlog.c - the LCM log reader (drivers/lcmlog.c) on arbitrary
 * files, then back to the first event (lcmlog_rewind, as a looping replay).
 * Seeded with tests/data/bad-inputs and small valid logs
 * (tests/fuzz/corpus/lcmlog: cameras, an empty payload, a 255-byte channel,
 * a log cut short, event numbers and times going backwards).
 */
#include <stdio.h>
#include <stdlib.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "drivers/lcmlog.h"
#include "fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static int fd = -1;
	char path[64], err[256];
	struct lcmlog_event ev;
	struct lcmlog *l;
	struct stat st;

	if (fd < 0)
		fd = memfd_create("fuzz_lcmlog", 0);
	if (ftruncate(fd, 0) < 0 || pwrite(fd, data, size, 0) != (ssize_t)size)
		return 0;
	/* the reader must see the input: a harness that fed it empty files
	 * would pass, vacuously */
	if (fstat(fd, &st) < 0 || st.st_size != (off_t)size)
		abort();
	snprintf(path, sizeof(path), "/proc/self/fd/%d", fd);
	l = lcmlog_open(path, 1 << 16, err, sizeof(err));
	if (!l)
		return 0;
	while (lcmlog_next(l, &ev, err, sizeof(err)) == 1)
		;
	/* a looping replay goes back to the first event: it must be there */
	if (lcmlog_rewind(l) == 0 && lcmlog_next(l, &ev, err, sizeof(err)) == 1 &&
	    ev.offset != 0)
		abort();
	lcmlog_close(l);
	return 0;
}
