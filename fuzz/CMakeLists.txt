# libFuzzer targets, built with clang (preset "fuzz"); run with scripts/fuzz.

# frame_decoder_fuzz: the streaming frame decoder (acl/frame.cpp, compiled in
# with coverage) on arbitrary byte streams split at arbitrary places.
# Seed corpus: fuzz/corpus/frames/.
add_executable(frame_decoder_fuzz frame_decoder_fuzz.cpp ${PROJECT_SOURCE_DIR}/acl/frame.cpp)
target_include_directories(frame_decoder_fuzz PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_features(frame_decoder_fuzz PRIVATE cxx_std_20)
target_compile_options(frame_decoder_fuzz PRIVATE -fsanitize=fuzzer,address,undefined -g)
target_link_options(frame_decoder_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
