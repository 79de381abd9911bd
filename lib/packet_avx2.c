/* packet_avx2.c -- the AVX2 packets that gather (Intel CPUs without AVX-512). */
#include "packet.h"

#if WCAST__AVX2
DEFINE_PACKET_ISA(avx2, WCAST__AVX2_ATTR)
#else
/* (ISO C wants a declaration in every translation unit) */
typedef int wcast__packet_avx2_unused;
#endif
