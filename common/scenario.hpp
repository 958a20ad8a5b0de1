#pragma once
// The scenario model: what a run is made of. Read from JSON by
// common/scenario_json.hpp (every field validated, errors name the JSON path);
// a follower's own rules are validate()'s, below, for the scenario file and
// the leader's agree alike.

#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "common/estimation/sensing_spec.hpp"
#include "common/feedforward.hpp"
#include "common/formation/sbc.hpp"
#include "common/formation/ssc.hpp"
#include "common/input_limits.hpp"
#include "common/link/link_spec.hpp"
#include "common/pose.hpp"
#include "common/posture/dynamic_feedback_posture.hpp"
#include "common/posture/polar.hpp"
#include "common/posture/smooth_time_varying.hpp"
#include "common/tracking/approximate_linearization.hpp"
#include "common/tracking/cascaded.hpp"
#include "common/tracking/dynamic_feedback.hpp"
#include "common/tracking/error_model_linearization.hpp"
#include "common/trajectory.hpp"

namespace piconet {

/// How time advances (DESIGN.md section 3).
struct ClockSpec {
  enum class Mode { kLockstep, kRealtime };
  Mode mode = Mode::kLockstep;
  double rate_hz = 50.0;     ///< realtime tick rate [Hz]
  double stale_after = 0.2;  ///< realtime: a follower brakes after this long without a command [s]
};

struct TransportSpec {
  std::string listen = "tcp://127.0.0.1:0";  ///< endpoint URI the leader listens on
  int max_followers = 7;                     ///< hub limit (RFCOMM: at most 7)
  double join_timeout = 10.0;                ///< [s] to wait for every follower to join
  /// Realtime: how long the leader keeps the place of a follower whose
  /// connection ended, for it to join again (acl/PROTOCOL.md section 5,
  /// "Rejoining") [s]; 0: none (its followers are released at once).
  double rejoin_within = 10.0;
  /// The key file that authenticates every frame (acl/PROTOCOL.md,
  /// "Authentication"); relative to the scenario file's folder. Empty: none.
  std::string key_file;
  /// Without a key: listen on a non-loopback endpoint anyway.
  bool insecure_listen = false;
};

/// For the last branch of a visit over TrackingController or
/// PostureController: a law added to the variant but not to the visit stops
/// the build there ("controller not handled"), instead of taking another
/// law's branch.
template <typename Gains>
inline constexpr bool kControllerNotHandled = false;

/// A tracking controller: which law, with its gains.
using TrackingController =
    std::variant<tracking::ApproximateLinearizationGains, tracking::CascadedGains,
                 tracking::ErrorModelGains, tracking::DynamicFeedbackGains>;
/// A posture controller: which law, with its gains.
using PostureController = std::variant<posture::SmoothTimeVaryingGains, posture::PolarGains,
                                       posture::DynamicFeedbackPostureGains>;

struct TrackingTask {
  Trajectory trajectory;
  Direction direction = Direction::kForward;
  TrackingController controller;
  std::optional<double> xi_0;  ///< dynamic feedback: xi(0) [m/s]; default v_d(0) (Table 1)
};

struct PostureTask {
  Pose goal;
  PostureController controller;
};

struct LeaderSpec {
  std::string name = "leader";
  Pose initial_pose;
  std::variant<TrackingTask, PostureTask> task;
  InputLimits limits;  ///< none by default: the law's input is applied as is
};

/// A change of the formation parameters at time t (e.g. the bearing switch of Eq. 48).
struct ScheduleEntry {
  double t = 0.0;                    ///< [s]; applies for every step with t_k >= t
  std::optional<double> l_d, phi_d;  ///< SBC
  std::optional<double> l_1d, l_2d;  ///< SSC
};

struct SbcLaw {
  std::string leader;  ///< name of the robot followed
  formation::SbcTarget target;
  formation::SbcGains gains;
};

struct SscLaw {
  std::string leader_1;  ///< names of the two robots followed
  std::string leader_2;
  formation::SscTarget target;
  formation::SscGains gains;
  /// Desired bearings from robot 1 and 2 [rad]: not used by the law (Eq. 43
  /// holds separations only); they pick which of the two points at the
  /// desired separations is "the" formation point for the formation error.
  std::optional<double> phi_1d, phi_2d;
};

struct FollowerSpec {
  std::string name;
  Pose initial_pose;
  std::variant<SbcLaw, SscLaw> law;
  std::vector<ScheduleEntry> schedule;  ///< sorted by t
  std::string via;                      ///< local adapter for rfcomm (e.g. "hci1"), optional
  InputLimits limits;                   ///< none by default
  /// Overrides of the scenario's link model and stale-state rule for this
  /// follower's link (scenarios/README.md, "Links").
  std::optional<LinkSpec> link;
  std::optional<StalePolicy> stale_policy;
  std::optional<double> stale_after;  ///< [s]
  /// Whether its law takes the followed robots' states from the link or from
  /// its own sensor and observer (common/estimation/; scenarios/README.md,
  /// "Sensing"). Absent: communicated, as in the paper.
  std::optional<estimation::SensingSpec> sensing;
};

/// Whether the follower senses (a sensing spec whose mode is not communicated).
bool senses(const FollowerSpec& follower);

/// A robot that can take over as master (scenarios/README.md, "Leadership").
struct SuccessorSpec {
  std::string robot;  ///< a follower's name (or the leader's, to take the role back)
  /// The laws of named robots once `robot` is master, instead of the default
  /// re-mapping (common/leadership/handover.hpp).
  struct Remap {
    std::string robot;
    std::variant<SbcLaw, SscLaw> law;
  };
  std::vector<Remap> remap;
  /// Every link's model of the piconet `robot` masters; absent: each
  /// follower's own (else the scenario's).
  std::optional<LinkSpec> link;
};

/// A scheduled change of master at t.
struct LeadershipChange {
  double t = 0.0;  ///< [s]: applies from the first step with t_k >= t
  /// The new master; empty: the next in the line of succession.
  std::string to;
};

/// Leadership that moves (README "Leadership that moves"): a line of
/// succession, scheduled changes, losses of the master, and when a master
/// whose messages stopped counts as lost.
struct LeadershipSpec {
  std::vector<SuccessorSpec> succession;  ///< in order, non-empty
  std::vector<LeadershipChange> changes;  ///< by t, increasing
  /// Times [s] at which whoever is master then is lost (its process killed):
  /// it sends nothing more and stands still. Increasing.
  std::vector<double> losses;
  /// A master counts as lost when no follower has received anything from it
  /// for longer than this [s] (the link supervision timeout).
  double lost_after = 0.5;
  /// After a scheduled change the old master follows the new one (SBC at
  /// its separation and bearing of the handover), or stops.
  enum class OldMaster { kFollow, kStop };
  OldMaster old_master = OldMaster::kFollow;
  /// The old master's followers (not remapped) follow the new one at their
  /// separations and bearings of the handover (kGeometry, the default: the
  /// formation keeps its shape), or at their own targets (kTargets).
  enum class Keep { kGeometry, kTargets };
  Keep keep = Keep::kGeometry;
  /// The new master's reference: the mission's, shifted by the successor's
  /// offset from the old master at the handover (kShifted), or the same.
  enum class Reference { kShifted, kSame };
  Reference reference = Reference::kShifted;
  /// The time the new master takes to page each robot of its piconet, one
  /// after the other, in the new formation's order [s]: the n-th (from 1)
  /// is connected n page_time after the handover, and until then no message
  /// of its link is sent. 0: every robot is connected at once.
  double page_time = 0.0;
  /// The new master stands still until it has paged its last robot, and its
  /// mission resumes from there: its reference is delayed by that time.
  bool wait_for_robots = false;
  /// summary.json's formation error before and after a handover is taken
  /// over this window on each side [s].
  double report_window = 5.0;
};

struct Scenario {
  std::string name;
  std::string description;
  double duration = 0.0;  ///< [s]
  double dt = 0.01;       ///< step [s]; inputs are held over a step
  ClockSpec clock;
  TransportSpec transport;
  LeaderSpec leader;
  std::vector<FollowerSpec> followers;
  /// Every link's model unless a follower names its own (default: ideal).
  LinkSpec link;
  /// What a follower does when a followed state is older than stale_after
  /// (default: brake, as a realtime follower does after clock.stale_after).
  StalePolicy stale_policy = StalePolicy::kBrake;
  std::optional<double> stale_after;  ///< [s]; default clock.stale_after
  /// Leadership that moves; absent: the leader leads the whole run.
  std::optional<LeadershipSpec> leadership;

  /// Number of steps: round(duration / dt).
  long steps() const;
  /// t_k = k * dt (never accumulated, for determinism).
  double time(long k) const { return static_cast<double>(k) * dt; }
};

/// Names of the robots a follower follows, in the order its law takes them
/// (SBC: the leader; SSC: robot 1, robot 2).
std::vector<std::string> leaders_of(const FollowerSpec& follower);

/// Indices into `scenario.followers` in an evaluation order of the formation
/// graph: every follower comes after the robots it follows; among robots whose
/// leaders are all placed, the lower index comes first (deterministic). The
/// graph must be acyclic and every leader name known (scenario_from_json checks).
std::vector<std::size_t> formation_order(const Scenario& scenario);

/// Every rule a follower's own fields must satisfy (the scenario file's and
/// the agree's): name, initial pose finite, the law's leaders (SSC: two
/// different robots), targets (d > 0, separations >= 2 d, min_sin in (0, 1),
/// finite bearings), gains (> 0), schedule (t >= 0 and increasing, only the
/// law's fields, at least one change, separations >= 2 d), limits (> 0),
/// sensing (its noise and rate > 0; the rate's whole steps are checked where dt
/// is known: SensingSpec::check_rate).
/// `path` prefixes the field paths, which are the scenario file's
/// ("followers[1]" gives "followers[1].controller.gains.k_1 = -2: must be > 0").
/// Throws ScenarioError.
void validate(const FollowerSpec& follower, const std::string& path);

/// The longest robot name [bytes] (binary traces size their master field by
/// it: common/trace_stream.hpp).
inline constexpr std::size_t kMaxRobotNameBytes = 32;
/// The rule of a robot's name, which names files and agents: 1 to 32
/// (kMaxRobotNameBytes) characters of A-Z a-z 0-9 _ -, starting with a letter. Throws
/// ScenarioError naming `path` (`path = "f 1": must be 1 to 32 ...`).
void validate_robot_name(const std::string& name, const std::string& path);

/// The controller's name as in the scenario file ("dynamic_feedback", "sbc", ...).
std::string controller_name(const LeaderSpec& leader);
std::string controller_name(const FollowerSpec& follower);

/// A scenario field that breaks a rule. what() reads
/// "followers[1].gains.k_1 = -2: must be > 0".
/// `message` is the text that follows the path: " = -2: must be > 0" or
/// ": formation graph has a cycle ..."; what() is path + message.
class ScenarioError : public std::runtime_error {
 public:
  ScenarioError(std::string path, const std::string& message);
  const std::string& path() const noexcept { return path_; }

  /// The error for a struct's own validate() message ("<field> = <value>:
  /// <rule>", e.g. "k_1 = -2: must be > 0") when the struct sits at `parent`:
  /// path "parent.k_1", what() "parent.k_1 = -2: must be > 0". A message that
  /// does not start with a field name is kept whole after `parent`.
  static ScenarioError of_field(const std::string& parent, const std::string& message);

 private:
  std::string path_;
};

}  // namespace piconet
