/*
 * status_msg.h - untrusted status_t bytes (MOCAP_STATUS) checked before
 * LCM's generated decoder sees them: that decoder trusts its strings'
 * length fields and crashes on a negative one (tests/fuzz/fuzz_webstate.c
 * found it). Pure function, no allocation, any thread.
 */
#ifndef MOCAP_STATUS_MSG_H
#define MOCAP_STATUS_MSG_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/*
 * Walk an encoded status_t (lcm_types/status_t.lcm, field order) and check
 * every length and ncameras. Returns 0 if the generated decoder may see
 * it, -1 with *why (a static string) otherwise.
 */
int status_msg_check(const void *buf, size_t len, const char **why);

#ifdef __cplusplus
}
#endif

#endif
