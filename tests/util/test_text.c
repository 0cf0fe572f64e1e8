/*
 * test_text.c - UTF-8 text and escaping (util/text.h): what a
 * configuration file may hold, and how a message shows what it may not.
 */
#include <errno.h>
#include <string.h>

#include "tests/harness.h"
#include "util/text.h"

static int ok_text(const char *s)
{
	return text_utf8_check(s, strlen(s), NULL) == 0;
}

int main(void)
{
	char out[64];
	size_t at = 99;

	CHECK(ok_text("plain ASCII\twith tab\r\n"), "ASCII with tab, CR, LF");
	CHECK(ok_text("caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80"),
	      "2-, 3- and 4-byte UTF-8");
	CHECK(text_utf8_check("ab\x01", 3, &at) == -EILSEQ && at == 2,
	      "a control byte at offset 2");
	CHECK(text_utf8_check("a\0b", 3, &at) == -EILSEQ && at == 1,
	      "a NUL byte");
	CHECK(!ok_text("caf\xe9"), "Latin-1 is not UTF-8");
	CHECK(!ok_text("\xc0\xaf"), "an overlong sequence");
	CHECK(!ok_text("\xed\xa0\x80"), "a surrogate");
	CHECK(!ok_text("\xf4\x90\x80\x80"), "above U+10FFFF");
	CHECK(!ok_text("\xe2\x82"), "a truncated sequence");
	CHECK(!strcmp(text_escape("a\x1b[31mb\x07", out, sizeof(out)),
		      "a\\x1b[31mb\\x07"), "escape sequences escaped: %s", out);
	CHECK(!strcmp(text_escape("caf\xc3\xa9\x7f", out, sizeof(out)),
		      "caf\xc3\xa9\\x7f"), "UTF-8 kept, DEL escaped: %s", out);
	CHECK(!strcmp(text_escape("caf\xe9", out, sizeof(out)), "caf\\xe9"),
	      "a byte that is not UTF-8 escaped: %s", out);
	CHECK(!strcmp(text_escape("0123456789abcdef", out, 12), "01234567..."),
	      "cut to fit with ...: %s", out);
	CHECK(!strcmp(text_escape("\x01\x02\x03", out, 12), "\\x01\\x02..."),
	      "an escape is never cut in half: %s", out);
	CHECK(!strcmp(text_escape(NULL, out, sizeof(out)), "(null)"), "NULL");
	return test_done();
}
