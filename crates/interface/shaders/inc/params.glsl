// Frame parameters, one uniform block shared by every pass. Everything in
// it changes without a recompile; what changes code is a #define from the
// scene's generated code. The block is generated from its Rust definition;
// a test compares the two member by member in the compiled SPIR-V.
#ifndef PARAMS_GLSL
#define PARAMS_GLSL

// The uniform block `P` and the structs in it, generated from
// marcher-interface's blocks.rs (`Params`): std140, in rows of 16 bytes.
#include <generated/params.glsl>

// NaN or infinity, tested on the bits: drivers may fold isnan() and
// isinf() away under their fast-math assumptions, but not integer logic.
bool finiteValue(float x) {
    return (floatBitsToUint(x) & 0x7f800000u) != 0x7f800000u;
}

// A distance from a user's `Glsl` node that is NaN or infinite means no
// surface here: it becomes a large distance (so it never wins a union, nor
// gives its material), and the frame counts it (TALLY_NONFINITE_DISTANCES;
// the probe, which has no tally, does not).
#ifndef PROBE
#include <generated/tally.glsl>
#define NOTE_NONFINITE_DISTANCE() atomicAdd(tally[TALLY_NONFINITE_DISTANCES], 1u)
#else
#define NOTE_NONFINITE_DISTANCE()
#endif
// Whether this invocation met one (for the `nan` debug view).
bool g_met_nonfinite = false;
float userDistance(float d) {
    if (finiteValue(d)) {
        return d;
    }
    g_met_nonfinite = true;
    NOTE_NONFINITE_DISTANCE();
    return FAR;
}

// Counting distance evaluations, compiled in only when asked for, so that
// counting costs nothing otherwise. Every map function calls EVAL_COUNT().
#ifdef COUNT_EVALS
uint g_evals = 0u;
#define EVAL_COUNT() g_evals++
#else
#define EVAL_COUNT()
#endif

#endif
