/*
 * dbfile.c -- hold the database file: exclusively for as long as the
 * daemon runs, and notice when its path no longer names the file held.
 *
 * Owns struct dbfile: one descriptor of the database file, open for the
 * daemon's life.  Design notes:
 * (1) The lock is flock(2) LOCK_EX on that descriptor, taken before SQLite
 *     opens the file: a second probed on the same file (under any path,
 *     hard link or symlink: the lock is on the inode) is refused before it
 *     reads or writes anything.  SQLite's own locks are fcntl(2) byte-range
 *     locks, which Linux keeps apart from flock locks, so readers such as
 *     sqlite3(1) and our HTTP connections are not affected.
 * (2) The holder's pid comes from /proc/locks, which lists every flock lock
 *     with its pid and inode: no pid file that a crash could leave stale.
 *     Where /proc/locks says nothing the message says "pid unknown".
 * (3) dbfile_check() compares the inode held with the one the path names.
 *     An unlinked file stays writable through SQLite's descriptors, so
 *     without this check trials "complete" into a file nobody can open.
 */
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/types.h>

#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "dbfile.h"

struct dbfile {
	int	df_fd;
	dev_t	df_dev;
	ino_t	df_ino;
	char	df_path[4096];
};

/* (2): the pid holding a flock on (dev, ino), or -1. */
static long
dbfile_holder(dev_t dev, ino_t ino)
{
	FILE		*f;
	char		 line[256], kind[16];
	unsigned int	 maj, min;
	uintmax_t	 inode;
	long		 pid, found = -1;

	if ((f = fopen("/proc/locks", "r")) == NULL)
		return -1;
	while (fgets(line, sizeof(line), f) != NULL) {
		/* "1: FLOCK  ADVISORY  WRITE 4242 08:01:123456 0 EOF" */
		if (strstr(line, "->") != NULL)
			continue;	/* a waiter, not the holder */
		if (sscanf(line, "%*d: %15s %*s %*s %ld %x:%x:%ju", kind, &pid,
		    &maj, &min, &inode) != 5)
			continue;
		if (strcmp(kind, "FLOCK") == 0 && maj == major(dev) &&
		    min == minor(dev) && inode == (uintmax_t)ino) {
			found = pid;
			break;
		}
	}
	fclose(f);
	return found;
}

int
dbfile_open(struct dbfile **out, const char *path, char *err, size_t errlen)
{
	struct dbfile	*df = NULL;
	struct stat	 sb;
	long		 pid;

	*out = NULL;
	if ((df = calloc(1, sizeof(*df))) == NULL) {
		snprintf(err, errlen, "database %s: out of memory", path);
		return -1;
	}
	df->df_fd = -1;
	if (strlen(path) >= sizeof(df->df_path)) {
		snprintf(err, errlen, "database %.200s...: path too long", path);
		goto fail;
	}
	snprintf(df->df_path, sizeof(df->df_path), "%s", path);
	if ((df->df_fd = open(path, O_RDWR | O_CREAT | O_CLOEXEC, 0644)) ==
	    -1) {
		snprintf(err, errlen, "database %s: cannot open: %s%s", path,
		    strerror(errno), errno == ENOENT ?
		    " (does its directory exist?)" : "");
		goto fail;
	}
	if (fstat(df->df_fd, &sb) == -1) {
		snprintf(err, errlen, "database %s: %s", path, strerror(errno));
		goto fail;
	}
	if (!S_ISREG(sb.st_mode)) {
		snprintf(err, errlen, "database %s: not a regular file", path);
		goto fail;
	}
	df->df_dev = sb.st_dev;
	df->df_ino = sb.st_ino;
	/* (1) */
	if (flock(df->df_fd, LOCK_EX | LOCK_NB) == -1) {
		if (errno != EWOULDBLOCK) {
			snprintf(err, errlen, "database %s: cannot lock: %s",
			    path, strerror(errno));
			goto fail;
		}
		if ((pid = dbfile_holder(sb.st_dev, sb.st_ino)) > 0)
			snprintf(err, errlen, "database %s is in use by another "
			    "probed (pid %ld); one daemon per database", path,
			    pid);
		else
			snprintf(err, errlen, "database %s is in use by another "
			    "process (pid unknown); one daemon per database",
			    path);
		goto fail;
	}
	*out = df;
	return 0;
fail:
	dbfile_close(df);
	return -1;
}

int
dbfile_check(const struct dbfile *df, char *why, size_t len)
{
	struct stat	sb, held;

	/* (3) */
	if (stat(df->df_path, &sb) == 0) {
		if (sb.st_dev != df->df_dev || sb.st_ino != df->df_ino) {
			snprintf(why, len, "the path now names another file "
			    "(the database was replaced while in use)");
			return -1;
		}
		return 0;
	}
	if (errno == ENOENT || errno == ENOTDIR ||
	    (fstat(df->df_fd, &held) == 0 && held.st_nlink == 0)) {
		snprintf(why, len, "the file was deleted (or moved away) while "
		    "in use");
		return -1;
	}
	return 0;	/* cannot tell (EACCES, EIO...): not a verdict */
}

void
dbfile_close(struct dbfile *df)
{
	if (df == NULL)
		return;
	if (df->df_fd != -1)
		close(df->df_fd);
	free(df);
}
