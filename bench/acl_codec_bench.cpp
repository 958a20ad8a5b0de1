// Speed of the SC00070 codec: parse and encode of a 300-byte inform, of the
// leader's per-step message for 7 robots, and of a 64 KiB frame of user
// parameters (the worst case of the duplicate-name check). Heap allocations
// are counted by bench/allocation_count ("allocs" counters are per call of
// the benchmarked function).
#include <benchmark/benchmark.h>

#include <array>
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "acl/codec.hpp"
#include "bench/allocation_count.hpp"

namespace {

using namespace piconet::acl;

/// A follower's 300-byte inform reply (sizes checked in main()).
const std::string kInform300 =
    "(inform :sender (agent-identifier :name f3 :addresses (sequence tcp://127.0.0.1:7003)) "
    ":receiver (set (agent-identifier :name leader)) :content \"(state :k 12 :x 1.25 :y -0.5 "
    ":theta 0.3 :v 0.55 :omega 0.02)\" :language fipa-sl :ontology piconet-formation "
    ":conversation-id run-007 :in-reply-to step-012)";

std::string shortest(double v) {
  std::array<char, 32> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), r.ptr);
}

/// The leader's per-step inform for 7 robots: every pose and input, with
/// doubles in shortest round-trip form as the ontology writes them.
std::string step_content() {
  std::string s = "(step :k 12 :t 0.12 :robots (";
  const char* names[] = {"leader", "f1", "f2", "f3", "f4", "f5", "f6"};
  for (int i = 0; i < 7; ++i) {
    if (i) s += ' ';
    const double x = 1.25 - 0.7312345678901234 * i, y = -0.5 + 0.41234567890123456 * i;
    s += "(robot :name ";
    s += names[i];
    s += " :x ";
    s += shortest(x);
    s += " :y ";
    s += shortest(y);
    s += " :theta ";
    s += shortest(0.3 + 0.01 * i);
    s += " :v ";
    s += shortest(0.55 - 0.003 * i);
    s += " :omega ";
    s += shortest(0.02 * (i - 3));
    s += ')';
  }
  return s + "))";
}

std::string step_message() {
  Message m;
  m.performative = Performative::kInform;
  m.sender = AgentIdentifier{"leader@piconet", {"tcp://127.0.0.1:7000"}, {}, {}};
  for (int i = 1; i <= 6; ++i) {
    std::string name = "f@piconet";
    name.insert(name.begin() + 1, static_cast<char>('0' + i));
    m.receivers.push_back(AgentIdentifier{std::move(name), {}, {}, {}});
  }
  m.content = step_content();
  m.language = Expression::word("fipa-sl");
  m.ontology = Expression::word("piconet-formation");
  m.protocol = Expression::word("fipa-subscribe");
  m.conversation_id = Expression::word("run-7");
  m.reply_with = Expression::word("step-12");
  return encode_message(m);
}

const std::string kStep7 = step_message();
const std::string kStep7Content = step_content();

void report(benchmark::State& state, std::uint64_t allocations, std::size_t bytes) {
  const auto n = static_cast<double>(state.iterations());
  state.counters["allocs"] = static_cast<double>(allocations) / n;
  state.counters["msg/s"] = benchmark::Counter(n, benchmark::Counter::kIsRate);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes));
}

void parse_bench(benchmark::State& state, const std::string& text) {
  const std::uint64_t before = piconet::bench::allocations();
  for (auto _ : state) {
    Message m = parse_message(text);
    benchmark::DoNotOptimize(m);
  }
  report(state, piconet::bench::allocations() - before, text.size());
}

void encode_bench(benchmark::State& state, const std::string& text) {
  const Message m = parse_message(text);
  const std::uint64_t before = piconet::bench::allocations();
  for (auto _ : state) {
    std::string out = encode_message(m);
    benchmark::DoNotOptimize(out);
  }
  report(state, piconet::bench::allocations() - before, text.size());
}

void encode_reuse_bench(benchmark::State& state, const std::string& text) {
  const Message m = parse_message(text);
  std::string out;
  const std::uint64_t before = piconet::bench::allocations();
  for (auto _ : state) {
    out.clear();
    encode_message(m, out);
    benchmark::DoNotOptimize(out.data());
  }
  report(state, piconet::bench::allocations() - before, text.size());
}

void BM_ParseInform300(benchmark::State& s) { parse_bench(s, kInform300); }
void BM_EncodeInform300(benchmark::State& s) { encode_bench(s, kInform300); }
void BM_EncodeInform300_ReusedBuffer(benchmark::State& s) { encode_reuse_bench(s, kInform300); }
void BM_ParseStep7(benchmark::State& s) { parse_bench(s, kStep7); }
void BM_EncodeStep7(benchmark::State& s) { encode_bench(s, kStep7); }
void BM_EncodeStep7_ReusedBuffer(benchmark::State& s) { encode_reuse_bench(s, kStep7); }

void BM_ParseStep7Content(benchmark::State& state) {
  const std::uint64_t before = piconet::bench::allocations();
  for (auto _ : state) {
    Expression e = parse_expression(kStep7Content);
    benchmark::DoNotOptimize(e);
  }
  report(state, piconet::bench::allocations() - before, kStep7Content.size());
}

void BM_EncodeStep7Content(benchmark::State& state) {
  const Expression e = parse_expression(kStep7Content);
  const std::uint64_t before = piconet::bench::allocations();
  for (auto _ : state) {
    std::string out = encode_expression(e);
    benchmark::DoNotOptimize(out);
  }
  report(state, piconet::bench::allocations() - before, kStep7Content.size());
}

/// The most user parameters a 64 KiB frame holds (:X-p0 1 :X-p1 1 ...):
/// checking them for duplicates must stay linear in their number.
std::string many_user_params() {
  std::string s = "(inform :sender (agent-identifier :name a)";
  for (int i = 0; s.size() < 65000; ++i) s += " :X-p" + std::to_string(i) + " 1";
  return s + ')';
}

void BM_ParseManyUserParams64KiB(benchmark::State& s) { parse_bench(s, many_user_params()); }
void BM_EncodeManyUserParams64KiB(benchmark::State& s) { encode_bench(s, many_user_params()); }

BENCHMARK(BM_ParseInform300);
BENCHMARK(BM_EncodeInform300);
BENCHMARK(BM_EncodeInform300_ReusedBuffer);
BENCHMARK(BM_ParseStep7);
BENCHMARK(BM_EncodeStep7);
BENCHMARK(BM_EncodeStep7_ReusedBuffer);
BENCHMARK(BM_ParseStep7Content);
BENCHMARK(BM_EncodeStep7Content);
BENCHMARK(BM_ParseManyUserParams64KiB);
BENCHMARK(BM_EncodeManyUserParams64KiB);

}  // namespace

int main(int argc, char** argv) {
  std::printf("inform: %zu bytes; step message (7 robots): %zu bytes, content %zu bytes\n",
              kInform300.size(), kStep7.size(), kStep7Content.size());
  if (kInform300.size() != 300) {
    std::fprintf(stderr, "the inform is %zu bytes, not 300\n", kInform300.size());
    return 1;
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
