# libFuzzer targets, built with clang (preset "fuzz"); run with scripts/fuzz.
# A target named <layer>_<what>_fuzz takes its seed corpus from
# fuzz/corpus/<what>/ (and a dictionary from fuzz/<target>.dict if present).

set(PICONET_FUZZ_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined
                       -fno-omit-frame-pointer)
# The code under test gets coverage instrumentation and the sanitizers too.
target_compile_options(piconet_acl PRIVATE ${PICONET_FUZZ_FLAGS} -fsanitize=fuzzer-no-link)

add_custom_target(fuzzers)
function(piconet_add_fuzzer name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN})
  piconet_target_options(${name})
  target_compile_options(${name} PRIVATE ${PICONET_FUZZ_FLAGS} -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE ${PICONET_FUZZ_FLAGS} -fsanitize=fuzzer)
  add_dependencies(fuzzers ${name})
endfunction()

# acl_parse_fuzz: parse_message / parse_expression on arbitrary bytes, and the
# round trip of whatever parses (corpus: fuzz/corpus/parse).
piconet_add_fuzzer(acl_parse_fuzz acl_parse_fuzz.cpp piconet::acl)

# acl_frames_fuzz: the streaming frame decoder on arbitrary byte streams split
# at arbitrary places, cross-checked against an independent walk of the frames
# (corpus: fuzz/corpus/frames).
piconet_add_fuzzer(acl_frames_fuzz acl_frames_fuzz.cpp piconet::acl)
