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
// The "codec + SHC + gravity" of one tick, in DxlJointBus (firmware/app/dxl_joint_bus.hpp): from
// bench_codec_begin (the Sync Read decode starts) to bench_codec_end (the Sync Write is encoded and handed to
// the bus), not counting from bench_codec_pause to bench_tick_begin (validation) and from bench_tick_end to
// bench_codec_resume (the current checks, the stage watchdog); the plugin's pause= and resume= markers.
void bench_codec_begin();
void bench_codec_pause();
void bench_codec_resume();
void bench_codec_end();
}
