// moodcam-bench: every stage's benchmark in one binary. Names start with the stage:
// io/, convert/, pipeline/, landmarks/, detect/, track/ (later fit/, mlp/, qp/, composite/).
#include <benchmark/benchmark.h>

BENCHMARK_MAIN();
