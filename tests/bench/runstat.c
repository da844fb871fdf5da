/*
 * runstat.c -- run a command and report what it cost: wall time, user and
 * system CPU, and peak resident set size (the kernel's ru_maxrss, the same
 * figure as VmHWM in /proc/<pid>/status), for tests/bench/run-bench.
 *
 * Usage: runstat -o FILE command [args ...].  The command inherits stdin,
 * stdout and stderr; FILE gets "key=value" lines (wall_s, user_s, sys_s,
 * maxrss_kib, status).  Exits with the command's exit status (128 + signal
 * if it was killed).  Needs no package beyond libc (GNU time may be
 * missing on a fresh machine).
 */
#include <sys/resource.h>
#include <sys/time.h>
#include <sys/wait.h>

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static double
runstat_now_s(void)
{
	struct timespec	ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

int
main(int argc, char *argv[])
{
	struct rusage	 ru;
	const char	*out = NULL;
	FILE		*f;
	double		 t0, wall;
	pid_t		 pid;
	int		 ch, status, code;

	while ((ch = getopt(argc, argv, "+o:")) != -1) {
		switch (ch) {
		case 'o':
			out = optarg;
			break;
		default:
			goto usage;
		}
	}
	argc -= optind;
	argv += optind;
	if (out == NULL || argc < 1)
		goto usage;
	t0 = runstat_now_s();
	if ((pid = fork()) == -1) {
		fprintf(stderr, "runstat: fork: %s\n", strerror(errno));
		return 127;
	}
	if (pid == 0) {
		execvp(argv[0], argv);
		fprintf(stderr, "runstat: %s: %s\n", argv[0], strerror(errno));
		_exit(127);
	}
	while (wait4(pid, &status, 0, &ru) == -1) {
		if (errno != EINTR) {
			fprintf(stderr, "runstat: wait: %s\n", strerror(errno));
			return 127;
		}
	}
	wall = runstat_now_s() - t0;
	code = WIFEXITED(status) ? WEXITSTATUS(status) :
	    128 + WTERMSIG(status);
	if ((f = fopen(out, "w")) == NULL) {
		fprintf(stderr, "runstat: %s: %s\n", out, strerror(errno));
		return 127;
	}
	fprintf(f, "wall_s=%.3f\nuser_s=%.3f\nsys_s=%.3f\nmaxrss_kib=%ld\n"
	    "status=%d\n", wall, (double)ru.ru_utime.tv_sec +
	    (double)ru.ru_utime.tv_usec * 1e-6, (double)ru.ru_stime.tv_sec +
	    (double)ru.ru_stime.tv_usec * 1e-6, ru.ru_maxrss, code);
	fclose(f);
	return code;
usage:
	fprintf(stderr, "usage: runstat -o FILE command [args ...]\n");
	return 2;
}
