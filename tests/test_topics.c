/*
 * test_topics.c -- the parts of the topic contract that are not the table:
 * which rig ids are valid, the partition of a rig, and the configuration
 * the network options build from the shipped one (which Cyclone must
 * accept: a real domain and participant on DDS domain 220, loopback).
 * resources: dds 220
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "ddsconf.h"
#include "topics.h"

#define TEST_DOMAIN	220

static void
test_topics_rig_id_ok(void **state)
{
	static const struct {
		const char	*id;
		const char	*rig_id;
		int		 ok;
	} tbl[] = {
		{ "ids-1.1", "a", 1 },
		{ "ids-1.2", "sim0", 1 },
		{ "ids-1.3", "rig-1.b_C", 1 },
		{ "ids-1.4", "0123456789abcdef0123456789abcdef", 1 },	/* 32 */
		{ "ids-2.1", "", 0 },
		{ "ids-2.2", "0123456789abcdef0123456789abcdef0", 0 },	/* 33 */
		{ "ids-2.3", "a*", 0 },		/* a wildcard partition */
		{ "ids-2.4", "a?", 0 },
		{ "ids-2.5", "a b", 0 },
		{ "ids-2.6", "a/b", 0 },	/* rig-<id>/ is a directory */
		{ "ids-2.7", "<x>", 0 },	/* and a CN in permissions.xml */
		{ "ids-2.8", "a\"b", 0 },
	};
	size_t	i;

	(void)state;
	for (i = 0; i < sizeof(tbl) / sizeof(tbl[0]); i++) {
		if (topics_rig_id_ok(tbl[i].rig_id) != tbl[i].ok)
			fail_msg("%s: \"%s\" should be %s", tbl[i].id,
			    tbl[i].rig_id, tbl[i].ok ? "valid" : "refused");
	}
	assert_int_equal(topics_rig_id_ok(NULL), 0);
}

static void
test_topics_partition_of_a_rig(void **state)
{
	char	buf[TOPICS_PARTITION_MAX];

	(void)state;
	assert_int_equal(topics_partition(buf, sizeof(buf), "a"), 0);
	assert_string_equal(buf, "probed.rig.a");
	assert_int_equal(topics_partition(buf, sizeof(buf),
	    "0123456789abcdef0123456789abcdef"), 0);
	assert_string_equal(buf, "probed.rig.0123456789abcdef0123456789abcdef");
	assert_int_equal(topics_partition(buf, sizeof(buf), NULL), 0);
	assert_string_equal(buf, TOPICS_PARTITION_ANY);
	assert_int_equal(topics_partition(buf, sizeof(buf), ""), 0);
	assert_string_equal(buf, TOPICS_PARTITION_ANY);
	assert_int_equal(topics_partition(buf, sizeof(buf), "x*"), -1);
}

/* Without any network option: the shipped configuration, unchanged. */
static void
test_topics_net_default_is_shipped(void **state)
{
	char	*xml = topics_net_xml();

	(void)state;
	assert_non_null(xml);
	assert_string_equal(xml, ddsconf_xml);
	free(xml);
}

static void
test_topics_net_refuses_bad_words(void **state)
{
	char	err[128];

	(void)state;
	assert_int_equal(topics_net_interface("a\"/><x", err, sizeof(err)), -1);
	assert_non_null(strstr(err, "dds interface"));
	assert_int_equal(topics_net_peer("", err, sizeof(err)), -1);
	assert_int_equal(topics_net_peer("127.0.0.1 127.0.0.2", err,
	    sizeof(err)), -1);
	/* nothing of it was taken */
	{
		char	*xml = topics_net_xml();

		assert_non_null(xml);
		assert_string_equal(xml, ddsconf_xml);
		free(xml);
	}
}

/*
 * An interface by name and two peers: the shipped file with exactly those
 * two elements changed, and Cyclone accepts it.  (Last: the options stay
 * set for the rest of the process.)
 */
static void
test_topics_net_builds_from_shipped(void **state)
{
	char		 err[128], *xml;
	dds_entity_t	 dom, pp;
	int		 i;

	(void)state;
	assert_int_equal(topics_net_interface("lo", err, sizeof(err)), 0);
	assert_int_equal(topics_net_peer("127.0.0.1", err, sizeof(err)), 0);
	assert_int_equal(topics_net_peer("localhost", err, sizeof(err)), 0);
	assert_non_null(xml = topics_net_xml());
	assert_non_null(strstr(xml, "<NetworkInterface name=\"lo\"/>"));
	assert_null(strstr(xml, "<NetworkInterface address="));
	assert_non_null(strstr(xml, "<Peers><Peer address=\"127.0.0.1\"/>"
	    "<Peer address=\"localhost\"/></Peers>"));
	/* the rest is kept */
	assert_non_null(strstr(xml, "<AllowMulticast>false</AllowMulticast>"));
	assert_non_null(strstr(xml, "<LeaseDuration>2s</LeaseDuration>"));
	assert_non_null(strstr(xml, "<SocketReceiveBufferSize min=\"1MB\"/>"));
	dom = dds_create_domain(TEST_DOMAIN, xml);
	free(xml);
	if (dom < 0)
		fail_msg("Cyclone refused the built configuration: %s",
		    dds_strretcode(dom));
	pp = topics_participant(TEST_DOMAIN, TOPICS_SIDE_DAEMON, NULL, err,
	    sizeof(err));
	if (pp < 0)
		fail_msg("participant: %s", err);
	(void)dds_delete(dom);
	/* an address is an address="..." */
	assert_int_equal(topics_net_interface("127.0.0.1", err, sizeof(err)), 0);
	assert_non_null(xml = topics_net_xml());
	assert_non_null(strstr(xml, "<NetworkInterface address=\"127.0.0.1\"/>"));
	free(xml);
	/* at most TOPICS_NET_PEERS */
	for (i = 2; i < TOPICS_NET_PEERS; i++)
		assert_int_equal(topics_net_peer("127.0.0.9", err, sizeof(err)), 0);
	assert_int_equal(topics_net_peer("127.0.0.9", err, sizeof(err)), -1);
}

int
main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_topics_rig_id_ok),
		cmocka_unit_test(test_topics_partition_of_a_rig),
		cmocka_unit_test(test_topics_net_default_is_shipped),
		cmocka_unit_test(test_topics_net_refuses_bad_words),
		cmocka_unit_test(test_topics_net_builds_from_shipped),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
