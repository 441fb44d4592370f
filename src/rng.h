/* rng.h: counter-based random numbers.
 * A value is a pure function of (seed, stream, index), so it does not depend on
 * the order in which grains are visited or on the number of threads. */
#ifndef ESH_RNG_H
#define ESH_RNG_H

#include <stdint.h>

/* SplitMix64 finaliser: a bijective 64-bit mix with full avalanche. */
static inline uint64_t rng_mix(uint64_t z)
{
    z += 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

/* 64 random bits for (seed, stream, index). */
static inline uint64_t rng_bits(uint64_t seed, uint64_t stream, uint64_t index)
{
    return rng_mix(rng_mix(rng_mix(seed) ^ stream) ^ index);
}

/* Uniform double in [0, 1) with 53 random bits. */
static inline double rng_uniform(uint64_t seed, uint64_t stream, uint64_t index)
{
    return (double)(rng_bits(seed, stream, index) >> 11) * 0x1p-53;
}

/* Streams: one per use, so that adding a use never shifts another's numbers. */
enum {
    RNG_RADIUS = 1,
    RNG_POS_X,
    RNG_POS_Y,
    RNG_VEL_X,
    RNG_VEL_Y,
    RNG_SHUFFLE,
    RNG_BOOTSTRAP,
};

#endif
