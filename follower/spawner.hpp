#pragma once
// A spawner (README "Followers forked from one spawner"): one process that
// forks a follower for each request on its standard input, so that the
// followers of one host share one randomised address layout.
//
// Why: a follower exec'd on its own gets its own random base for its code and
// every library. The processor's branch predictors and decoded-instruction
// cache are looked up by virtual address, so 32 followers at 32 bases are 32
// strangers to them: each step of each follower starts cold. Forked from one
// spawner, the followers run the same code at the same addresses and each
// finds the predictions the one before left (a lockstep run of 32 followers
// on one CPU takes 5.4 s instead of 9.2). The layout is still random for each
// launch, as for any program; what the followers of a launch share is the
// layout among themselves (as an Android zygote's apps do), so one
// follower's memory leaking would tell an attacker the others' as well.
//
// The protocol, one JSON object a line:
//   in:  {"argv": ["--name", "f1", ...], "log": "PATH"}
//   out: {"started": PID}            the child runs the program with
//                                    argv0 + argv, stdout and stderr to PATH
//                                    (truncated), stdin from /dev/null, in a
//                                    session of its own (setsid)
//        {"error": "request K: ..."} nothing was started (K from 1)
//        {"exited": PID, "code": C}  a child ended: its exit status, or minus
//                                    the signal that ended it
// After the end of its input the spawner waits for its children, reports
// each, and returns.

#include <functional>
#include <string>

namespace piconet::follower {

/// The program a child runs (the follower's main); its return value is the
/// child's exit status.
using SpawnedProgram = std::function<int(int argc, char** argv)>;

/// Runs the spawner on descriptors `in` and `out` (see above) until `in` ends
/// and every child has been reported. Returns 0, or 1 when `in` or the
/// child-signal descriptor fails. The caller must have no other thread (it
/// forks) and no child of its own (it reaps every child: waitpid(-1)).
/// SIGCHLD is blocked and SIGPIPE ignored while it runs (a launcher that goes
/// away does not end the spawner before its children are reaped); the
/// children get the caller's signal mask and SIGPIPE's default back.
int run_spawner(int in, int out, const std::string& argv0, const SpawnedProgram& program);

}  // namespace piconet::follower
