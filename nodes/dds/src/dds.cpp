#include "coop/dds/dds.hpp"

#include <dds/security/dds_security_api_defs.h>

#include "coop/config/problem.hpp"

#include <csignal>
#include <cstdio>
#include <ctime>

namespace coop::dds {
namespace {
std::atomic<bool> g_stop{false};
extern "C" void on_stop_signal(int) { g_stop.store(true); }
}  // namespace

dds_entity_t check(dds_entity_t rc, const std::string& what) {
  if (rc < 0) throw DdsError("DDS " + what + ": " + dds_strretcode(rc));
  return rc;
}

Entity::~Entity() {
  if (handle_ > 0) dds_delete(handle_);
}

Entity& Entity::operator=(Entity&& other) noexcept {
  if (this != &other) {
    if (handle_ > 0) dds_delete(handle_);
    handle_ = std::exchange(other.handle_, 0);
  }
  return *this;
}

namespace {
std::vector<std::pair<std::string, std::string>> security_files(const Security& s) {
  const std::string d = s.dir + "/";
  return {{DDS_SEC_PROP_AUTH_IDENTITY_CA, d + "identity_ca.pem"},
          {DDS_SEC_PROP_AUTH_IDENTITY_CERT, d + s.identity + ".pem"},
          {DDS_SEC_PROP_AUTH_PRIV_KEY, d + s.identity + ".key"},
          {DDS_SEC_PROP_ACCESS_PERMISSIONS_CA, d + "permissions_ca.pem"},
          {DDS_SEC_PROP_ACCESS_GOVERNANCE, d + "governance.p7s"},
          {DDS_SEC_PROP_ACCESS_PERMISSIONS, d + s.identity + ".permissions.p7s"}};
}

dds_entity_t create_participant(dds_domainid_t domain, const std::optional<Security>& security) {
  const std::string what = "create participant on domain " + std::to_string(domain);
  if (!security) return check(dds_create_participant(domain, nullptr, nullptr), what);
  const auto missing = security->missing_files();
  if (!missing.empty()) {  // a configuration error (exit 2), each file named
    std::vector<config::Problem> problems;
    for (const auto& f : missing)
      problems.push_back({f, "", "DDS Security's file for " + security->identity + " is missing (deploy/security/make-pki.sh makes it)"});
    throw config::FileError(problems);
  }
  Qos q;
  // the plugins Cyclone ships (Debian: in libddsc0debian/, found by their default names)
  const std::pair<const char*, const char*> plugins[] = {
      {DDS_SEC_PROP_AUTH_LIBRARY_PATH, "dds_security_auth"},      {DDS_SEC_PROP_AUTH_LIBRARY_INIT, "init_authentication"},
      {DDS_SEC_PROP_AUTH_LIBRARY_FINALIZE, "finalize_authentication"}, {DDS_SEC_PROP_CRYPTO_LIBRARY_PATH, "dds_security_crypto"},
      {DDS_SEC_PROP_CRYPTO_LIBRARY_INIT, "init_crypto"},           {DDS_SEC_PROP_CRYPTO_LIBRARY_FINALIZE, "finalize_crypto"},
      {DDS_SEC_PROP_ACCESS_LIBRARY_PATH, "dds_security_ac"},      {DDS_SEC_PROP_ACCESS_LIBRARY_INIT, "init_access_control"},
      {DDS_SEC_PROP_ACCESS_LIBRARY_FINALIZE, "finalize_access_control"}};
  for (const auto& [name, value] : plugins) dds_qset_prop(q.get(), name, value);
  for (const auto& [name, file] : security_files(*security)) dds_qset_prop(q.get(), name.c_str(), ("file:" + file).c_str());
  return check(dds_create_participant(domain, q.get(), nullptr), what + " as " + security->identity + " (DDS Security)");
}
}  // namespace

std::vector<std::string> Security::missing_files() const {
  std::vector<std::string> out;
  for (const auto& [property, file] : security_files(*this))
    if (std::FILE* f = std::fopen(file.c_str(), "r")) std::fclose(f);
    else out.push_back(file);
  return out;
}

Participant::Participant(dds_domainid_t domain, const std::optional<Security>& security) : Entity(create_participant(domain, security)) {}

WaitSet::WaitSet(const Participant& p) : Entity(check(dds_create_waitset(p.handle()), "create waitset")) {}

void WaitSet::attach_handle(dds_entity_t reader) {
  Entity condition(check(dds_create_readcondition(reader, DDS_ANY_STATE), "create read condition"));
  check(dds_waitset_attach(handle(), condition.handle(), condition.handle()), "attach to waitset");
  conditions_.push_back(std::move(condition));
}

bool WaitSet::wait(double timeout_s) {
  dds_attach_t triggered[16];
  const dds_return_t n = dds_waitset_wait(handle(), triggered, 16, static_cast<dds_duration_t>(timeout_s * 1e9));
  check(n, "wait");
  return n > 0;
}

bool stop_requested() { return g_stop.load(); }

void install_stop_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

double monotonic_s() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

}  // namespace coop::dds
