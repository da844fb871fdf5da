/*
 * test_http_route.c -- the pure request-line checks of daemon/http/http_route.c
 * that issue 12 added: http_target_ok() (no control byte in a raw target,
 * raw or percent-encoded) and http_query_unknown() (an argument the route
 * does not take).  Table-driven; each case has an id.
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

int
main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_http_route_target_ok),
		cmocka_unit_test(test_http_route_query_unknown),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
