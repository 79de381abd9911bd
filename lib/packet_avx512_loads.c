/* packet_avx512_loads.c -- the AVX-512 packets that load lane by lane (AMD Zen 4
 * and 5, whose gathers are microcode). */
#include "packet.h"

#if WCAST__AVX512
DEFINE_PACKET_ISA(avx512_loads, WCAST__AVX512_ATTR)
#else
/* (ISO C wants a declaration in every translation unit) */
typedef int wcast__packet_avx512_loads_unused;
#endif
