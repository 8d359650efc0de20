#pragma once
// A small C++ layer over Cyclone DDS' C API: RAII entities, every return code checked and reported with
// dds_strretcode, QoS built in one place (the qos namespace of messages.hpp), typed write and take, and a stop flag that SIGINT and
// SIGTERM set (waits are bounded, so a node notices within one wait).
#include <dds/dds.h>

#include <algorithm>
#include <atomic>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "coop.h"
#include "coop/core/error.hpp"

namespace coop::dds {

class DdsError : public Error {
 public:
  using Error::Error;
};

/// rc if it is >= 0; otherwise throws DdsError "<what>: <dds_strretcode>".
dds_entity_t check(dds_entity_t rc, const std::string& what);

/// Owns one DDS entity; deletes it (and its children) on destruction.
class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t handle) : handle_(handle) {}
  ~Entity();
  Entity(Entity&& other) noexcept : handle_(std::exchange(other.handle_, 0)) {}
  Entity& operator=(Entity&& other) noexcept;
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  dds_entity_t handle() const { return handle_; }

 private:
  dds_entity_t handle_ = 0;
};

/// Owns a dds_qos_t.
class Qos {
 public:
  Qos() : qos_(dds_create_qos()) {}
  ~Qos() {
    if (qos_) dds_delete_qos(qos_);
  }
  Qos(Qos&& other) noexcept : qos_(std::exchange(other.qos_, nullptr)) {}
  Qos& operator=(Qos&&) = delete;
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  dds_qos_t* get() const { return qos_; }

 private:
  dds_qos_t* qos_;
};

/// DDS Security for a participant (Cyclone's authentication, access control and cryptography plugins), from
/// the files deploy/security/make-pki.sh makes in `dir`: identity_ca.pem, IDENTITY.pem and IDENTITY.key,
/// permissions_ca.pem, governance.p7s and IDENTITY.permissions.p7s, IDENTITY the participant's name (sim,
/// agent-<id>, cnmpc, actuator-<id>, mocap, coop). docs/security.md.
struct Security {
  std::string dir;
  std::string identity;
  /// The files it needs that are not there (empty: all are).
  std::vector<std::string> missing_files() const;
  /// `identity`'s security in `dir`; none (security off) when dir is empty.
  static std::optional<Security> in(const std::string& dir, const std::string& identity) {
    return dir.empty() ? std::nullopt : std::optional<Security>(Security{dir, identity});
  }
};

class Participant : public Entity {
 public:
  /// With `security`, the participant authenticates, is access-controlled and encrypts; throws
  /// config::FileError naming each missing file, DdsError when the plugins refuse it.
  explicit Participant(dds_domainid_t domain, const std::optional<Security>& security = std::nullopt);
};

template <class T>
const dds_topic_descriptor_t& descriptor();
template <> inline const dds_topic_descriptor_t& descriptor<coop_AgentState>() { return coop_AgentState_desc; }
template <> inline const dds_topic_descriptor_t& descriptor<coop_ObjectState>() { return coop_ObjectState_desc; }
template <> inline const dds_topic_descriptor_t& descriptor<coop_AgentCommand>() { return coop_AgentCommand_desc; }
template <> inline const dds_topic_descriptor_t& descriptor<coop_ObjectPlan>() { return coop_ObjectPlan_desc; }
template <> inline const dds_topic_descriptor_t& descriptor<coop_Mission>() { return coop_Mission_desc; }
template <> inline const dds_topic_descriptor_t& descriptor<coop_ParticipantStatus>() { return coop_ParticipantStatus_desc; }
template <> inline const dds_topic_descriptor_t& descriptor<coop_Stop>() { return coop_Stop_desc; }
template <> inline const dds_topic_descriptor_t& descriptor<coop_MocapFrame>() { return coop_MocapFrame_desc; }
template <> inline const dds_topic_descriptor_t& descriptor<coop_ActuatorStatus>() { return coop_ActuatorStatus_desc; }
template <> inline const dds_topic_descriptor_t& descriptor<coop_Rearm>() { return coop_Rearm_desc; }
template <> inline const dds_topic_descriptor_t& descriptor<coop_PlantSample>() { return coop_PlantSample_desc; }

template <class T>
class Topic : public Entity {
 public:
  using Sample = T;
  Topic(const Participant& p, const char* name, const Qos& qos)
      : Entity(check(dds_create_topic(p.handle(), &descriptor<T>(), name, qos.get(), nullptr),
                     std::string("create topic ") + name)) {}
};

template <class T>
class Writer : public Entity {
 public:
  Writer(const Participant& p, const Topic<T>& topic, const Qos& qos)
      : Entity(check(dds_create_writer(p.handle(), topic.handle(), qos.get(), nullptr), "create writer")) {}
  void write(const T& sample) const { check(dds_write(handle(), &sample), "write"); }
};

template <class T>
class Reader : public Entity {
 public:
  Reader(const Participant& p, const Topic<T>& topic, const Qos& qos)
      : Entity(check(dds_create_reader(p.handle(), topic.handle(), qos.get(), nullptr), "create reader")) {}
  /// Takes every available sample and calls f(const T&) for each one with valid data. Returns how many.
  template <class F>
  int take_each(F&& f) const {
    return take_each_with_info([&f](const T& sample, const dds_sample_info_t&) { f(sample); });
  }

  /// Takes every available sample and calls f(const T&, const dds_sample_info_t&) for each one with valid
  /// data (the info names the writer: publication_handle). Returns how many.
  template <class F>
  int take_each_with_info(F&& f) const {
    int total = 0;
    for (;;) {
      void* samples[kBatch] = {};
      dds_sample_info_t infos[kBatch];
      const dds_return_t n = dds_take(handle(), samples, infos, kBatch, kBatch);
      check(n, "take");
      for (int i = 0; i < n; ++i)
        if (infos[i].valid_data) {
          f(*static_cast<const T*>(samples[i]), infos[i]);
          ++total;
        }
      if (n > 0) check(dds_return_loan(handle(), samples, n), "return loan");
      if (n < kBatch) return total;
    }
  }

 private:
  static constexpr int kBatch = 32;
};

/// Waits until any attached reader has data, or the timeout passes. Bounded by construction.
class WaitSet : public Entity {
 public:
  explicit WaitSet(const Participant& p);
  template <class T>
  void attach(const Reader<T>& reader) {
    attach_handle(reader.handle());
  }
  /// true when something is readable; false on timeout.
  bool wait(double timeout_s);

 private:
  void attach_handle(dds_entity_t reader);
  std::vector<Entity> conditions_;
};

/// Set by SIGINT / SIGTERM once install_stop_signals() ran.
bool stop_requested();
void install_stop_signals();

/// Seconds of CLOCK_MONOTONIC: comparable between the processes of one host.
double monotonic_s();

/// Copies `text` into a fixed IDL string field (truncating).
template <std::size_t N>
void copy_string(char (&field)[N], const std::string& text) {
  std::size_t n = std::min(text.size(), N - 1);
  text.copy(field, n);
  field[n] = 0;
}

}  // namespace coop::dds
