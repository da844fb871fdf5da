/*
 * test_http_probectl.c -- build/probectl against a real daemon: every
 * command, its output, and each documented exit status.  DDS domain 44,
 * port 18144.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "test_http_util.h"

#define TEST_PORT	18144
#define TEST_DOMAIN	44

static struct th_daemon	td;

/*
 * Run probectl with the daemon's URL and token file and args (a shell
 * fragment); its output goes to *out (malloc'ed).  @retval the exit status
 */
static int
ctl(char **out, const char *fmt, ...)
{
	char	 args[1024], cmd[2048 + PATH_MAX * 2];
	char	*buf = NULL;
	size_t	 len = 0, cap = 0, n;
	va_list	 ap;
	FILE	*p;
	int	 st;

	va_start(ap, fmt);
	vsnprintf(args, sizeof(args), fmt, ap);
	va_end(ap);
	snprintf(cmd, sizeof(cmd), "'%s/probectl' --url %s --token-file "
	    "'%s/token' %s 2>&1", td.td_bin, td.td_url, td.td_dir, args);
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
	free(o);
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
	};

	return cmocka_run_group_tests(tests, setup, teardown);
}
