#include "idl/sender.h"

#include <charconv>
#include <cstring>
#include <vector>

namespace flotilla::bus {

namespace {

constexpr std::string_view kMagic = "flotilla/1";

struct RoleText {
  Role role;
  const char* name;
};
constexpr RoleText kRoles[] = {{Role::kWorld, "world"},       {Role::kAgent, "agent"},   {Role::kLauncher, "launcher"},
                               {Role::kMonitor, "monitor"},   {Role::kReplay, "replay"}};

template <typename T>
bool ParseNumber(std::string_view s, T& out) {
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && end == s.data() + s.size();
}

}  // namespace

const char* RoleName(Role r) {
  for (const RoleText& t : kRoles) {
    if (t.role == r) return t.name;
  }
  return "unknown";
}

std::string EncodeIdentity(const Identity& id) {
  std::string s = std::string(kMagic) + " role=" + RoleName(id.role) + " run=" + std::to_string(id.run_id);
  if (id.host >= 0) s += " host=" + std::to_string(id.host);
  return s;
}

std::optional<Identity> ParseIdentity(std::string_view text) {
  if (text.substr(0, kMagic.size()) != kMagic) return std::nullopt;
  text.remove_prefix(kMagic.size());
  Identity id;
  bool role = false, run = false;
  while (!text.empty()) {
    if (text.front() != ' ') return std::nullopt;
    text.remove_prefix(1);
    const size_t end = std::min(text.find(' '), text.size());
    const std::string_view field = text.substr(0, end);
    text.remove_prefix(end);
    const size_t eq = field.find('=');
    if (eq == std::string_view::npos) return std::nullopt;
    const std::string_view key = field.substr(0, eq), value = field.substr(eq + 1);
    if (key == "role") {
      for (const RoleText& t : kRoles) {
        if (value == t.name) id.role = t.role;
      }
      role = id.role != Role::kUnknown;
      if (!role) return std::nullopt;
    } else if (key == "run") {
      run = ParseNumber(value, id.run_id);
      if (!run) return std::nullopt;
    } else if (key == "host") {
      if (!ParseNumber(value, id.host) || id.host < 0) return std::nullopt;
    } else {
      return std::nullopt;
    }
  }
  if (!role || !run) return std::nullopt;
  return id;
}

bool SameParticipant(const dds_guid_t& a, const dds_guid_t& b) { return std::memcmp(a.v, b.v, sizeof a.v) == 0; }

dds_guid_t GuidOf(dds_entity_t participant) {
  dds_guid_t g{};
  dds_get_guid(participant, &g);
  return g;
}

const Sender* Senders::Of(dds_instance_handle_t publication) {
  auto it = known_.find(publication);
  if (it == known_.end()) {
    Refresh();
    it = known_.find(publication);
  }
  return it == known_.end() ? nullptr : &it->second;
}

void Senders::Refresh() {
  dds_subscription_matched_status_t st{};
  if (dds_get_subscription_matched_status(reader_, &st) != DDS_RETCODE_OK || st.total_count == seen_total_) return;
  std::vector<dds_instance_handle_t> handles(std::max<uint32_t>(st.current_count, 16));
  dds_return_t n = dds_get_matched_publications(reader_, handles.data(), handles.size());
  if (n > static_cast<dds_return_t>(handles.size())) {
    handles.resize(static_cast<size_t>(n));
    n = dds_get_matched_publications(reader_, handles.data(), handles.size());
  }
  if (n < 0) return;
  seen_total_ = st.total_count;
  for (dds_return_t i = 0; i < n && i < static_cast<dds_return_t>(handles.size()); ++i) {
    if (known_.count(handles[i])) continue;
    dds_builtintopic_endpoint_t* e = dds_get_matched_publication_data(reader_, handles[i]);
    if (!e) continue;
    Sender s;
    std::memcpy(s.participant.v, e->participant_key.v, sizeof s.participant.v);
    void* data = nullptr;
    size_t size = 0;
    if (e->qos && dds_qget_userdata(e->qos, &data, &size) && data) {
      if (auto id = ParseIdentity(std::string_view(static_cast<const char*>(data), size))) s.id = *id;
    }
    dds_free(data);
    dds_builtintopic_free_endpoint(e);
    known_.emplace(handles[i], s);
  }
}

}  // namespace flotilla::bus
