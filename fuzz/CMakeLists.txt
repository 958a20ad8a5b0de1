# libFuzzer targets, built with clang (preset "fuzz"); run with scripts/fuzz.
# One block per target. Each block registers its target and seed corpus with
# piconet_register_fuzzer(); scripts/fuzz runs what is listed in
# build/fuzz/fuzz/targets.txt.

add_custom_target(fuzzers)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/targets.txt "")
function(piconet_register_fuzzer name corpus)
  add_dependencies(fuzzers ${name})
  file(APPEND ${CMAKE_CURRENT_BINARY_DIR}/targets.txt "${name} ${corpus}\n")
endfunction()

# acl_parse_fuzz: parse_message / parse_expression on arbitrary bytes, and the
# round trip of whatever parses. The acl library is compiled with coverage and
# the sanitizers. Seed corpus: fuzz/corpus/parse/; dictionary acl_parse_fuzz.dict.
set(PICONET_FUZZ_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined
                       -fno-omit-frame-pointer)
target_compile_options(piconet_acl PRIVATE ${PICONET_FUZZ_FLAGS} -fsanitize=fuzzer-no-link)
add_executable(acl_parse_fuzz acl_parse_fuzz.cpp)
target_link_libraries(acl_parse_fuzz PRIVATE piconet::acl)
piconet_target_options(acl_parse_fuzz)
target_compile_options(acl_parse_fuzz PRIVATE ${PICONET_FUZZ_FLAGS} -fsanitize=fuzzer)
target_link_options(acl_parse_fuzz PRIVATE ${PICONET_FUZZ_FLAGS} -fsanitize=fuzzer)
piconet_register_fuzzer(acl_parse_fuzz fuzz/corpus/parse)

# acl_frames_fuzz: the streaming frame decoder (acl/frame.cpp, compiled in
# with coverage) on arbitrary byte streams split at arbitrary places.
# Seed corpus: fuzz/corpus/frames/.
add_executable(acl_frames_fuzz acl_frames_fuzz.cpp ${PROJECT_SOURCE_DIR}/acl/frame.cpp)
target_include_directories(acl_frames_fuzz PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_features(acl_frames_fuzz PRIVATE cxx_std_20)
target_compile_options(acl_frames_fuzz PRIVATE -fsanitize=fuzzer,address,undefined -g)
target_link_options(acl_frames_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
piconet_register_fuzzer(acl_frames_fuzz fuzz/corpus/frames)

# acl_bit_efficient_fuzz: decode_bit_efficient on arbitrary bytes (and behind
# a header 0xFA 0x10), both round trips of whatever decodes, and the
# bit-efficient trip of whatever the string parser reads. The two codecs
# (acl/bit_efficient.cpp, acl/codec.cpp and what they use) are compiled in
# with coverage. Seed corpus: fuzz/corpus/bit_efficient/ (the bit-efficient
# forms of the PROTOCOL.md examples and vectors, and string-form messages).
add_executable(acl_bit_efficient_fuzz acl_bit_efficient_fuzz.cpp
               ${PROJECT_SOURCE_DIR}/acl/bit_efficient.cpp ${PROJECT_SOURCE_DIR}/acl/codec.cpp
               ${PROJECT_SOURCE_DIR}/acl/expression.cpp ${PROJECT_SOURCE_DIR}/acl/message.cpp)
target_include_directories(acl_bit_efficient_fuzz PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_features(acl_bit_efficient_fuzz PRIVATE cxx_std_20)
target_compile_options(acl_bit_efficient_fuzz PRIVATE -fsanitize=fuzzer,address,undefined
                       -fno-sanitize-recover=undefined -g)
target_link_options(acl_bit_efficient_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
piconet_register_fuzzer(acl_bit_efficient_fuzz fuzz/corpus/bit_efficient)
