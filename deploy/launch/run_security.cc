#include "deploy/launch/run_security.h"

#include <openssl/bio.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/rand.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>
#include <sys/stat.h>

#include <filesystem>
#include <memory>
#include <vector>

#include "deploy/io/atomic_file.h"

namespace flotilla::deploy {
namespace {

namespace fs = std::filesystem;

// OpenSSL objects, freed with their own functions.
struct Free {
  void operator()(EVP_PKEY* k) const { EVP_PKEY_free(k); }
  void operator()(X509* x) const { X509_free(x); }
  void operator()(BIO* b) const { BIO_free(b); }
  void operator()(PKCS7* p) const { PKCS7_free(p); }
  void operator()(X509_EXTENSION* e) const { X509_EXTENSION_free(e); }
};
template <typename T>
using Owned = std::unique_ptr<T, Free>;

Status OpenSslError(const std::string& what) { return Status::Internal("DDS Security: cannot " + what + " (OpenSSL)"); }

std::string BioText(BIO* b) {
  char* data = nullptr;
  const long n = BIO_get_mem_data(b, &data);
  return std::string(data, static_cast<size_t>(n));
}

// An identity: a P-256 key (fast to make: a run has hundreds) and its
// certificate, signed by `issuer` (itself for the CA).
struct Credential {
  Owned<EVP_PKEY> key;
  Owned<X509> cert;
};

Status AddExtension(X509* cert, X509* issuer, int nid, const char* value) {
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, issuer, cert, nullptr, nullptr, 0);
  Owned<X509_EXTENSION> ext(X509V3_EXT_conf_nid(nullptr, &ctx, nid, value));
  if (!ext || X509_add_ext(cert, ext.get(), -1) != 1) return OpenSslError("add a certificate extension");
  return Status::Ok();
}

StatusOr<Credential> MakeCredential(const std::string& organisation, const std::string& common_name,
                                    const Credential* issuer) {
  Credential c;
  c.key.reset(EVP_EC_gen("P-256"));
  c.cert.reset(X509_new());
  if (!c.key || !c.cert) return OpenSslError("make a key");
  uint64_t serial = 0;
  if (RAND_bytes(reinterpret_cast<unsigned char*>(&serial), sizeof serial) != 1) return OpenSslError("draw a serial");
  X509* x = c.cert.get();
  X509_set_version(x, 2);
  ASN1_INTEGER_set_uint64(X509_get_serialNumber(x), serial >> 1);
  // Valid from a day ago (clocks of a lab's hosts differ) for ten years.
  X509_gmtime_adj(X509_getm_notBefore(x), -86400);
  X509_gmtime_adj(X509_getm_notAfter(x), 10L * 365 * 86400);
  X509_set_pubkey(x, c.key.get());
  X509_NAME* name = X509_get_subject_name(x);
  X509_NAME_add_entry_by_txt(name, "O", MBSTRING_UTF8, reinterpret_cast<const unsigned char*>(organisation.c_str()),
                             -1, -1, 0);
  X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_UTF8, reinterpret_cast<const unsigned char*>(common_name.c_str()),
                             -1, -1, 0);
  X509* signer_cert = issuer ? issuer->cert.get() : x;
  X509_set_issuer_name(x, X509_get_subject_name(signer_cert));
  const bool ca = issuer == nullptr;
  if (Status s = AddExtension(x, signer_cert, NID_basic_constraints, ca ? "critical,CA:TRUE" : "critical,CA:FALSE");
      !s.ok()) {
    return s;
  }
  if (Status s = AddExtension(x, signer_cert, NID_key_usage,
                              ca ? "critical,digitalSignature,keyCertSign,cRLSign" : "critical,digitalSignature,keyAgreement");
      !s.ok()) {
    return s;
  }
  if (X509_sign(x, issuer ? issuer->key.get() : c.key.get(), EVP_sha256()) <= 0) {
    return OpenSslError("sign a certificate");
  }
  return c;
}

StatusOr<std::string> CertificatePem(X509* x) {
  Owned<BIO> b(BIO_new(BIO_s_mem()));
  if (!b || PEM_write_bio_X509(b.get(), x) != 1) return OpenSslError("write a certificate");
  return BioText(b.get());
}

StatusOr<std::string> KeyPem(EVP_PKEY* k) {
  Owned<BIO> b(BIO_new(BIO_s_mem()));
  if (!b || PEM_write_bio_PrivateKey(b.get(), k, nullptr, nullptr, 0, nullptr, nullptr) != 1) {
    return OpenSslError("write a key");
  }
  return BioText(b.get());
}

// The subject as the permissions document must name it (RFC 2253, as
// Cyclone's access control compares it).
std::string SubjectRfc2253(X509* x) {
  Owned<BIO> b(BIO_new(BIO_s_mem()));
  X509_NAME_print_ex(b.get(), X509_get_subject_name(x), 0, XN_FLAG_RFC2253);
  return BioText(b.get());
}

// A clear-signed S/MIME document, as `openssl smime -sign -text` writes it.
StatusOr<std::string> Signed(const std::string& document, const Credential& ca) {
  const int flags = PKCS7_DETACHED | PKCS7_STREAM | PKCS7_TEXT;
  Owned<BIO> in(BIO_new_mem_buf(document.data(), static_cast<int>(document.size())));
  Owned<PKCS7> p7(PKCS7_sign(ca.cert.get(), ca.key.get(), nullptr, in.get(), flags));
  Owned<BIO> out(BIO_new(BIO_s_mem()));
  if (!in || !p7 || !out || SMIME_write_PKCS7(out.get(), p7.get(), in.get(), flags) != 1) {
    return OpenSslError("sign a document");
  }
  return BioText(out.get());
}

std::string Governance(uint32_t domain) {
  return R"(<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id>)" +
         std::to_string(domain) + R"(</id></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
)";
}

// What one process may write or read: topics, in the default partition
// (none named) or in the partitions named.
struct Access {
  bool publish;
  std::vector<bus::Topic> topics;
  std::vector<std::string> partitions;
};

// The bus as each process uses it (idl/README.md): nothing more.
std::vector<Access> AccessOf(const SecureProcess& p, int mailbox_group) {
  using bus::Topic;
  const std::string world = bus::kWorldPartition, hosts = "h*";
  switch (p.role) {
    case SecureRole::kWorld:
      return {{true, {Topic::kClock, Topic::kRunInfo, Topic::kWorldStatus, Topic::kPose, Topic::kRoster, Topic::kIntervention}, {}},
              {true, {Topic::kRuleEvent}, {world}},
              {true, {Topic::kLatchState, Topic::kLink, Topic::kTimeGrant}, {hosts}},
              {false, {Topic::kRobotStatus, Topic::kRunControl, Topic::kRunInfo}, {}},
              {false, {Topic::kLatchRequest, Topic::kRuleEvent, Topic::kLink, Topic::kTimeReport}, {world}}};
    case SecureRole::kAgent: {
      const std::string mine = bus::HostPartition(p.index, mailbox_group);
      return {{true, {Topic::kRobotStatus}, {}},
              {true, {Topic::kLatchRequest, Topic::kRuleEvent, Topic::kLink, Topic::kTimeReport}, {world}},
              {true, {Topic::kLink}, {hosts}},
              {false, {Topic::kClock, Topic::kRoster, Topic::kIntervention}, {}},
              {false, {Topic::kLatchState, Topic::kLink, Topic::kTimeGrant}, {mine}}};
    }
    case SecureRole::kMonitor:
      return {{true, {Topic::kRunControl}, {}},
              {false,
               {Topic::kRobotStatus, Topic::kPose, Topic::kWorldStatus, Topic::kClock, Topic::kRunInfo, Topic::kRoster,
                Topic::kIntervention},
               {}},
              {false, {Topic::kRuleEvent}, {world}},
              {false, {Topic::kLatchState, Topic::kLink}, {hosts}}};
    case SecureRole::kLauncher:
      return {{true, {Topic::kRunControl}, {}}, {false, {Topic::kWorldStatus, Topic::kPose}, {}}};
  }
  return {};
}

std::string Permissions(const SecureProcess& p, const std::string& subject, const RunSecuritySpec& spec) {
  std::string rules;
  for (const Access& a : AccessOf(p, spec.mailbox_group)) {
    const char* tag = a.publish ? "publish" : "subscribe";
    rules += std::string("        <") + tag + ">\n          <topics>";
    for (bus::Topic t : a.topics) rules += std::string("<topic>") + bus::TopicName(t) + "</topic>";
    rules += "</topics>\n";
    if (!a.partitions.empty()) {
      rules += "          <partitions>";
      for (const std::string& part : a.partitions) rules += "<partition>" + part + "</partition>";
      rules += "</partitions>\n";
    }
    rules += std::string("        </") + tag + ">\n";
  }
  return R"(<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name=")" +
         SecureName(p) + R"(">
      <subject_name>)" +
         subject + R"(</subject_name>
      <validity><not_before>2000-01-01T00:00:00</not_before><not_after>2100-01-01T00:00:00</not_after></validity>
      <allow_rule>
        <domains><id>)" +
         std::to_string(spec.domain) + "</id></domains>\n" + rules + R"(      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
)";
}

std::vector<SecureProcess> ProcessesOf(const RunSecuritySpec& spec) {
  std::vector<SecureProcess> out = {{SecureRole::kWorld, 0}, {SecureRole::kLauncher, 0}, {SecureRole::kMonitor, 0}};
  for (int k = 0; k < spec.agent_processes; ++k) out.push_back({SecureRole::kAgent, k});
  return out;
}

Status WriteProcess(const fs::path& dir, const SecureProcess& p, const RunSecuritySpec& spec, const Credential& ca,
                    const std::string& organisation) {
  const std::string name = SecureName(p);
  auto id = MakeCredential(organisation, name, &ca);
  if (!id.ok()) return id.status();
  auto cert = CertificatePem(id->cert.get());
  if (!cert.ok()) return cert.status();
  auto key = KeyPem(id->key.get());
  if (!key.ok()) return key.status();
  auto perms = Signed(Permissions(p, SubjectRfc2253(id->cert.get()), spec), ca);
  if (!perms.ok()) return perms.status();
  if (Status s = WriteFileAtomically((dir / (name + ".key.pem")).string(), *key, FileAccess::kOwnerOnly); !s.ok()) {
    return s;
  }
  if (Status s = WriteFileAtomically((dir / (name + ".pem")).string(), *cert); !s.ok()) return s;
  return WriteFileAtomically((dir / (name + ".permissions.p7s")).string(), *perms);
}

}  // namespace

std::string SecureName(const SecureProcess& p) {
  switch (p.role) {
    case SecureRole::kWorld: return "world";
    case SecureRole::kAgent: return "agent-" + std::to_string(p.index);
    case SecureRole::kMonitor: return "monitor";
    case SecureRole::kLauncher: return "launcher";
  }
  return "";
}

Status WriteRunSecurity(const std::string& dir_path, const RunSecuritySpec& spec) {
  const fs::path dir(dir_path);
  std::error_code ec;
  if (!fs::create_directory(dir, ec) || ec) {
    return Status::InvalidArgument(dir_path + ": cannot make the run's security folder" +
                                   (ec ? ": " + ec.message() : std::string(" (it exists)")));
  }
  fs::permissions(dir, fs::perms::owner_all, fs::perm_options::replace, ec);
  if (ec) return Status::Internal(dir_path + ": cannot make it private: " + ec.message());
  const std::string organisation = "flotilla run " + std::to_string(spec.run_id);
  auto ca = MakeCredential(organisation, "flotilla run " + std::to_string(spec.run_id) + " CA", nullptr);
  if (!ca.ok()) return ca.status();
  auto ca_pem = CertificatePem(ca->cert.get());
  if (!ca_pem.ok()) return ca_pem.status();
  if (Status s = WriteFileAtomically((dir / "ca.pem").string(), *ca_pem); !s.ok()) return s;
  auto governance = Signed(Governance(spec.domain), *ca);
  if (!governance.ok()) return governance.status();
  if (Status s = WriteFileAtomically((dir / "governance.p7s").string(), *governance); !s.ok()) return s;
  for (const SecureProcess& p : ProcessesOf(spec)) {
    if (Status s = WriteProcess(dir, p, spec, *ca, organisation); !s.ok()) return s;
  }
  return Status::Ok();
}

StatusOr<bus::SecurityFiles> SecurityFilesOf(const std::string& dir_path, const SecureProcess& p) {
  const fs::path dir(dir_path);
  const std::string name = SecureName(p);
  bus::SecurityFiles f{(dir / "ca.pem").string(),
                       (dir / (name + ".pem")).string(),
                       (dir / (name + ".key.pem")).string(),
                       (dir / "ca.pem").string(),
                       (dir / "governance.p7s").string(),
                       (dir / (name + ".permissions.p7s")).string()};
  for (const std::string* path : {&f.identity_ca, &f.certificate, &f.private_key, &f.governance, &f.permissions}) {
    std::error_code ec;
    if (!fs::is_regular_file(*path, ec)) {
      return Status::NotFound(*path + ": no DDS Security credentials of " + name + " for this run");
    }
  }
  return f;
}

StatusOr<std::optional<bus::SecurityFiles>> PlannedSecurity(const pb::RunPlan& plan, const SecureProcess& p) {
  if (!plan.security()) return std::optional<bus::SecurityFiles>();
  if (plan.run_dir().empty()) {
    return Status::InvalidArgument("a secure run's plan names no run folder (where its credentials are)");
  }
  auto f = SecurityFilesOf((fs::path(plan.run_dir()) / "security").string(), p);
  if (!f.ok()) return f.status();
  return std::optional<bus::SecurityFiles>(*f);
}

}  // namespace flotilla::deploy
