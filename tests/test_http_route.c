/*
 * test_http_route.c -- the pure request-line checks of daemon/http/http_route.c
 * that issue 12 added: http_target_ok() (no control byte in a raw target,
 * raw or percent-encoded) and http_query_unknown() (an argument the route
 * does not take).  Table-driven; each case has an id.  And the JSON
 * string writer of http_reply.c: escapes, bytes that are not UTF-8, what
 * does not fit (refused, or cut with "..." for a display text).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "http_int.h"

static void
test_http_route_target_ok(void **state)
{
	static const struct {
		const char	*id, *raw;
		int		 ok;
	} c[] = {
		{ "target-1.1", "/status", 1 },
		{ "target-1.2", "/campaigns/1/summary?x=%41%7e", 1 },
		{ "target-1.3", "/a%2", 1 },		/* not an escape */
		{ "target-1.4", "/a%zz", 1 },
		{ "target-1.5", "/%", 1 },
		{ "target-2.1", "/campaigns/1%00/summary", 0 },
		{ "target-2.2", "/trials?status=%1F", 0 },
		{ "target-2.3", "/x%7F", 0 },
		{ "target-2.4", "/x%7f", 0 },
		{ "target-2.5", "/x\x01", 0 },
		{ "target-2.6", "/x\t", 0 },
		{ "target-2.7", "/x\x7f", 0 },
		{ "target-2.8", "/a%0a", 0 },
	};
	size_t	i;

	(void)state;
	for (i = 0; i < sizeof(c) / sizeof(c[0]); i++) {
		if (http_target_ok(c[i].raw) != c[i].ok)
			fail_msg("%s: %s", c[i].id, c[i].raw);
	}
}

static void
test_http_route_query_unknown(void **state)
{
	struct http_query	hq;
	const char		*u;

	(void)state;
	memset(&hq, 0, sizeof(hq));
	assert_null(http_query_unknown(&hq, NULL));		/* query-1.1 */
	assert_int_equal(http_query_add(&hq, "limit", "1"), 0);
	assert_int_equal(http_query_add(&hq, "campagin", "3"), 0);
	assert_string_equal(http_query_unknown(&hq, "limit,campaign"),
	    "campagin");					/* query-1.2 */
	assert_string_equal(http_query_unknown(&hq, NULL), "limit"); /* 1.3 */
	assert_null(http_query_unknown(&hq, "campagin,limit"));	/* query-1.4 */
	memset(&hq, 0, sizeof(hq));
	assert_int_equal(http_query_add(&hq, "lim", "1"), 0);
	u = http_query_unknown(&hq, "limit,offset");		/* query-1.5: no prefix match */
	assert_non_null(u);
	assert_string_equal(u, "lim");
	memset(&hq, 0, sizeof(hq));
	assert_int_equal(http_query_add(&hq, "offset", "1"), 0);
	assert_null(http_query_unknown(&hq, "limit,offset"));	/* query-1.6: last in list */
}

static void
test_http_json_quote(void **state)
{
	static const struct {
		const char	*id, *in, *out;
	} c[] = {
		{ "json-1.1", "a\"b\\c\x01", "\"a\\\"b\\\\c\\u0001\"" },
		{ "json-1.2", "caf\xc3\xa9", "\"caf\xc3\xa9\"" },	/* UTF-8 kept */
		{ "json-1.3", "x\xffy", "\"x\\ufffdy\"" },		/* not UTF-8 */
		{ "json-1.4", "\xc0\xaf", "\"\\ufffd\\ufffd\"" },	/* overlong */
		{ "json-1.5", "\xed\xa0\x80", "\"\\ufffd\\ufffd\\ufffd\"" }, /* surrogate */
		{ "json-1.6", "\xe2\x82", "\"\\ufffd\\ufffd\"" },	/* cut short */
	};
	char	buf[64], big[420], in[200];
	size_t	i;
	int	n;

	(void)state;
	for (i = 0; i < sizeof(c) / sizeof(c[0]); i++) {
		n = http_json_str(buf, sizeof(buf), c[i].in);
		if (n != (int)strlen(c[i].out) || strcmp(buf, c[i].out) != 0)
			fail_msg("%s: %s", c[i].id, buf);
	}
	/* json-2.1: what does not fit fails; json-2.2: a display text cuts */
	assert_int_equal(http_json_str(buf, 8, "abcdefgh"), -1);
	assert_int_equal(http_json_text(buf, 10, "abcdefghijkl"), 9);
	assert_string_equal(buf, "\"abcd...\"");
	assert_int_equal(http_json_text(buf, 10, "abcdefg"), 9);
	assert_string_equal(buf, "\"abcdefg\"");			/* json-2.3 */
	/* json-2.4: a fault text of control bytes (6x escaped) still fits */
	memset(in, 0x01, sizeof(in) - 1);
	in[sizeof(in) - 1] = '\0';
	n = http_json_text(big, sizeof(big), in);
	assert_true(n > 0 && (size_t)n < sizeof(big));
	assert_string_equal(big + n - 4, "...\"");
	assert_int_equal(strncmp(big, "\"\\u0001\\u0001", 13), 0);
}

int
main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_http_route_target_ok),
		cmocka_unit_test(test_http_route_query_unknown),
		cmocka_unit_test(test_http_json_quote),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
