/*
 * ids.c -- draw the contract's random ids.  A new id per daemon start and
 * per rig start; 0 is reserved for "none yet".
 */
#include <stdio.h>
#include <unistd.h>

#include <dds/dds.h>

#include "ids.h"

uint64_t
ids_random(void)
{
	uint64_t	 v = 0;
	FILE		*f;

	if ((f = fopen("/dev/urandom", "rb")) != NULL) {
		if (fread(&v, sizeof(v), 1, f) != 1)
			v = 0;
		fclose(f);
	}
	if (v == 0)
		v = (uint64_t)dds_time() ^ ((uint64_t)getpid() << 32);
	return v != 0 ? v : 1;
}
