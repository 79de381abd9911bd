/* packet_avx512.c -- the AVX-512 packets that gather (Intel CPUs with AVX-512). */
#include "packet.h"

#if WCAST__AVX512
DEFINE_PACKET_ISA(avx512, WCAST__AVX512_ATTR)
#else
/* (ISO C wants a declaration in every translation unit) */
typedef int wcast__packet_avx512_unused;
#endif
