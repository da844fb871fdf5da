/*
 * test_rig.c -- the daemon's rig links over real DDS (domain 225, the
 * shipped loopback configuration): several links, one per rig id, live in
 * one process and each hears only its rig's partition; the scan lists the
 * rigs by the partitions of their status writers, not by what they write;
 * rig id "" opens the first rig the scan finds.
 * resources: dds 225
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "rig.h"
#include "topics.h"

#define TEST_DOMAIN	225
#define TEST_WAIT	DDS_SECS(20)	/* generous: a busy machine */

/* What one link heard. */
struct heard {
	char		status_id[33];	/* the last status's rig id */
	unsigned int	nstatus;
	char		foreign_id[33];
	unsigned int	nforeign;
};

static void
on_status(void *arg, const probe_RigStatus *s, const struct rig_src *src)
{
	struct heard	*h = arg;

	(void)src;
	snprintf(h->status_id, sizeof(h->status_id), "%s", s->rig_id);
	h->nstatus++;
}

static void
on_foreign(void *arg, const char *topic, const char *rig_id, uint64_t n)
{
	struct heard	*h = arg;

	(void)topic;
	(void)n;
	snprintf(h->foreign_id, sizeof(h->foreign_id), "%s", rig_id);
	h->nforeign++;
}

static const struct rig_cb test_cb = {
	.rc_status = on_status,
	.rc_foreign = on_foreign,
};

/* A rig side in rig part's partition; its status says rig_id. */
static void
rig_side(struct topics_set *ts, const char *part, const char *rig_id)
{
	probe_RigStatus	rs;
	char		err[256];

	if (topics_open(ts, TEST_DOMAIN, TOPICS_SIDE_RIG, part, err,
	    sizeof(err)) == -1)
		fail_msg("rig side %s: %s", part, err);
	memset(&rs, 0, sizeof(rs));
	snprintf(rs.rig_id, sizeof(rs.rig_id), "%s", rig_id);
	rs.kind = probe_RIG_SIMULATED;
	rs.incarnation = 1;
	assert_int_equal(dds_write(ts->ts_writer[TOPIC_STATUS], &rs), 0);
}

/* Poll the scan until it lists want (space-separated), or fail. */
static void
scan_until(struct rig_scan *sc, const char *want)
{
	char		ids[8][33], got[8 * 34];
	dds_time_t	until = dds_time() + TEST_WAIT;
	int		n, i;

	for (;;) {
		n = rig_scan_poll(sc, ids, 8);
		assert_true(n >= 0);
		got[0] = '\0';
		for (i = 0; i < n; i++)
			snprintf(got + strlen(got), sizeof(got) - strlen(got),
			    "%s%s", i ? " " : "", ids[i]);
		if (strcmp(got, want) == 0)
			return;
		if (dds_time() > until)
			fail_msg("the scan lists \"%s\", want \"%s\"", got, want);
		dds_sleepfor(DDS_MSECS(20));
	}
}

static void
test_rig_scan_lists_rigs_by_partition(void **state)
{
	struct topics_set	 a, b, forger;
	struct rig_scan		*sc;
	char			 err[256];

	(void)state;
	assert_int_equal(rig_scan_open(&sc, TEST_DOMAIN, err, sizeof(err)), 0);
	scan_until(sc, "");
	rig_side(&b, "b", "b");
	rig_side(&a, "a", "a");
	/* in b's partition under another id: b is still the only one there */
	rig_side(&forger, "b", "c");
	scan_until(sc, "a b");
	topics_close(&b);
	topics_close(&forger);
	scan_until(sc, "a");
	topics_close(&a);
	scan_until(sc, "");
	rig_scan_close(sc);
}

/* Wait on a link until cond holds for h, or fail. */
#define WAIT_HEARD(rg, h, cond) do {					\
	dds_time_t until_ = dds_time() + TEST_WAIT;			\
	while (!(cond)) {						\
		assert_true(rig_wait((rg), DDS_MSECS(20), &test_cb,	\
		    &(h)) >= 0);					\
		if (dds_time() > until_)				\
			fail_msg("timed out waiting for " #cond);	\
	}								\
} while (0)

static void
test_rig_two_links_coexist(void **state)
{
	struct topics_set	 a, b, forger;
	struct rig		*ra, *rb;
	struct heard		 ha, hb;
	probe_Heartbeat		 hbt;
	dds_sample_info_t	 si;
	void			*p = &hbt;
	char			 err[256];
	int			 n, ours = 0, theirs = 0;
	dds_time_t		 until;

	(void)state;
	memset(&ha, 0, sizeof(ha));
	memset(&hb, 0, sizeof(hb));
	assert_int_equal(rig_open(&ra, TEST_DOMAIN, "a", err, sizeof(err)), 0);
	assert_int_equal(rig_open(&rb, TEST_DOMAIN, "b", err, sizeof(err)), 0);
	assert_string_equal(rig_id(ra), "a");
	assert_string_equal(rig_id(rb), "b");
	rig_side(&a, "a", "a");
	rig_side(&b, "b", "b");
	WAIT_HEARD(ra, ha, ha.nstatus > 0);
	WAIT_HEARD(rb, hb, hb.nstatus > 0);
	assert_string_equal(ha.status_id, "a");
	assert_string_equal(hb.status_id, "b");
	/* b's id in a's partition: refused on a's link, never on b's */
	rig_side(&forger, "a", "b");
	WAIT_HEARD(ra, ha, ha.nforeign > 0);
	assert_string_equal(ha.foreign_id, "b");
	assert_string_equal(ha.status_id, "a");
	(void)rig_wait(rb, DDS_MSECS(200), &test_cb, &hb);
	assert_int_equal(hb.nforeign, 0);
	assert_string_equal(hb.status_id, "b");
	/* a's heartbeats reach rig a's partition, not b's */
	assert_int_equal(rig_wait_matched(ra, TEST_WAIT), 0);
	assert_int_equal(rig_heartbeat(ra, -1), 0);
	until = dds_time() + TEST_WAIT;
	while (ours == 0 && dds_time() < until) {
		n = dds_take(a.ts_reader[TOPIC_HEARTBEAT], &p, &si, 1, 1);
		if (n == 1 && si.valid_data)
			ours++;
		else
			dds_sleepfor(DDS_MSECS(10));
	}
	assert_int_equal(ours, 1);
	while (dds_take(b.ts_reader[TOPIC_HEARTBEAT], &p, &si, 1, 1) == 1)
		theirs += si.valid_data;
	assert_int_equal(theirs, 0);
	topics_close(&forger);
	topics_close(&b);
	topics_close(&a);
	rig_close(rb);
	rig_close(ra);
}

static void
test_rig_open_empty_takes_the_first(void **state)
{
	struct topics_set	 b;
	struct rig		*rg;
	struct heard		 h;
	char			 err[256];

	(void)state;
	memset(&h, 0, sizeof(h));
	assert_int_equal(rig_open(&rg, TEST_DOMAIN, "", err, sizeof(err)), 0);
	assert_string_equal(rig_id(rg), "");
	assert_int_equal(rig_heartbeat(rg, -1), 0);	/* nobody yet: nothing sent */
	assert_int_equal(rig_wait_matched(rg, 0), -1);
	rig_side(&b, "b", "b");
	WAIT_HEARD(rg, h, h.nstatus > 0);
	assert_string_equal(rig_id(rg), "b");
	assert_string_equal(h.status_id, "b");
	topics_close(&b);
	rig_close(rg);
}

static void
test_rig_open_refuses_a_bad_id(void **state)
{
	struct rig	*rg;
	char		 err[256];

	(void)state;
	assert_int_equal(rig_open(&rg, TEST_DOMAIN, "a*", err, sizeof(err)), -1);
	assert_null(rg);
	assert_non_null(strstr(err, "rig id"));
}

int
main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_rig_scan_lists_rigs_by_partition),
		cmocka_unit_test(test_rig_two_links_coexist),
		cmocka_unit_test(test_rig_open_empty_takes_the_first),
		cmocka_unit_test(test_rig_open_refuses_a_bad_id),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
