# Google Benchmark binaries (not tests: run them with scripts/bench).

# acl_codec_bench: parse/encode of a 300-byte inform and of the 7-robot step
# message, with heap allocations counted per call.
add_executable(acl_codec_bench acl_codec_bench.cpp)
target_link_libraries(acl_codec_bench PRIVATE piconet::acl benchmark::benchmark)
piconet_target_options(acl_codec_bench)
