# libFuzzer targets, built with clang (preset "fuzz"); run with scripts/fuzz.
