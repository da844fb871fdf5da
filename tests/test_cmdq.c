/*
 * test_cmdq.c -- the command queue between HTTP threads and the main loop
 * (daemon/cmdq.c), with real threads: a command is carried out once or not
 * at all; one not taken in time is cancelled, its caller told, and the
 * loop never sees it; a taken one is answered; deadlines are monotonic.
 */
#include <pthread.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include "cmdq.h"

struct told {
	pthread_mutex_t	t_mtx;
	int		t_n;
};

static void
told(void *arg)
{
	struct told	*t = arg;

	pthread_mutex_lock(&t->t_mtx);
	t->t_n++;
	pthread_mutex_unlock(&t->t_mtx);
}

static int
told_n(struct told *t)
{
	int	n;

	pthread_mutex_lock(&t->t_mtx);
	n = t->t_n;
	pthread_mutex_unlock(&t->t_mtx);
	return n;
}

static struct probed *
new_pd(void)
{
	struct probed	*pd = calloc(1, sizeof(*pd));

	assert_non_null(pd);
	assert_int_equal(cmdq_init(&pd->pd_cmdq), 0);
	return pd;
}

/* Not taken in time: cancelled, told once, never seen by the loop. */
static void
test_cancelled(void **state)
{
	struct probed		*pd = new_pd();
	struct told		 t = { PTHREAD_MUTEX_INITIALIZER, 0 };
	struct probed_cmd	 cmd, got;
	struct probed_reply	 r;
	struct probed_call	*call;
	int			 i;

	(void)state;
	memset(&cmd, 0, sizeof(cmd));
	cmd.pcmd_type = PROBED_CMD_PAUSE;
	cmd.pcmd_spec = strdup("freed by the queue");
	assert_int_equal(probed_call_async(pd, &cmd, told, &t, 50, &call), 0);
	assert_int_equal(probed_call_result(call, &r), 1);	/* not yet */
	/* The deadline passes (monotonic): expire until it is cancelled. */
	for (i = 0; i < 2000 && told_n(&t) == 0; i++) {
		(void)cmdq_expire(&pd->pd_cmdq);
		usleep(1000);
	}
	assert_int_equal(told_n(&t), 1);
	assert_int_equal(probed_call_result(call, &r), -1);
	assert_int_equal(r.pr_status, 503);
	assert_non_null(strstr(r.pr_detail, "not carried out"));
	(void)cmdq_expire(&pd->pd_cmdq);
	assert_int_equal(told_n(&t), 1);			/* once */
	assert_int_equal(cmdq_take(&pd->pd_cmdq, &got), 0);	/* never seen */
	probed_call_release(call);
	cmdq_destroy(&pd->pd_cmdq);
	free(pd);
}

/* Taken before its deadline: carried out and answered, even late. */
static void
test_taken(void **state)
{
	struct probed		*pd = new_pd();
	struct told		 t = { PTHREAD_MUTEX_INITIALIZER, 0 };
	struct probed_cmd	 cmd, got;
	struct probed_reply	 r, ans;
	struct probed_call	*call;

	(void)state;
	memset(&cmd, 0, sizeof(cmd));
	cmd.pcmd_type = PROBED_CMD_RESUME;
	cmd.pcmd_id = 42;
	assert_int_equal(probed_call_async(pd, &cmd, told, &t, 10000, &call),
	    0);
	assert_int_equal(cmdq_take(&pd->pd_cmdq, &got), 1);
	assert_int_equal(got.pcmd_id, 42);
	/* past any deadline, a taken command is not cancelled */
	(void)cmdq_expire(&pd->pd_cmdq);
	assert_int_equal(told_n(&t), 0);
	memset(&ans, 0, sizeof(ans));
	ans.pr_status = 202;
	cmdq_answer(&got, &ans);
	assert_int_equal(told_n(&t), 1);
	assert_int_equal(probed_call_result(call, &r), 0);
	assert_int_equal(r.pr_status, 202);
	probed_call_release(call);
	cmdq_destroy(&pd->pd_cmdq);
	free(pd);
}

/* A closed queue answers what waits with 503 and refuses more. */
static void
test_closed(void **state)
{
	struct probed		*pd = new_pd();
	struct told		 t = { PTHREAD_MUTEX_INITIALIZER, 0 };
	struct probed_cmd	 cmd;
	struct probed_reply	 r;
	struct probed_call	*call;

	(void)state;
	memset(&cmd, 0, sizeof(cmd));
	cmd.pcmd_type = PROBED_CMD_ABORT;
	assert_int_equal(probed_call_async(pd, &cmd, told, &t, 10000, &call),
	    0);
	cmdq_close(&pd->pd_cmdq);
	assert_int_equal(told_n(&t), 1);
	assert_int_equal(probed_call_result(call, &r), 0);
	assert_int_equal(r.pr_status, 503);
	probed_call_release(call);
	assert_int_equal(probed_post(pd, &cmd), -1);
	cmdq_destroy(&pd->pd_cmdq);
	free(pd);
}

int
main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_cancelled),
		cmocka_unit_test(test_taken),
		cmocka_unit_test(test_closed),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
