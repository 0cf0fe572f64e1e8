/*
 * num.h - the one parser of numbers in text: configuration values
 * (daemon/conf.c, [sim], [fusion]), source URL options (lcm, faulty) and
 * command-line flags.
 *
 * A value is the whole string: blanks (space, tab) around it are allowed,
 * anything else after the number is not. Integers are decimal, or
 * hexadecimal with 0x; a leading 0 is decimal, never octal ("010" is 10).
 * Doubles are what strtod() reads, and finite. Booleans are 1/0,
 * yes/no, true/false or on/off in any case.
 *
 * Error convention: 0, or -EINVAL (not such a number, or trailing text),
 * -ERANGE (outside [lo, hi], or beyond the type); *out is then untouched.
 * Callers word the message ("expected ..."): nothing here formats text.
 * No allocation, no state: any thread. C and C++.
 */
#ifndef MOCAP_NUM_H
#define MOCAP_NUM_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

int num_int(const char *s, int64_t lo, int64_t hi, int64_t *out);
int num_uint64(const char *s, uint64_t *out);	/* no sign */
int num_double(const char *s, double lo, double hi, double *out);
int num_bool(const char *s, int *out);

/*
 * A comma-separated list of 1 to max doubles within [lo, hi] (blanks
 * around each allowed) into out[0..*n). Same errors (out[] may then hold
 * a prefix of the list, *n is untouched); an empty item, a trailing comma
 * or more than max items is -EINVAL.
 */
int num_list(const char *s, double lo, double hi, double *out, int max,
	     int *n);

#ifdef __cplusplus
}
#endif

#endif /* MOCAP_NUM_H */
