/* bench_result.h - the record the AVR bench image leaves in RAM for the
 * harness (firmware/bench-avr/harness.c) and that the host reference
 * (host_reference.cpp) fills the same way. Plain C so both sides share it.
 *
 * The image defines one `glint_bench_result` (extern "C", so the harness finds
 * it by that symbol name in the ELF) and writes `magic` last: a record without
 * the magic means the image did not finish. Layout: naturally aligned, no
 * padding on AVR or x86-64 (checked below), little-endian on both. */
#ifndef GLINT_BENCH_RESULT_H
#define GLINT_BENCH_RESULT_H
#include <stdint.h>

#define GLINT_BENCH_MAGIC 0x544E4C47UL /* "GLNT" */
#define GLINT_BENCH_STACK_PAINT 0xC5   /* RAM above .bss is painted with this in .init1 */

enum { GLINT_BENCH_EV_PERIOD, GLINT_BENCH_EV_REJECTED, GLINT_BENCH_EV_STALL_START,
       GLINT_BENCH_EV_STALL_END, GLINT_BENCH_EV_KINDS };

struct glint_bench_result {
  uint32_t magic;                            /* GLINT_BENCH_MAGIC, written last */
  uint32_t distance[2];                      /* [0] left, [1] right: distance(), 20 um units */
  uint32_t turns[2];                         /* turns() */
  uint16_t period_q4[2];                     /* period_q4() at the end */
  uint16_t period_avg_q4[2];                 /* period_avg_q4() at the end */
  uint16_t rejected_q4[2];                   /* rejected_q4() at the end */
  uint16_t events[2][GLINT_BENCH_EV_KINDS];  /* how many update() calls returned each bit */
  uint16_t samples;                          /* samples per wheel fed */
  uint16_t calls;                            /* update() calls made, both wheels */
  uint8_t stalled[2];                        /* stalled() at the end */
  uint8_t pad[2];
};

#ifdef __cplusplus
static_assert(sizeof(glint_bench_result) == 56, "layout shared by image and harness");
#else
_Static_assert(sizeof(struct glint_bench_result) == 56, "layout shared by image and harness");
#endif

#if !defined(__AVR__)
#include <stdio.h>
/* One line, identical from the harness (read out of simavr RAM) and from the
 * host reference: firmware/bench-avr.sh compares the two lines verbatim. */
static inline void glint_bench_result_print(FILE* f, const struct glint_bench_result* r) {
  fprintf(f,
          "result: distance=%lu,%lu turns=%lu,%lu period_q4=%u,%u period_avg_q4=%u,%u "
          "rejected_q4=%u,%u events_L=%u/%u/%u/%u events_R=%u/%u/%u/%u stalled=%u,%u "
          "samples=%u calls=%u\n",
          (unsigned long)r->distance[0], (unsigned long)r->distance[1],
          (unsigned long)r->turns[0], (unsigned long)r->turns[1], r->period_q4[0],
          r->period_q4[1], r->period_avg_q4[0], r->period_avg_q4[1], r->rejected_q4[0],
          r->rejected_q4[1], r->events[0][0], r->events[0][1], r->events[0][2],
          r->events[0][3], r->events[1][0], r->events[1][1], r->events[1][2], r->events[1][3],
          r->stalled[0], r->stalled[1], r->samples, r->calls);
}
#endif
#endif
