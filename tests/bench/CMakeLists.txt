# benchmarks: filled in by tests/bench
