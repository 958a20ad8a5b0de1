# Google Benchmark binaries (not tests: run them with scripts/bench).

# Replaces the global operator new to count heap allocations; an object
# library, so that the replacement is linked into each benchmark for sure.
add_library(bench_allocation_count OBJECT allocation_count.cpp)
target_include_directories(bench_allocation_count PUBLIC ${PROJECT_SOURCE_DIR})
piconet_target_options(bench_allocation_count)

# acl_codec_bench: parse/encode of a 300-byte inform and of the 7-robot step
# message, with heap allocations counted per call.
add_executable(acl_codec_bench acl_codec_bench.cpp)
target_link_libraries(acl_codec_bench PRIVATE bench_allocation_count piconet::acl benchmark::benchmark)
piconet_target_options(acl_codec_bench)

# raw_round_baseline: one process, N forked echo children over loopback TCP;
# per round a 300-byte frame to each and N 200-byte replies back. The floor
# scripts/bench compares the piconet's lockstep step rate with. Plain POSIX
# (no Google Benchmark: the measurement spans N + 1 processes).
add_executable(raw_round_baseline raw_round_baseline.cpp)
piconet_target_options(raw_round_baseline)

# ontology_bench: one piconet-formation message of a lockstep step (the
# leader's step, the follower's state) from the ontology value to the frame
# body and back, with heap allocations counted per call.
add_executable(ontology_bench ontology_bench.cpp)
target_link_libraries(ontology_bench PRIVATE bench_allocation_count piconet::acl benchmark::benchmark)
piconet_target_options(ontology_bench)

# simulate_bench: simulate() of the seven-follower, three-level formation
# (scenarios/integration/deep_links.json for 60 s) under each link model, with
# and without writing the traces; robot-steps per second as a counter.
add_executable(simulate_bench simulate_bench.cpp)
target_link_libraries(simulate_bench PRIVATE piconet::common benchmark::benchmark)
target_compile_definitions(simulate_bench PRIVATE
  PICONET_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")
piconet_target_options(simulate_bench)

# Every benchmark binary: scripts/test builds them (compiled, not run) beside
# the integration tests' programs. A new benchmark is added here too.
add_custom_target(piconet_benchmarks DEPENDS acl_codec_bench raw_round_baseline ontology_bench
                  simulate_bench)
