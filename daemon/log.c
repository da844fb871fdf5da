/*
 * log.c -- write diagnostics to stderr with the wall time and program name.
 *
 * Owns the process's log settings: one file-local struct, set once at
 * start-up by log_init() before any thread starts, read-only afterwards.
 * stdio's own locking keeps lines from different threads whole.
 */
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "log.h"

static struct {
	enum log_level	 max;
	const char	*prog;
} log_cfg = { LOG_L_INFO, "probed" };

void
log_init(enum log_level max, const char *progname)
{
	log_cfg.max = max;
	if (progname != NULL)
		log_cfg.prog = progname;
}

static void
log_vemit(enum log_level lvl, const char *fmt, va_list ap)
{
	static const char *const lvl_names[] = { "warn", "info", "debug" };
	struct timespec	ts;
	struct tm	tm;
	char		line[1024], when[32];

	if (lvl > log_cfg.max)
		return;
	clock_gettime(CLOCK_REALTIME, &ts);
	gmtime_r(&ts.tv_sec, &tm);
	strftime(when, sizeof(when), "%H:%M:%S", &tm);
	vsnprintf(line, sizeof(line), fmt, ap);
	fprintf(stderr, "%s.%03ld %s %s: %s\n", when, ts.tv_nsec / 1000000,
	    log_cfg.prog, lvl_names[lvl], line);
}

void
log_warnx(const char *fmt, ...)
{
	va_list	ap;

	va_start(ap, fmt);
	log_vemit(LOG_L_WARN, fmt, ap);
	va_end(ap);
}

void
log_info(const char *fmt, ...)
{
	va_list	ap;

	va_start(ap, fmt);
	log_vemit(LOG_L_INFO, fmt, ap);
	va_end(ap);
}

void
log_debug(const char *fmt, ...)
{
	va_list	ap;

	va_start(ap, fmt);
	log_vemit(LOG_L_DEBUG, fmt, ap);
	va_end(ap);
}
