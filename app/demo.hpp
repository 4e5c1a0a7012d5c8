// `glint demo`: the pipeline on a built-in example signal.
#pragma once

#include <ostream>

namespace glint::app {

// Generates the example signal in-process, runs it through the same
// Detector as `glint detect`, and prints measured against true values.
// Returns an exit code.
int run_demo(std::ostream& out, std::ostream& err);

}  // namespace glint::app
