#include "coop/dds/dds.hpp"

#include <csignal>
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

Participant::Participant(dds_domainid_t domain)
    : Entity(check(dds_create_participant(domain, nullptr, nullptr), "create participant on domain " + std::to_string(domain))) {}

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
