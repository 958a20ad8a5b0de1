# Google Benchmark binaries (not tests: run them with scripts/bench).
