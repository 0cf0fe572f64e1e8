/*
 * text.h - text from outside (configuration files, flags) made safe to
 * judge and to print.
 *
 * text_utf8_check() says whether bytes are UTF-8 text: well-formed UTF-8
 * (no overlong forms, no surrogates, nothing above U+10FFFF) without NUL or
 * C0 control bytes other than tab, newline and carriage return. Where it
 * fails it names the byte offset and the byte.
 *
 * text_escape() copies a string for a message or a log line: control bytes
 * (C0, DEL) and bytes that are not part of well-formed UTF-8 become \xNN,
 * a backslash stays itself, anything else is kept; the result is cut (with
 * "...") to fit and always terminated. Terminals and journald then show
 * what was there instead of acting on it.
 *
 * No allocation, no state: any thread. C and C++.
 */
#ifndef MOCAP_TEXT_H
#define MOCAP_TEXT_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/*
 * 0 when p[0..n) is UTF-8 text as above; -EILSEQ with *bad_at the offset
 * of the first offending byte (bad_at may be NULL). Never fails otherwise.
 */
int text_utf8_check(const char *p, size_t n, size_t *bad_at);

/* Escape s into out (cap bytes, >= 8); returns out. NULL s: "(null)". */
char *text_escape(const char *s, char *out, size_t cap);

#ifdef __cplusplus
}
#endif

#endif /* MOCAP_TEXT_H */
