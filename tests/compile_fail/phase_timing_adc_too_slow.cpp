// Must NOT compile: a 5-tick cycle at 250 kHz is 20 µs, shorter than one ADC
// conversion (13 ADC clocks at 250 kHz = 52 µs). A wrong timing is a compile
// error, not a robot whose samples are garbage (ctest checks the message).
#include "glint/phase_scheduler.hpp"

glint::PhaseScheduler<glint::PhaseTiming<250000u, 3, 2, 250000u> > s;
