/*
 * fuzz_conf.c - the configuration parser (daemon/conf.c and the [sim] and
 * [fusion] key parsers behind it) on arbitrary text.
 */
#include <stdlib.h>
#include <string.h>

#include "daemon/conf.h"
#include "fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static struct conf c;
	char err[512];
	char *text = malloc(size + 1);

	if (!text)
		return 0;
	memcpy(text, data, size);
	text[size] = '\0';
	conf_parse_string(&c, "fuzz.conf", text, err, sizeof(err));
	free(text);
	return 0;
}
