/*
 * test_store.c -- the SQLite layer on a real file in a scratch directory:
 * schema creation and re-open, WAL, sample uniqueness, a trial's life,
 * series read-back, the audit log, read-only connections.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "store.h"

struct fixture {
	char	dir[256];
	char	path[300];
};

static int
setup(void **state)
{
	struct fixture	*f = calloc(1, sizeof(*f));
	const char	*tmp = getenv("TEST_TMP");

	if (f == NULL)
		return -1;
	snprintf(f->dir, sizeof(f->dir), "%s/storeXXXXXX",
	    tmp != NULL ? tmp : "/tmp");
	if (mkdtemp(f->dir) == NULL)
		return -1;
	snprintf(f->path, sizeof(f->path), "%s/t.db", f->dir);
	*state = f;
	return 0;
}

static int
teardown(void **state)
{
	struct fixture	*f = *state;
	char		 cmd[400];

	snprintf(cmd, sizeof(cmd), "rm -rf '%s'", f->dir);
	if (system(cmd) != 0)
		return -1;
	free(f);
	return 0;
}

static int64_t
add_trial(struct store *st, int64_t cid, int seq, const char *method)
{
	struct store_trial	tr;

	memset(&tr, 0, sizeof(tr));
	tr.st_campaign_id = cid;
	tr.st_seq = seq;
	snprintf(tr.st_method, sizeof(tr.st_method), "%s", method);
	tr.st_speed_mm_s = 1;
	tr.st_stroke_mm = 5;
	tr.st_depth_mm = 70;
	tr.st_hold_s = 30;
	assert_int_equal(store_trial_insert(st, &tr), 0);
	return tr.st_id;
}

static void
test_store_open_creates_schema_and_reopens(void **state)
{
	struct fixture	*f = *state;
	struct store	*st = NULL;
	char		 err[STORE_ERR_LEN], status[16];
	int64_t		 id;

	assert_int_equal(store_open(&st, f->path, err), 0);
	assert_int_equal(store_begin(st), 0);
	id = store_campaign_insert(st, "c", NULL, "{}");
	assert_true(id > 0);
	assert_int_equal(store_commit(st), 0);
	store_close(st);
	/* Re-open: the schema is there, the row too. */
	assert_int_equal(store_open(&st, f->path, err), 0);
	assert_int_equal(store_campaign_get_status(st, id, status), 1);
	assert_string_equal(status, "queued");
	store_close(st);
	store_close(NULL);	/* safe */
}

static void
test_store_open_unwritable_names_the_file(void **state)
{
	struct store	*st = (struct store *)1;
	char		 err[STORE_ERR_LEN];

	(void)state;
	assert_int_equal(store_open(&st, "/nonexistent-dir/x.db", err), -1);
	assert_null(st);
	assert_non_null(strstr(err, "/nonexistent-dir/x.db"));
}

static void
test_store_sample_never_reused(void **state)
{
	struct fixture	*f = *state;
	struct store	*st;
	char		 err[STORE_ERR_LEN];
	int64_t		 cid, t1, t2;

	assert_int_equal(store_open(&st, f->path, err), 0);
	assert_int_equal(store_begin(st), 0);
	assert_int_equal(store_sample_insert(st, "s-1", "sim0", "simulator",
	    NULL, 0), 0);
	assert_int_equal(store_sample_insert(st, "s-1", "sim0", "simulator",
	    NULL, 0), 1);
	cid = store_campaign_insert(st, "c", NULL, "{}");
	t1 = add_trial(st, cid, 0, "direct");
	t2 = add_trial(st, cid, 1, "direct");
	assert_int_equal(store_trial_start(st, t1, "sim0", "s-1", 0), 0);
	/* The UNIQUE constraint refuses a second trial on the sample. */
	assert_int_equal(store_trial_start(st, t2, "sim0", "s-1", 0), -1);
	assert_int_equal(store_commit(st), 0);
	store_close(st);
}

static void
test_store_trial_life_and_series(void **state)
{
	struct fixture			*f = *state;
	struct store			*st, *ro;
	struct store_series		 ss;
	struct store_trial_result	 res;
	struct store_trial		 next;
	char				 err[STORE_ERR_LEN];
	double				 x[STORE_NGRID], y[STORE_NGRID];
	double				 pos[4] = { 1, 2, 3, 4 }, vel[4] = { 0 };
	int64_t				 cid, tid;
	int				 i, total, done;

	assert_int_equal(store_open(&st, f->path, err), 0);
	assert_int_equal(store_begin(st), 0);
	cid = store_campaign_insert(st, "c", "op", "{}");
	tid = add_trial(st, cid, 0, "reciprocal");
	assert_int_equal(store_trial_next_pending(st, cid, &next), 1);
	assert_true(next.st_id == tid);
	assert_int_equal(store_sample_insert(st, "s-2", "sim0", "simulator",
	    NULL, 5), 0);
	assert_int_equal(store_trial_start(st, tid, "sim0", "s-2", 10), 0);
	assert_int_equal(store_trial_tare(st, tid, 0.5), 0);
	assert_int_equal(store_trial_phase(st, tid, "insert", 100), 0);
	for (i = 0; i < 1000; i++)
		assert_int_equal(store_force(st, tid, (uint64_t)i,
		    100 + i * 1000000, 0.5 + i * 0.001, 7, 0), 0);
	/* The same seq again is a duplicate, refused. */
	assert_int_equal(store_force(st, tid, 5, 0, 1.0, 7, 0), 1);
	for (i = 0; i < STORE_NGRID; i++)
		x[i] = y[i] = i;
	assert_int_equal(store_displacement(st, tid, 0, 200, x, y, 7, 0), 0);
	assert_int_equal(store_segment_state(st, tid, 300, pos, vel), 0);
	assert_int_equal(store_trial_phase(st, tid, "hold", 400), 0);
	memset(&res, 0, sizeof(res));
	res.tr_n_force = 1000;
	res.tr_peak_force_n = 0.999;
	res.tr_work_mj = NAN;
	res.tr_x53_peak_mm = res.tr_x53_relax_mm = NAN;
	res.tr_x53_plateau_mm = NAN;
	res.tr_cut_start_ns = res.tr_relax_start_ns = -1;
	assert_int_equal(store_trial_finish(st, tid, "completed", NULL, 900,
	    &res), 0);
	assert_int_equal(store_audit(st, "tp", "pause", cid, tid, "note",
	    "202 ok"), 0);
	assert_int_equal(store_commit(st), 0);
	assert_int_equal(store_trial_counts(st, cid, &total, &done), 0);
	assert_int_equal(total, 1);
	assert_int_equal(done, 1);
	assert_int_equal(store_trial_done_of(st, cid, 0), 1);
	assert_int_equal(store_trial_next_pending(st, cid, &next), 0);

	/* A read-only connection beside the writer sees it all. */
	assert_int_equal(store_open_readonly(&ro, f->path, err), 0);
	assert_int_equal(store_series_load(ro, tid, &ss), 0);
	assert_int_equal((int)ss.ss_nforce, 1000);
	assert_true(fabs(ss.ss_force_n[0] - 0.0) < 1e-12);	/* tared */
	assert_true(fabs(ss.ss_force_n[999] - 0.999) < 1e-9);
	assert_int_equal((int)ss.ss_nprobe, 1);
	assert_true(fabs(ss.ss_probe_mm[0] - 2.5) < 1e-12);
	assert_int_equal((int)ss.ss_ndisp, 1);
	assert_true(ss.ss_x53_mm[0] == 4 * 6 + 2);		/* x_5_3 */
	assert_true(ss.ss_insert_ns == 100 && ss.ss_hold_ns == 400);
	store_series_free(&ss);
	store_close(ro);
	store_close(st);
}

static void
test_store_interrupted_and_delete(void **state)
{
	struct fixture	*f = *state;
	struct store	*st;
	char		 err[STORE_ERR_LEN], status[16];
	int64_t		 c1, c2, tid;

	assert_int_equal(store_open(&st, f->path, err), 0);
	assert_int_equal(store_begin(st), 0);
	c1 = store_campaign_insert(st, "a", NULL, "{}");
	c2 = store_campaign_insert(st, "b", NULL, "{}");
	tid = add_trial(st, c1, 0, "direct");
	assert_int_equal(store_sample_insert(st, "s-3", "r", "simulator", NULL,
	    0), 0);
	assert_int_equal(store_trial_start(st, tid, "r", "s-3", 0), 0);
	assert_int_equal(store_campaign_status(st, c1, "running", NULL), 0);
	assert_int_equal(store_trial_mark_interrupted(st, c1), 1);
	assert_int_equal(store_campaign_delete_queued(st, c1), 0);
	assert_int_equal(store_campaign_delete_queued(st, c2), 1);
	assert_int_equal(store_campaign_get_status(st, c2, status), 0);
	assert_int_equal(store_commit(st), 0);
	store_close(st);
}

int
main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test_setup_teardown(
		    test_store_open_creates_schema_and_reopens, setup, teardown),
		cmocka_unit_test(test_store_open_unwritable_names_the_file),
		cmocka_unit_test_setup_teardown(test_store_sample_never_reused,
		    setup, teardown),
		cmocka_unit_test_setup_teardown(test_store_trial_life_and_series,
		    setup, teardown),
		cmocka_unit_test_setup_teardown(test_store_interrupted_and_delete,
		    setup, teardown),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
