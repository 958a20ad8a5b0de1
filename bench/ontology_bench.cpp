// Speed of one piconet-formation message on the hot path of a lockstep run,
// from the ontology value to the frame body and back: what the leader does
// per follower and step (encode a step, decode a state) and what a follower
// does per step (decode a step, encode a state). Heap allocations per call
// are counted by bench/allocation_count.
//
//   build/release/bench/ontology_bench [--benchmark_min_time=0.5]
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <string>

#include "acl/codec.hpp"
#include "acl/ontology.hpp"
#include "bench/allocation_count.hpp"

namespace {

namespace acl = piconet::acl;
namespace ont = piconet::acl::ontology;

ont::Envelope envelope(const std::string& from, const std::string& to) {
  ont::Envelope e;
  e.sender.name = from;
  e.receivers = {acl::AgentIdentifier{to, {}, {}, {}}};
  e.conversation_id = "formation-f2";
  return e;
}

/// The leader's step for an SBC follower: the leader's state at t_12.
ont::Step step() {
  ont::Step s;
  s.k = 12;
  s.t = 0.12;
  s.sent = 1797100200.1234567;
  s.robots = {{"leader",
               {0.11997120165906365, 0.0071993088082999, 0.11995680552909628},
               {0.9998000199986667, 0.019997333493332}}};
  return s;
}

/// The follower's answer: its pose at t_12 and its input over step 12.
ont::StepReply state() {
  ont::StepReply r;
  r.k = 12;
  r.t = 0.12;
  r.sent = 1797100200.1241283;
  r.robot = {"f2",
             {-1.3412170301196544, -1.9587310716003112, 0.10683149436418012},
             {1.2207744405436396, 0.3305185939917651}};
  return r;
}

void report(benchmark::State& state, std::uint64_t allocations, std::size_t bytes) {
  const auto n = static_cast<double>(state.iterations());
  state.counters["allocs"] = static_cast<double>(allocations) / n;
  state.counters["msg/s"] = benchmark::Counter(n, benchmark::Counter::kIsRate);
  state.counters["bytes"] = static_cast<double>(bytes);
}

template <typename Content>
void encode_bench(benchmark::State& bs, const ont::Envelope& e, const Content& c) {
  const ont::Content content{c};
  std::string body;
  const std::uint64_t before = piconet::bench::allocations();
  for (auto _ : bs) {
    body.clear();
    ont::encode(e, content, body);
    benchmark::DoNotOptimize(body.data());
  }
  report(bs, piconet::bench::allocations() - before, body.size());
}

template <typename Content>
void decode_bench(benchmark::State& bs, const ont::Envelope& e, const Content& c) {
  const std::string body = acl::encode_message(ont::make_message(e, ont::Content{c}));
  const std::uint64_t before = piconet::bench::allocations();
  for (auto _ : bs) {
    std::optional<ont::Received> r = ont::decode_canonical(body);
    benchmark::DoNotOptimize(r);
  }
  report(bs, piconet::bench::allocations() - before, body.size());
}

ont::Envelope step_envelope() {
  ont::Envelope e = envelope("leader", "f2");
  e.reply_with = "step-12";
  return e;
}

ont::Envelope state_envelope() {
  ont::Envelope e = envelope("f2", "leader");
  e.in_reply_to = "step-12";
  return e;
}

void BM_EncodeStep(benchmark::State& s) { encode_bench(s, step_envelope(), step()); }
void BM_DecodeStep(benchmark::State& s) { decode_bench(s, step_envelope(), step()); }
void BM_EncodeState(benchmark::State& s) { encode_bench(s, state_envelope(), state()); }
void BM_DecodeState(benchmark::State& s) { decode_bench(s, state_envelope(), state()); }

}  // namespace

BENCHMARK(BM_EncodeStep);
BENCHMARK(BM_DecodeStep);
BENCHMARK(BM_EncodeState);
BENCHMARK(BM_DecodeState);

BENCHMARK_MAIN();
