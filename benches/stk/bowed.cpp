// STK's Bowed instrument (STK 4.6, Debian `libstk-dev`) rendering the same audio as the
// Rosin benchmarks: one bowed D3 (146.8 Hz), 48 kHz, mono, in 64-sample blocks.
//
// Built and run by benches/versus_stk.rs (`c++ -O2 … -lstk`) as a subprocess that times
// itself, so process start-up is not counted: it renders 1 s of warm-up, then
// `seconds` × 48 000 samples, and prints the CPU time of the timed part in nanoseconds
// (CLOCK_THREAD_CPUTIME_ID, as the Rust side measures) and a checksum (so the compiler
// cannot drop the work).
//
// Usage: stk_bowed SECONDS
#include <stk/Bowed.h>
#include <stk/Stk.h>

#include <time.h>
#include <cstdio>
#include <cstdlib>

int main(int argc, char **argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s SECONDS\n", argv[0]);
    return 2;
  }
  const long seconds = std::atol(argv[1]);
  const double rate = 48000.0;
  const unsigned block = 64;
  stk::Stk::setSampleRate(rate);
  stk::Bowed bowed(40.0);
  bowed.noteOn(146.8, 0.7);
  double sum = 0.0;
  float out[block];
  auto render = [&](long samples) {
    for (long i = 0; i < samples; i += block) {
      for (unsigned j = 0; j < block; ++j) out[j] = (float)bowed.tick();
      for (unsigned j = 0; j < block; ++j) sum += out[j];
    }
  };
  auto cpu_ns = [] {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (long long)ts.tv_sec * 1000000000LL + ts.tv_nsec;
  };
  render(48000);
  long long t0 = cpu_ns();
  render(seconds * 48000);
  long long ns = cpu_ns() - t0;
  std::printf("%lld %.9g\n", ns, sum);
  return 0;
}
