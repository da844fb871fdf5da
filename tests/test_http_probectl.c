/*
 * test_http_probectl.c -- build/probectl against a real daemon: every
 * command, its output, and each documented exit status.  DDS domain 44,
 * port 18144; the safety stop on a second daemon with a low force limit,
 * DDS domain 49, port 18149.
 * resources: dds 44 49; http 18144 18149
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "test_http_util.h"

#define TEST_PORT	18144
#define TEST_DOMAIN	44

#define LIMIT_PORT	18149
#define LIMIT_DOMAIN	49

static struct th_daemon	td;

/*
 * Run cmd (a shell command line); its output and errors go to *out
 * (malloc'ed).  @retval the exit status
 */
static int
run(char **out, const char *cmd)
{
	char	*buf = NULL;
	size_t	 len = 0, cap = 0, n;
	FILE	*p;
	int	 st;

	p = popen(cmd, "r");
	assert_non_null(p);
	for (;;) {
		if (len + 4097 > cap) {
			buf = realloc(buf, cap = cap * 2 + 8192);
			assert_non_null(buf);
		}
		if ((n = fread(buf + len, 1, cap - len - 1, p)) == 0)
			break;
		len += n;
	}
	buf[len] = '\0';
	st = pclose(p);
	if (out != NULL)
		*out = buf;
	else
		free(buf);
	return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/*
 * Run probectl against d with its URL and token file and args (a shell
 * fragment).  @retval the exit status
 */
static int
ctl_at(const struct th_daemon *d, char **out, const char *fmt, va_list ap)
{
	char	 args[1024], cmd[2048 + PATH_MAX * 2];

	vsnprintf(args, sizeof(args), fmt, ap);
	snprintf(cmd, sizeof(cmd), "'%s/probectl' --url %s --token-file "
	    "'%s/token' %s 2>&1", d->td_bin, d->td_url, d->td_dir, args);
	return run(out, cmd);
}

static int __attribute__((format(printf, 2, 3)))
ctl(char **out, const char *fmt, ...)
{
	va_list	ap;
	int	rc;

	va_start(ap, fmt);
	rc = ctl_at(&td, out, fmt, ap);
	va_end(ap);
	return rc;
}

static int
setup(void **state)
{
	(void)state;
	return th_group_start(&td, TEST_PORT, TEST_DOMAIN,
	    "{\"name\":\"ctl test\",\"repeats\":1,\"hold_s\":2,"
	    "\"depth_mm\":10}");
}

static int
teardown(void **state)
{
	(void)state;
	th_stop(&td);
	return 0;
}

static void
test_probectl_status(void **state)
{
	char	*o;

	(void)state;
	assert_int_equal(ctl(&o, "status"), 0);
	assert_non_null(strstr(o, "idle"));
	assert_non_null(strstr(o, "last campaign 1"));
	free(o);
	assert_int_equal(ctl(&o, "status --json"), 0);
	assert_non_null(strstr(o, "\"state_version\""));
	free(o);
}

static void
test_probectl_campaign_submit_watch(void **state)
{
	char	 file[PATH_MAX + 16], *o;
	int	 i, done = 0;

	(void)state;
	snprintf(file, sizeof(file), "%s/c.json", td.td_dir);
	assert_int_equal(th_write_file(file, "{\"name\":\"from ctl\","
	    "\"repeats\":1,\"hold_s\":2,\"depth_mm\":10}"), 0);
	assert_int_equal(ctl(&o, "--operator bob campaign submit '%s'", file),
	    0);
	assert_non_null(strstr(o, "campaign 2 queued"));
	free(o);
	/* not a terminal: plain lines, one per state change, until idle */
	assert_int_equal(ctl(&o, "status --watch"), 0);
	assert_non_null(strstr(o, "idle"));
	free(o);
	/* the watch may have begun before the main loop took the campaign */
	for (i = 0; i < 600; i++) {	/* 60 s: a bound, not a wait */
		assert_int_equal(ctl(&o, "campaign show 2"), 0);
		done = strstr(o, ": completed") != NULL;
		free(o);
		if (done)
			break;
		th_sleep_ms(100);
	}
	assert_int_equal(ctl(&o, "campaign list"), 0);
	assert_non_null(strstr(o, "from ctl"));
	assert_non_null(strstr(o, "3/3"));
	free(o);
	assert_int_equal(ctl(&o, "campaign show 2"), 0);
	assert_non_null(strstr(o, "campaign 2 \"from ctl\": completed"));
	assert_non_null(strstr(o, "reciprocal"));
	free(o);
	assert_int_equal(ctl(&o, "audit --campaign 2"), 0);
	assert_non_null(strstr(o, "bob"));
	assert_non_null(strstr(o, "submit"));
	free(o);
	assert_int_equal(ctl(&o, "campaign submit - < '%s'", file), 0);
	free(o);
	assert_int_equal(ctl(&o, "status --watch"), 0);
	free(o);
}

static void
test_probectl_trials_export_summary(void **state)
{
	char	 file[PATH_MAX + 16], *o, line[256];
	FILE	*f;
	int	 n = 0;

	(void)state;
	assert_int_equal(ctl(&o, "trials list --campaign 1 --method direct"),
	    0);
	assert_non_null(strstr(o, "direct"));
	assert_null(strstr(o, "reciprocal"));
	free(o);
	assert_int_equal(ctl(&o, "trial show 1"), 0);
	assert_non_null(strstr(o, "\"peak_force_n\""));
	free(o);
	snprintf(file, sizeof(file), "%s/t1.csv", td.td_dir);
	assert_int_equal(ctl(NULL, "trial export 1 --csv --out '%s'", file), 0);
	f = fopen(file, "r");
	assert_non_null(f);
	assert_non_null(fgets(line, sizeof(line), f));
	assert_string_equal(line, "seq,t_ns,force_n\n");
	while (fgets(line, sizeof(line), f) != NULL)
		n++;
	fclose(f);
	assert_true(n > 1000);
	assert_int_equal(ctl(&o, "trial export 1 --json --series displacement "
	    "--points 10"), 0);
	assert_non_null(strstr(o, "\"x_5_3\""));
	free(o);
	assert_int_equal(ctl(&o, "summary 1"), 0);
	assert_non_null(strstr(o, "direct, 1 mm/s"));
	assert_non_null(strstr(o, "vs direct"));
	free(o);
	assert_int_equal(ctl(&o, "sample list"), 0);
	assert_non_null(strstr(o, "simulator"));
	free(o);
}

/* Each documented exit status, one case each. */
static void
test_probectl_exit_codes(void **state)
{
	static const struct {
		const char	*id, *args;
		int		 rc;
	} cases[] = {
		{ "ctl-1.1", "", 1 },
		{ "ctl-1.2", "frobnicate", 1 },
		{ "ctl-1.3", "campaign show", 1 },
		{ "ctl-1.4", "campaign show abc", 1 },
		{ "ctl-1.5", "--bogus status", 1 },
		{ "ctl-1.6", "trial export 1", 1 },
		{ "ctl-2.1", "--url http://127.0.0.1:1 status", 2 },
		{ "ctl-3.1", "campaign submit - < '%s/bad1.json'", 3 },
		{ "ctl-3.2", "campaign submit '%s/bad2.json'", 3 },
		{ "ctl-4.1", "campaign show 999", 4 },
		{ "ctl-4.2", "trial export 999 --csv", 4 },
		{ "ctl-4.3", "campaign abort 999", 4 },
		{ "ctl-5.1", "campaign delete 1", 5 },
		{ "ctl-5.2", "campaign resume 1", 5 },
		{ "ctl-5.3", "sample confirm gel-1 --prop recipe=10pct", 5 },
		{ "ctl-6.1", "--token-file /dev/null campaign pause 1", 6 },
		{ "ctl-8.1", "campaign submit /nonexistent.json", 8 },
		{ "ctl-8.2", "trial export 1 --csv --out /nonexistent/x.csv", 8 },
	};
	char	*o, path[PATH_MAX + 16], args[PATH_MAX + 128];
	size_t	 i;
	int	 rc;

	(void)state;
	snprintf(path, sizeof(path), "%s/bad1.json", td.td_dir);
	assert_int_equal(th_write_file(path, "{\"repeats\":0}"), 0);
	snprintf(path, sizeof(path), "%s/bad2.json", td.td_dir);
	assert_int_equal(th_write_file(path, "{"), 0);
	for (i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
		/* a %s in args is the test's directory */
		if (strstr(cases[i].args, "%s") != NULL)
			snprintf(args, sizeof(args), cases[i].args, td.td_dir);
		else
			snprintf(args, sizeof(args), "%s", cases[i].args);
		rc = ctl(&o, "%s", args);
		if (rc != cases[i].rc)
			fprintf(stderr, "%s: probectl %s: exit %d, not %d:\n%s\n",
			    cases[i].id, cases[i].args, rc, cases[i].rc, o);
		assert_int_equal(rc, cases[i].rc);
		free(o);
	}
}

static void
test_probectl_help(void **state)
{
	char	*o;

	(void)state;
	assert_int_equal(ctl(&o, "--help"), 0);
	assert_non_null(strstr(o, "exit status:"));
	assert_non_null(strstr(o, "trial export ID --csv|--json"));
	/* the environment and the token's search order */
	assert_non_null(strstr(o, "PROBED_URL"));
	assert_non_null(strstr(o, "  1. --token-file FILE\n  2. $PROBED_TOKEN\n"
	    "  3. ./probed.token"));
	assert_non_null(strstr(o, "4. /var/lib/probed/probed.token"));
	assert_non_null(strstr(o, "safety ack"));
	assert_non_null(strstr(o, "rig retract"));
	assert_non_null(strstr(o, "rig-s"));
	free(o);
}

/*
 * trials list: every column its own value.  One buffer used to be passed
 * for the stroke and X53 cells, so a reciprocal trial showed its stroke as
 * X53; "#" is the 1-based position (the API's seq + 1).
 */
static void
test_probectl_trials_columns(void **state)
{
	json_t		*v, *t;
	char		*o, *line, *save, want[64], cell[10][32];
	const char	*hdr = "id    camp  #    method       mm/s stroke status"
			    "            peak N   work mJ    X53 mm";
	size_t		 i;
	int		 rows = 0, recip = 0;

	(void)state;
	v = th_get_json(&td, "/trials?campaign=1&limit=1000", 200);
	assert_non_null(v);
	assert_int_equal(ctl(&o, "trials list --campaign 1"), 0);
	assert_memory_equal(o, hdr, strlen(hdr));
	line = strtok_r(o, "\n", &save);
	while ((line = strtok_r(NULL, "\n", &save)) != NULL) {
		assert_int_equal(sscanf(line, "%31s %31s %31s %31s %31s %31s "
		    "%31s %31s %31s %31s", cell[0], cell[1], cell[2], cell[3],
		    cell[4], cell[5], cell[6], cell[7], cell[8], cell[9]), 10);
		t = NULL;
		for (i = 0; i < json_array_size(json_object_get(v, "trials"));
		    i++) {
			t = json_array_get(json_object_get(v, "trials"), i);
			if (json_integer_value(json_object_get(t, "id")) ==
			    atoll(cell[0]))
				break;
			t = NULL;
		}
		assert_non_null(t);
		snprintf(want, sizeof(want), "%" JSON_INTEGER_FORMAT,
		    json_integer_value(json_object_get(t, "seq")) + 1);
		assert_string_equal(cell[2], want);
		assert_string_equal(cell[3], json_string_value(json_object_get(t,
		    "method")));
		if (json_is_number(json_object_get(t, "stroke_mm"))) {
			snprintf(want, sizeof(want), "%.1f", json_number_value(
			    json_object_get(t, "stroke_mm")));
			recip++;
		} else
			snprintf(want, sizeof(want), "-");
		assert_string_equal(cell[5], want);
		snprintf(want, sizeof(want), "%.4f", json_number_value(
		    json_object_get(t, "peak_force_n")));
		assert_string_equal(cell[7], want);
		snprintf(want, sizeof(want), "%.3f", json_number_value(
		    json_object_get(t, "work_mj")));
		assert_string_equal(cell[8], want);
		snprintf(want, sizeof(want), "%.3f", json_number_value(
		    json_object_get(t, "x53_peak_mm")));
		assert_string_equal(cell[9], want);
		rows++;
	}
	assert_int_equal(rows, 3);
	assert_int_equal(recip, 2);
	free(o);
	json_decref(v);
}

/*
 * No token anywhere: the 401 says where probectl looked.  PROBED_URL
 * stands in for --url.
 */
static void
test_probectl_token_search(void **state)
{
	char	cmd[PATH_MAX * 3 + 256], *o;

	(void)state;
	/* td_dir holds the populating run's probed.token: a directory without */
	snprintf(cmd, sizeof(cmd), "mkdir -p '%s/none' && cd '%s/none' && "
	    "env -u PROBED_TOKEN PROBED_URL=%s '%s/probectl' campaign pause 1 "
	    "2>&1", td.td_dir, td.td_dir, td.td_url, td.td_bin);
	assert_int_equal(run(&o, cmd), 6);
	assert_non_null(strstr(o, "no token found; looked at --token-file "
	    "(not given), $PROBED_TOKEN (unset), ./probed.token (No such file "
	    "or directory), /var/lib/probed/probed.token ("));
	free(o);
	/* a wrong token: which one was refused */
	snprintf(cmd, sizeof(cmd), "cd '%s/none' && PROBED_TOKEN=wrong "
	    "PROBED_URL=%s '%s/probectl' campaign pause 1 2>&1", td.td_dir,
	    td.td_url, td.td_bin);
	assert_int_equal(run(&o, cmd), 6);
	assert_non_null(strstr(o, "the token from $PROBED_TOKEN was refused"));
	free(o);
	snprintf(cmd, sizeof(cmd), "cd / && PROBED_URL=%s '%s/probectl' status "
	    "2>&1", td.td_url, td.td_bin);
	assert_int_equal(run(&o, cmd), 0);
	assert_non_null(strstr(o, "idle"));
	free(o);
}

/* rigs and rig retract on a daemon that may lack their routes. */
static void
test_probectl_rigs_retract(void **state)
{
	char	*o;
	int	 rc;

	(void)state;
	assert_int_equal(ctl(&o, "rigs"), 0);
	assert_non_null(strstr(o, "sim0"));
	assert_non_null(strstr(o, "simulated"));
	free(o);
	rc = ctl(&o, "rig retract --note 'test'");
	if (rc == 4)
		assert_non_null(strstr(o, "this daemon has no POST /rig/retract"));
	else	/* the route exists: done, or refused in this state */
		assert_true(rc == 0 || rc == 5);
	free(o);
}

static struct th_daemon	td2;	/* the low force limit */

static int __attribute__((format(printf, 2, 3)))
ctl2(char **out, const char *fmt, ...)
{
	va_list	ap;
	int	rc;

	va_start(ap, fmt);
	rc = ctl_at(&td2, out, fmt, ap);
	va_end(ap);
	return rc;
}

/* Start td2: build/probed --sim --realtime --force-limit 0.05. */
static void
start_limited(void)
{
	char	 prog[PATH_MAX + 16], http[32], dom[16], log[PATH_MAX + 16];
	char	 tok[PATH_MAX + 16];
	char	*argv[16];
	json_t	*v;
	int	 i, n = 0, idle = 0;

	memset(&td2, 0, sizeof(td2));
	curl_global_init(CURL_GLOBAL_DEFAULT);	/* th_stop() cleans up */
	td2.td_port = LIMIT_PORT;
	td2.td_domain = LIMIT_DOMAIN;
	th_build_dir(td2.td_bin);
	snprintf(td2.td_dir, sizeof(td2.td_dir), "/tmp/probed-test-XXXXXX");
	assert_non_null(mkdtemp(td2.td_dir));
	snprintf(td2.td_db, sizeof(td2.td_db), "%s/p.db", td2.td_dir);
	snprintf(td2.td_url, sizeof(td2.td_url), "http://127.0.0.1:%d",
	    LIMIT_PORT);
	snprintf(prog, sizeof(prog), "%s/probed", td2.td_bin);
	snprintf(http, sizeof(http), "127.0.0.1:%d", LIMIT_PORT);
	snprintf(dom, sizeof(dom), "%d", LIMIT_DOMAIN);
	snprintf(log, sizeof(log), "%s/probed.log", td2.td_dir);
	snprintf(tok, sizeof(tok), "%s/token", td2.td_dir);
	argv[n++] = prog;
	argv[n++] = (char *)"--sim";
	argv[n++] = (char *)"--realtime";
	argv[n++] = (char *)"--force-limit";
	argv[n++] = (char *)"0.05";
	argv[n++] = (char *)"--db";
	argv[n++] = td2.td_db;
	argv[n++] = (char *)"--http";
	argv[n++] = http;
	argv[n++] = (char *)"--domain";
	argv[n++] = dom;
	argv[n++] = (char *)"--token-file";
	argv[n++] = tok;
	argv[n] = NULL;
	td2.td_pid = th_spawn(argv, log);
	assert_true(td2.td_pid > 0);
	for (i = 0; i < 1200 && !idle; i++) {	/* 60 s on a busy machine */
		th_sleep_ms(50);
		if ((v = th_get_json(&td2, "/status", 200)) == NULL)
			continue;
		idle = strcmp(json_string_value(json_object_get(v, "state")),
		    "idle") == 0;
		json_decref(v);
	}
	assert_true(idle);
}

/*
 * A safety stop on a daemon with a 0.05 N force limit (the direct trial
 * passes it, about 8 s into the trial in real time): while running, status
 * names the trial by id and position and gives the ETA in rig seconds; at
 * the stop it says why and what to do; safety ack clears it, the campaign
 * waits for a resume, a second ack is refused (5).
 */
static void
test_probectl_safety_ack(void **state)
{
	char	 file[PATH_MAX + 16], *o = NULL;
	int	 i, seen = 0, running = 0;

	(void)state;
	start_limited();
	snprintf(file, sizeof(file), "%s/c.json", td2.td_dir);
	assert_int_equal(th_write_file(file, "{\"name\":\"trip\",\"repeats\":1,"
	    "\"hold_s\":1,\"depth_mm\":10,\"methods\":[{\"method\":"
	    "\"direct\"}]}"), 0);
	assert_int_equal(ctl2(&o, "campaign submit '%s'", file), 0);
	free(o);
	for (i = 0; i < 300 && !seen; i++) {
		assert_int_equal(ctl2(&o, "status"), 0);
		if (strstr(o, "running campaign 1") != NULL) {
			assert_non_null(strstr(o, "trial 1, 1 of 1 direct"));
			assert_non_null(strstr(o, " rig-s"));
			running = 1;
		}
		if (!(seen = strstr(o, "safety_stop") != NULL)) {
			free(o);
			th_sleep_ms(100);
		}
	}
	assert_true(seen);
	assert_true(running);
	assert_non_null(strstr(o, "\n  why: "));
	assert_non_null(strstr(o, "\n  next: probectl safety ack, then probectl "
	    "campaign resume 1"));
	free(o);
	assert_int_equal(ctl2(&o, "--operator carol safety ack --note "
	    "'probe checked'"), 0);
	assert_non_null(strstr(o, "safety stop acknowledged"));
	assert_non_null(strstr(o, "next: probectl campaign resume"));
	free(o);
	/* acknowledged: paused, and the next step is a resume */
	assert_int_equal(ctl2(&o, "status"), 0);
	assert_null(strstr(o, "safety_stop"));
	assert_non_null(strstr(o, "paused"));
	assert_non_null(strstr(o, "next: probectl campaign resume 1"));
	free(o);
	assert_int_equal(ctl2(&o, "safety ack"), 5);
	free(o);
	assert_int_equal(ctl2(&o, "audit"), 0);
	assert_non_null(strstr(o, "carol"));
	assert_non_null(strstr(o, "ack_safety"));
	assert_non_null(strstr(o, "probe checked"));
	free(o);
	assert_int_equal(ctl2(&o, "campaign abort 1"), 0);
	free(o);
	th_stop(&td2);
}

int
main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_probectl_status),
		cmocka_unit_test(test_probectl_campaign_submit_watch),
		cmocka_unit_test(test_probectl_trials_export_summary),
		cmocka_unit_test(test_probectl_exit_codes),
		cmocka_unit_test(test_probectl_help),
		cmocka_unit_test(test_probectl_trials_columns),
		cmocka_unit_test(test_probectl_token_search),
		cmocka_unit_test(test_probectl_rigs_retract),
		cmocka_unit_test(test_probectl_safety_ack),
	};

	return cmocka_run_group_tests(tests, setup, teardown);
}
