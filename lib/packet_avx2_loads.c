/* packet_avx2_loads.c -- the AVX2 packets that load lane by lane (AMD CPUs
 * before Zen 4, whose gathers are microcode). */
#include "packet.h"

#if WCAST__AVX2
DEFINE_PACKET_ISA(avx2_loads, WCAST__AVX2_ATTR)

const packet_fn wcast__packet_avx2_loads[4][8] = PACKET_ISA(avx2_loads);
#else
/* (ISO C wants a declaration in every translation unit) */
typedef int wcast__packet_avx2_loads_unused;
#endif
