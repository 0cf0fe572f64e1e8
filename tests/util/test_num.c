/*
 * test_num.c - the one number parser (util/num.h): whole strings only,
 * decimal or 0x hex but never octal, finite doubles, ranges as -ERANGE,
 * booleans in any case, lists without empty items.
 */
#include <errno.h>
#include <math.h>
#include <stdint.h>

#include "tests/harness.h"
#include "util/num.h"

static void test_int(void)
{
	int64_t v = -1;

	CHECK(num_int("42", 0, 100, &v) == 0 && v == 42, "42 -> 42");
	CHECK(num_int(" 42\t", 0, 100, &v) == 0 && v == 42,
	      "blanks around a value are allowed");
	CHECK(num_int("010", 0, 100, &v) == 0 && v == 10,
	      "010 is ten, never octal (got %lld)", (long long)v);
	CHECK(num_int("0x10", 0, 100, &v) == 0 && v == 16, "0x10 is 16");
	CHECK(num_int("-0x10", -100, 100, &v) == 0 && v == -16, "-0x10 is -16");
	v = 7;
	CHECK(num_int("12abc", 0, 100, &v) == -EINVAL && v == 7,
	      "trailing text: -EINVAL, *out untouched");
	CHECK(num_int("", 0, 100, &v) == -EINVAL, "empty: -EINVAL");
	CHECK(num_int("0x", 0, 100, &v) == -EINVAL, "0x alone: -EINVAL");
	CHECK(num_int("101", 0, 100, &v) == -ERANGE, "above hi: -ERANGE");
	CHECK(num_int("-1", 0, 100, &v) == -ERANGE, "below lo: -ERANGE");
	CHECK(num_int("99999999999999999999", INT64_MIN, INT64_MAX, &v) ==
		      -ERANGE, "beyond int64: -ERANGE");
	CHECK(num_int("1.5", 0, 100, &v) == -EINVAL, "1.5 is not an integer");
	CHECK(num_int(NULL, 0, 100, &v) == -EINVAL, "NULL: -EINVAL");
}

static void test_uint64(void)
{
	uint64_t u = 0;

	CHECK(num_uint64("18446744073709551615", &u) == 0 && u == UINT64_MAX,
	      "the largest uint64");
	CHECK(num_uint64("0xdeadbeef", &u) == 0 && u == 0xdeadbeefu, "hex seed");
	CHECK(num_uint64("-1", &u) == -EINVAL, "a sign is refused");
	CHECK(num_uint64("18446744073709551616", &u) == -ERANGE,
	      "beyond uint64: -ERANGE");
}

static void test_double(void)
{
	double d = 0;

	CHECK(num_double("2.5", 0, 10, &d) == 0 && d == 2.5, "2.5");
	CHECK(num_double("1e-3 ", 0, 10, &d) == 0 && d == 1e-3, "1e-3 ");
	CHECK(num_double("nan", -1e9, 1e9, &d) == -ERANGE, "nan refused");
	CHECK(num_double("inf", -INFINITY, INFINITY, &d) == -ERANGE,
	      "inf refused even in an infinite range");
	CHECK(num_double("1e999", 0, 1e308, &d) == -ERANGE, "overflow refused");
	CHECK(num_double("11", 0, 10, &d) == -ERANGE, "above hi: -ERANGE");
	CHECK(num_double("2.5x", 0, 10, &d) == -EINVAL, "trailing text");
	CHECK(num_double("", 0, 10, &d) == -EINVAL, "empty");
}

static void test_bool(void)
{
	const char *yes[] = { "1", "yes", "YES", "True", "on", " on " };
	const char *no[] = { "0", "no", "False", "OFF" };
	const char *bad[] = { "", "2", "yess", "ja", "on off" };
	int b;

	for (unsigned i = 0; i < sizeof(yes) / sizeof(*yes); i++)
		CHECK(num_bool(yes[i], &b) == 0 && b == 1, "'%s' is true",
		      yes[i]);
	for (unsigned i = 0; i < sizeof(no) / sizeof(*no); i++)
		CHECK(num_bool(no[i], &b) == 0 && b == 0, "'%s' is false",
		      no[i]);
	for (unsigned i = 0; i < sizeof(bad) / sizeof(*bad); i++)
		CHECK(num_bool(bad[i], &b) == -EINVAL, "'%s' is refused",
		      bad[i]);
}

static void test_list(void)
{
	double v[4];
	int n = 0;

	CHECK(num_list("1, 2 ,3", 0, 10, v, 4, &n) == 0 && n == 3 &&
		      v[0] == 1 && v[1] == 2 && v[2] == 3, "1, 2 ,3");
	CHECK(num_list("1,,2", 0, 10, v, 4, &n) == -EINVAL, "empty item");
	CHECK(num_list("1,2,", 0, 10, v, 4, &n) == -EINVAL, "trailing comma");
	CHECK(num_list("1,2,3,4,5", 0, 10, v, 4, &n) == -EINVAL,
	      "more than max items");
	CHECK(num_list("1,20", 0, 10, v, 4, &n) == -ERANGE,
	      "an item out of range: -ERANGE");
	CHECK(num_list("1;2", 0, 10, v, 4, &n) == -EINVAL, "wrong separator");
}

int main(void)
{
	test_int();
	test_uint64();
	test_double();
	test_bool();
	test_list();
	return test_done();
}
