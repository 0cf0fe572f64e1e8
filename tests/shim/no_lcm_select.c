/*
 * no_lcm_select.c - an LD_PRELOAD shim for test_lcm_tamed.sh: liblcm's
 * lcm_handle_timeout() (a select() that aborts the process on an fd of -1
 * or past FD_SETSIZE) made to fail loudly, so that a test shows mocapd
 * never calls it (issue 13: it waits with ppoll and calls lcm_handle()
 * only when LCM's fd is readable).
 */
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

typedef struct _lcm_t lcm_t;

int lcm_handle_timeout(lcm_t *lcm, int timeout_millis);

int lcm_handle_timeout(lcm_t *lcm, int timeout_millis)
{
	static const char msg[] = "no_lcm_select: lcm_handle_timeout() "
				  "called\n";

	(void)lcm;
	(void)timeout_millis;
	if (write(2, msg, sizeof(msg) - 1) < 0)
		_exit(99);
	_exit(99);
}
