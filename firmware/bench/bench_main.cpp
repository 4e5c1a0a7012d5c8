// bench_main.cpp - the AVR bench image (ATmega88 / ATmega328P at 8 MHz).
//
// Built twice (firmware/bench/CMakeLists.txt):
//   bench_pipeline.elf  GLINT_BENCH_PIPELINE=1: two glint::WheelChannel<>
//                       (left, right) fed the stored signal, one update() per
//                       wheel and sample, each call framed by the debug pin.
//   bench_baseline.elf  GLINT_BENCH_PIPELINE=0: the same image without the
//                       channels and their calls (same signal, same loop, same
//                       pin toggles, same result record).
// So, per section (avr-size -A):
//   flash of the two-wheel pipeline = (.text+.data)[pipeline] - (.text+.data)[baseline]
//   static RAM                     = (.data+.bss)[pipeline]  - (.data+.bss)[baseline]
// and the cycles per update() = (fall - rise of PB0)[pipeline] - (fall - rise)[baseline],
// measured by firmware/bench-avr/harness.c in simavr.
//
// Nothing runs from interrupts here: the bench calls update() from the main
// loop with interrupts off, so no ISR can land in a window. (In the robot
// firmware the call sits in the ADC/timer ISR; the ISR entry/exit is the
// firmware's cost, not the core's, and is not in this number.)
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/pgmspace.h>
#include <avr/sleep.h>
#include <stdint.h>

#include "bench_run.hpp"

#ifndef GLINT_BENCH_PIPELINE
#error "define GLINT_BENCH_PIPELINE to 1 (pipeline image) or 0 (baseline image)"
#endif

// The record the harness reads (symbol looked up in the ELF). Zeroed by the
// C runtime (.bss) before main.
extern "C" {
glint_bench_result glint_bench_result_record;
}

// Stack high-water mark: before the C runtime even sets up (.init1 runs right
// after reset, before .init2 sets SP and clears r1), fill RAM from _end (end
// of .data/.bss/.noinit) up to __stack (RAMEND) with GLINT_BENCH_STACK_PAINT.
// Nothing but the stack writes there afterwards (no heap), so at the end the
// lowest address that no longer holds the paint is the deepest the stack got;
// the harness reads it from simavr's RAM. Same code in both images.
extern "C" void glint_bench_paint_stack() __attribute__((naked, used, section(".init1")));
extern "C" void glint_bench_paint_stack() {
  __asm__ __volatile__(
      "ldi r30, lo8(_end)\n\t"
      "ldi r31, hi8(_end)\n\t"
      "ldi r24, %[paint]\n\t"
      "ldi r25, hi8(__stack)\n\t"
      "rjmp 2f\n"
      "1: st Z+, r24\n"
      "2: cpi r30, lo8(__stack)\n\t"
      "cpc r31, r25\n\t"
      "brlo 1b\n\t"
      "breq 1b\n\t" ::[paint] "M"(GLINT_BENCH_STACK_PAINT));
}

namespace glint {
namespace firmware {

// Hardware glue of the bench image, modm style: a static class, no state.
//   PB0      debug pin framing each timed call (harness watches it)
//   kSignal  the stored test signal in flash
class BenchBoard {
 public:
  static void initialize() {
    PORTB &= static_cast<uint8_t>(~_BV(PORTB0));
    DDRB |= _BV(DDB0);
  }
  static uint8_t sample(uint16_t k) { return pgm_read_byte(&bench::kSignal[k]); }

  // Single-instruction set/clear (SBI/CBI, 2 cycles each, no register
  // touched) so the probe's own cost is a constant; the baseline image
  // measures it (empty window) and the harness subtracts it.
  static void probe_high() {
    __asm__ __volatile__("sbi %0, %1" ::"I"(_SFR_IO_ADDR(PORTB)), "I"(PORTB0) : "memory");
  }
  static void probe_low() {
    __asm__ __volatile__("cbi %0, %1" ::"I"(_SFR_IO_ADDR(PORTB)), "I"(PORTB0) : "memory");
  }
  static void materialize(uint8_t& adc, bool& driven) {
    (void)adc;  // already ordered: pgm_read_byte is a volatile asm, like SBI
    __asm__ __volatile__("" : "+r"(driven));
  }
  static void retire(uint8_t ev) { __asm__ __volatile__("" ::"r"(ev)); }

  // SLEEP with interrupts off: simavr ends the run ("cpu_Done"); on a real
  // chip the core just stays asleep.
  [[noreturn]] static void halt() {
    cli();
    set_sleep_mode(SLEEP_MODE_IDLE);
    sleep_enable();
    for (;;) sleep_cpu();
  }
};

#if !GLINT_BENCH_PIPELINE
// Baseline: no channels. update() is an empty asm that "produces" an event
// byte, so the loop, the event counting and the window are exactly those of
// the pipeline image minus the core. collect() is the pipeline's read-out
// loop (bench_run.hpp, PipelineOdometryT::collect) with the channels'
// accessors replaced by an empty asm that "produces" their values: the same
// loop and the same stores into the record, so the bench's record writing
// cancels in the flash difference, while everything the accessors compute
// and load (distance(): a 16x16 multiply and a 32/16 division, the state
// reads, stalled()'s bit test) stays the pipeline's. The fields it writes
// hold unspecified values in the baseline's record (only the pipeline's
// record is compared with the host).
struct NullOdometry {
  static void initialize() {}
  template <uint8_t W>
  static uint8_t update(uint8_t adc, bool driven) {
    uint8_t ev;
    __asm__ __volatile__("" : "=r"(ev) : "r"(adc), "r"(driven));
    return ev;
  }
  static void __attribute__((noinline)) collect(glint_bench_result& r) {
    for (uint8_t w = 0; w < 2; ++w) {
      uint32_t distance;
      uint16_t period, avg, rejected;
      uint8_t stalled;
      __asm__ __volatile__(""
                           : "=r"(distance), "=r"(period), "=r"(avg), "=r"(rejected), "=r"(stalled)
                           : "r"(w));
      r.distance[w] = distance;
      r.turns[w] = 0;
      r.period_q4[w] = period;
      r.period_avg_q4[w] = avg;
      r.rejected_q4[w] = rejected;
      r.stalled[w] = stalled;
    }
  }
};
using Odometry = NullOdometry;
#else
using Odometry = bench::PipelineOdometry;
#endif

}  // namespace firmware
}  // namespace glint

int main() {
  using glint::firmware::BenchBoard;
  BenchBoard::initialize();
  glint::bench::run<BenchBoard, glint::firmware::Odometry>(glint_bench_result_record);
  glint_bench_result_record.magic = GLINT_BENCH_MAGIC;
  BenchBoard::halt();
}
