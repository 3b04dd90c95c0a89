// Two empty functions around the work of one control tick that is measured: the QEMU instruction-count plugin
// (tests/firmware/plugin/fcount.c) counts what runs from the entry of the first to the entry of the second.
// They cost a call and a return each, also on the real board, which is cheaper than two builds.
#pragma once

extern "C" {
void bench_tick_begin();
void bench_tick_end();
// Around one whole control tick in the self-test image's tick bench (firmware/test/tick_bench.hpp): codec,
// validation, core step and host-link encode. Contains one pair of the core-only markers above.
void bench_full_tick_begin();
void bench_full_tick_end();
}
