#include "follower/leader_link.hpp"

#include <spdlog/spdlog.h>

#include <stdexcept>
#include <utility>

#include "acl/bit_efficient.hpp"
#include "acl/codec.hpp"
#include "net/socket.hpp"

namespace piconet::follower {
namespace {

namespace ont = acl::ontology;

/// N of "hciN". Throws std::invalid_argument naming the option.
int adapter_number(const std::string& adapter) {
  const std::string digits = adapter.size() > 3 ? adapter.substr(3) : "";
  if (adapter.rfind("hci", 0) != 0 || digits.empty() || digits.size() > 3 ||
      digits.find_first_not_of("0123456789") != std::string::npos) {
    throw std::invalid_argument("--adapter " + adapter + ": must be a local adapter hciN");
  }
  return std::stoi(digits);
}

ont::NotUnderstoodReason not_understood_reason(ont::OntologyError::Kind kind) {
  switch (kind) {
    case ont::OntologyError::Kind::kOntology:
      return ont::NotUnderstoodReason::kBadOntology;
    case ont::OntologyError::Kind::kProtocol:
      return ont::NotUnderstoodReason::kBadProtocol;
    case ont::OntologyError::Kind::kPerformative:
      return ont::NotUnderstoodReason::kUnexpected;
    default:
      return ont::NotUnderstoodReason::kBadContent;
  }
}

}  // namespace

SessionLink::SessionLink(const boost::asio::any_io_executor& executor, SessionLinkOptions options)
    : executor_(executor),
      options_(std::move(options)),
      remote_(net::Endpoint::parse(options_.connect)) {
  self_.name = options_.name;
  leader_.name = "leader";
  conversation_ = "formation-" + options_.name;
  connect_options_.timeout = options_.connect_timeout;
  if (!options_.adapter.empty()) {
    if (!remote_.is_rfcomm()) {
      throw std::invalid_argument("--adapter " + options_.adapter +
                                  ": only for rfcomm:// endpoints, not " + options_.connect);
    }
    // Bind to the adapter on channel 0: the kernel picks the local channel.
    net::RfcommEndpoint local;
    local.kind = net::RfcommEndpoint::Kind::kAdapter;
    local.adapter = adapter_number(options_.adapter);
    local.channel = 0;
    connect_options_.local = net::Endpoint(local);
  }
}

SessionLink::~SessionLink() { stop(); }

void SessionLink::start(Events events) {
  events_ = std::move(events);
  connect();
}

void SessionLink::redirect(const std::string& connect) {
  remote_ = net::Endpoint::parse(connect);
  options_.connect = connect;
}

void SessionLink::reconnect() {
  ++generation_;  // nothing of the old session is reported any more
  if (session_) session_->stop();
  session_.reset();
  stopped_ = false;
  representation_ = acl::Representation::kString;
  connect();
}

void SessionLink::connect() {
  spdlog::info("{}: connecting to {}", options_.name, remote_.to_string());
  const unsigned generation = generation_;
  net::async_connect(
      executor_, remote_, connect_options_, [this, generation](net::ConnectResult result) {
        if (stopped_ || generation != generation_) return;
        if (result.ec) {
          events_.unreachable("cannot reach the leader: " + result.error);
          return;
        }
        net::tune_socket(result.socket);
        net::SessionOptions session_options;
        session_options.link = options_.link;
        if (!options_.keys.empty()) {
          auto auth = std::make_shared<net::SessionAuth>();
          auth->role = net::SessionAuth::Role::kFollower;
          auth->keys = options_.keys;
          auth->robot = options_.name;
          session_options.auth = std::move(auth);
        }
        session_ = net::Session::create(std::move(result.socket), session_options);
        session_->start(
            [this, generation](std::string body) {
              if (generation == generation_) on_frame(std::move(body));
            },
            [this, generation](const net::SessionEnd& why) {
              if (stopped_ || generation != generation_) return;
              // A frame that fails authentication is not acted on:
              // the session ended on it, and says which check failed.
              const bool refused = why.ec == boost::system::errc::permission_denied;
              events_.ended(refused ? "refused what came from the leader: " + why.what
                                    : "the leader vanished: " + why.what,
                            refused);
            });
        spdlog::info("{}: connected to {}", options_.name, session_->peer());
        events_.connected();
      });
}

void SessionLink::on_frame(std::string body) {
  if (stopped_) return;
  // The hot path: a step in the canonical form. The general path below
  // gives the same for it, and answers everything else.
  if (auto fast = ont::decode_canonical(body)) {
    if (std::holds_alternative<ont::Step>(fast->content)) {
      events_.received(std::move(*fast));
      return;
    }
  }
  acl::Message message;
  try {
    message = acl::decode_any(body);  // either representation (PROTOCOL.md section 12.1)
  } catch (const acl::ParseError& e) {
    spdlog::warn("{}: a frame from the leader is not a message: {}", options_.name, e.what());
    send(ont::NotUnderstood{ont::NotUnderstoodReason::kBadMessage, e.what()}, "", "");
    return;
  }
  ont::Received received;
  try {
    received = ont::decode_message(message);
  } catch (const ont::OntologyError& e) {
    spdlog::warn("{}: not understood from the leader: {}", options_.name, e.what());
    send(ont::NotUnderstood{not_understood_reason(e.kind()), e.what()}, "",
         message.reply_with ? message.reply_with->text : "");
    return;
  }
  if (std::holds_alternative<ont::Assignment>(received.content) &&
      options_.encoding != acl::Representation::kString) {
    representation_ = acl::chosen(message);  // from now on (string if it names none)
    spdlog::info("{}: the leader picked the {} representation", options_.name,
                 acl::to_option(representation_));
  }
  events_.received(std::move(received));
}

ont::Envelope SessionLink::envelope(const std::string& reply_with,
                                    const std::string& in_reply_to) const {
  ont::Envelope e;
  e.sender = self_;
  e.receivers = {leader_};
  e.conversation_id = conversation_;
  e.reply_with = reply_with;
  e.in_reply_to = in_reply_to;
  return e;
}

void SessionLink::send(const ont::Content& content, const std::string& reply_with,
                       const std::string& in_reply_to) {
  if (stopped_ || !session_ || !session_->is_open()) return;
  write(envelope(reply_with, in_reply_to), content);
  session_->send(body_);
}

void SessionLink::write(const ont::Envelope& envelope, const ont::Content& content) {
  body_.clear();
  if (std::holds_alternative<ont::Join>(content) &&
      options_.encoding != acl::Representation::kString) {
    acl::Message join = ont::make_message(envelope, content);
    acl::add_offer(join, {options_.encoding, acl::Representation::kString});
    acl::encode_message(join, body_);
  } else if (representation_ == acl::Representation::kString) {
    ont::encode(envelope, content, body_);  // the hot path
  } else {
    acl::encode_as(ont::make_message(envelope, content), representation_, body_);
  }
}

void SessionLink::send_and_close(const ont::Content& content) {
  if (stopped_ || !session_ || !session_->is_open()) return;
  stopped_ = true;  // no event after this: the follower is leaving
  write(envelope("", ""), content);
  session_->close_after_send(body_);
}

void SessionLink::stop() {
  if (session_ && !stopped_) session_->stop();
  stopped_ = true;
}

}  // namespace piconet::follower
