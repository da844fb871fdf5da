/*
 * rng.c -- the simulator's random numbers: splitmix64 streams keyed by
 * (seed, sample index, stream), so every draw is reproducible from the seed
 * and independent of the order in which samples are loaded.
 *
 * Owns nothing; a struct rng is a plain value.
 */
#include <math.h>
#include <stdint.h>

#include "model_int.h"

static uint64_t
rng_mix(uint64_t z)
{
	z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
	z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
	return z ^ (z >> 31);
}

void
rng_seed(struct rng *r, uint64_t seed, uint64_t index, uint64_t stream)
{
	r->r_state = rng_mix(seed ^ rng_mix(index * 0x9e3779b97f4a7c15ULL +
	    rng_mix(stream + 0x632be59bd9b4e019ULL)));
	r->r_have = 0;
	r->r_spare = 0;
}

uint64_t
rng_next(struct rng *r)
{
	r->r_state += 0x9e3779b97f4a7c15ULL;
	return rng_mix(r->r_state);
}

double
rng_uniform(struct rng *r)
{
	/* 53 random bits, never 0 or 1. */
	return ((double)(rng_next(r) >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

/* Marsaglia's polar method; the pair's second value is kept for the next call. */
double
rng_gauss(struct rng *r)
{
	double	u, v, s, f;

	if (r->r_have) {
		r->r_have = 0;
		return r->r_spare;
	}
	do {
		u = 2.0 * rng_uniform(r) - 1.0;
		v = 2.0 * rng_uniform(r) - 1.0;
		s = u * u + v * v;
	} while (s >= 1.0 || s == 0.0);
	f = sqrt(-2.0 * log(s) / s);
	r->r_spare = v * f;
	r->r_have = 1;
	return u * f;
}

double
rng_lognormal1(struct rng *r, double cv)
{
	double	s, z;

	z = rng_gauss(r);	/* always drawn: keeps the stream aligned */
	if (cv <= 0)
		return 1.0;
	s = sqrt(log(1.0 + cv * cv));
	return exp(s * z - 0.5 * s * s);
}
