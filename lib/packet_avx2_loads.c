/* packet_avx2_loads.c -- the AVX2 packets that load lane by lane (AMD CPUs
 * before Zen 4, whose gathers are microcode). */
#include "packet.h"

#if WCAST__AVX2
DEFINE_PACKET_ISA(avx2_loads, WCAST__AVX2_ATTR)
#else
/* (ISO C wants a declaration in every translation unit) */
typedef int wcast__packet_avx2_loads_unused;
#endif
