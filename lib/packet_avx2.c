/* packet_avx2.c -- the AVX2 packets that gather (Intel CPUs without AVX-512). */
#include "packet.h"

#if WCAST__AVX2
DEFINE_PACKET_ISA(avx2, WCAST__AVX2_ATTR)

const packet_fn wcast__packet_avx2[4][8] = PACKET_ISA(avx2);
#else
/* (ISO C wants a declaration in every translation unit) */
typedef int wcast__packet_avx2_unused;
#endif
