#include "core/dds/keystore.hpp"

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>

#include "core/dds/participant.hpp"

namespace ddsrl::core::dds {
namespace fs = std::filesystem;

namespace {

// What each role publishes and subscribes (topic names of participant.cpp, without "ddsrl/";
// "x/shard-*" and "x/learner-*", fnmatch patterns as the permissions document allows, are the
// replay shards' and the learners' topics of core/dds/participant.hpp).
// Status is everyone's heartbeat; Control and Roster are read by every process of a run and
// written by the launcher (and `ddsrl control`, which uses its identity) alone.
struct Grant {
  std::vector<const char*> publish, subscribe;
};
const std::map<std::string, Grant>& grants() {
  static const std::map<std::string, Grant> g = {
      {"launcher", {{"control", "roster", "status"}, {"status", "parameters", "control", "roster"}}},
      {"replay",
       {{"sample_reply", "sample_reply/learner-*", "progress", "status"},
        {"experience", "experience/shard-*", "sample_request", "sample_request/shard-*", "priorities",
         "priorities/shard-*", "control", "roster"}}},
      {"learner",
       {{"parameters", "sample_request", "sample_request/shard-*", "priorities", "priorities/shard-*", "status",
         "gradient", "learner_state"},
        {"sample_reply", "sample_reply/learner-*", "progress", "control", "roster", "gradient", "learner_state"}}},
      {"actor", {{"experience", "experience/shard-*", "status"}, {"parameters", "progress", "control", "roster"}}},
      {"monitor", {{}, {"status"}}},
  };
  return g;
}

std::string subject(const std::string& role) { return "CN=ddsrl-" + role + ",O=ddsrl"; }

std::string topics(const std::vector<const char*>& names) {
  std::string s = "<topics>";
  for (const char* n : names) s += "<topic>ddsrl/" + std::string(n) + "</topic>";
  return s + "</topics>";
}

std::string domains() { return "<domains><id_range><min>0</min><max>" + std::to_string(kMaxDomain) + "</max></id_range></domains>"; }

// UTC time `days` from now: `iso` as the XML documents want it, else as openssl's -startdate.
std::string utc(int days, bool iso) {
  const std::time_t t = std::time(nullptr) + static_cast<std::time_t>(days) * 86400;
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, iso ? "%Y-%m-%dT%H:%M:%S" : "%Y%m%d%H%M%SZ", &tm);
  return buf;
}

// Runs `args` (args[0] looked up on PATH, no shell); throws with its output when it fails.
void run(const std::vector<std::string>& args, const std::string& what) {
  int out[2];
  if (pipe(out) != 0) throw std::runtime_error(what + ": pipe: " + std::strerror(errno));
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(what + ": fork: " + std::strerror(errno));
  if (pid == 0) {
    dup2(out[1], 1);
    dup2(out[1], 2);
    close(out[0]);
    close(out[1]);
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execvp(argv[0], argv.data());
    const std::string msg = args[0] + ": " + std::strerror(errno) + " (Debian: apt-get install openssl)\n";
    (void)!write(2, msg.data(), msg.size());
    _exit(127);
  }
  close(out[1]);
  std::string text;
  char buf[4096];
  for (ssize_t n; (n = read(out[0], buf, sizeof buf)) != 0;) {
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) break;
    if (text.size() < 64 * 1024) text.append(buf, static_cast<std::size_t>(n));
  }
  close(out[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw std::runtime_error(what + " failed (" + args[0] + " " + args[1] + "): " + text);
  }
}

void write_file(const fs::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
  if (!f.flush()) throw std::runtime_error(p.string() + ": cannot be written");
}

}  // namespace

std::string permissions_xml(const std::string& role, const std::string& not_before, const std::string& not_after) {
  const auto it = grants().find(role);
  if (it == grants().end()) throw std::invalid_argument("no role named '" + role + "'");
  // Partitions are run names; without a <partitions> element a rule would match only the
  // empty partition. "*" admits every run: the run is not a security boundary, the CA is.
  const std::string partitions = "<partitions><partition>*</partition></partitions>";
  std::string rule = "<allow_rule>" + domains();
  if (!it->second.publish.empty()) rule += "<publish>" + topics(it->second.publish) + partitions + "</publish>";
  rule += "<subscribe>" + topics(it->second.subscribe) + partitions + "</subscribe></allow_rule>";
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
         "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
         "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd\">\n"
         "<permissions><grant name=\"ddsrl-" + role + "\"><subject_name>" + subject(role) +
         "</subject_name><validity><not_before>" + not_before + "</not_before><not_after>" + not_after +
         "</not_after></validity>" + rule + "<default>DENY</default></grant></permissions>\n</dds>\n";
}

std::string governance_xml() {
  // ENCRYPT rather than SIGN: Parameters are the trained policy and Experience what the robots
  // see, both worth keeping from an eavesdropper, and AES-GCM encrypts and authenticates in one
  // pass (AES-NI), so signing only would save little. rtps_protection_kind stays NONE: every
  // submessage and payload is already protected; a second whole-message layer costs a pass.
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
         "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
         "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd\">\n"
         "<domain_access_rules><domain_rule>" + domains() +
         "<allow_unauthenticated_participants>false</allow_unauthenticated_participants>"
         "<enable_join_access_control>true</enable_join_access_control>"
         "<discovery_protection_kind>ENCRYPT</discovery_protection_kind>"
         "<liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>"
         "<rtps_protection_kind>NONE</rtps_protection_kind>"
         "<topic_access_rules><topic_rule><topic_expression>*</topic_expression>"
         "<enable_discovery_protection>true</enable_discovery_protection>"
         "<enable_liveliness_protection>true</enable_liveliness_protection>"
         "<enable_read_access_control>true</enable_read_access_control>"
         "<enable_write_access_control>true</enable_write_access_control>"
         "<metadata_protection_kind>ENCRYPT</metadata_protection_kind>"
         "<data_protection_kind>ENCRYPT</data_protection_kind>"
         "</topic_rule></topic_access_rules></domain_rule></domain_access_rules>\n</dds>\n";
}

void init_keystore(const std::string& dir, const KeystoreOptions& o) {
  if (dir.empty()) throw std::runtime_error("security init: no folder given");
  if (o.days < 1 || o.days > 36500) throw std::runtime_error("security init: --days must be 1..36500");
  const fs::path target = fs::absolute(dir).lexically_normal();
  std::error_code ec;
  if (fs::exists(fs::symlink_status(target, ec))) {
    throw std::runtime_error(target.string() + " exists: a keystore is never overwritten (its CAs are what every " +
                             "host trusts); choose a new folder or remove this one");
  }
  const fs::path parent = target.parent_path();
  if (!fs::is_directory(parent, ec)) throw std::runtime_error(parent.string() + ": no such folder");
  const fs::path tmp = parent / ("." + target.filename().string() + ".tmp-" + std::to_string(getpid()));
  const mode_t old_umask = umask(077);  // every key 0600, every folder 0700
  struct Cleanup {
    fs::path p;
    mode_t mask;
    bool done = false;
    ~Cleanup() {
      umask(mask);
      std::error_code e;
      if (!done) fs::remove_all(p, e);
    }
  } cleanup{tmp, old_umask};
  if (mkdir(tmp.c_str(), 0700) != 0) {
    throw std::runtime_error(parent.string() + ": cannot create the keystore here: " + std::strerror(errno));
  }
  fs::create_directory(tmp / "private");
  const std::string ssl = o.openssl;
  const std::string start = utc(-o.days_before_now, false);
  const std::string end = utc(o.days - o.days_before_now, false);
  // ECDSA P-256 keys: what PKI-DH signs its handshake with, and small.
  const std::vector<std::string> ec_key = {"-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes"};
  const auto make_ca = [&](const std::string& name, const std::string& cn) {
    // A CA by the `openssl ca` path would need a config; a self-signed request with a chosen
    // start date does the same for the roots.
    std::vector<std::string> a = {ssl, "req", "-x509"};
    a.insert(a.end(), ec_key.begin(), ec_key.end());
    a.insert(a.end(), {"-keyout", (tmp / "private" / (name + ".key")).string(), "-out", (tmp / (name + ".pem")).string(),
                       "-days", std::to_string(std::max(1, o.days + 1)), "-subj", "/O=ddsrl/CN=" + cn, "-addext",
                       "basicConstraints=critical,CA:TRUE", "-addext",
                       "keyUsage=critical,keyCertSign,cRLSign,digitalSignature"});
    run(a, "creating the " + cn);
  };
  make_ca("identity_ca", "ddsrl identity CA");
  make_ca("permissions_ca", "ddsrl permissions CA");
  write_file(tmp / "governance.xml", governance_xml());
  const auto sign = [&](const fs::path& xml, const fs::path& p7s) {
    run({ssl, "smime", "-sign", "-text", "-in", xml.string(), "-out", p7s.string(), "-signer",
         (tmp / "permissions_ca.pem").string(), "-inkey", (tmp / "private" / "permissions_ca.key").string()},
        "signing " + xml.filename().string());
  };
  sign(tmp / "governance.xml", tmp / "governance.p7s");
  // The CA database `openssl x509 -req` cannot back-date; `openssl ca` can, with a minimal
  // config of its own in the private folder.
  const fs::path db = tmp / "private" / "ca";
  fs::create_directory(db);
  write_file(db / "index.txt", "");
  write_file(db / "serial", "1000\n");
  write_file(db / "ca.cnf",
             "[ca]\ndefault_ca=ddsrl\n[ddsrl]\ndatabase=" + (db / "index.txt").string() + "\nserial=" + (db / "serial").string() +
                 "\nnew_certs_dir=" + db.string() + "\ndefault_md=sha256\npolicy=any\nunique_subject=no\n"
                 "copy_extensions=none\n[any]\norganizationName=supplied\ncommonName=supplied\n[leaf]\n"
                 "basicConstraints=critical,CA:FALSE\nkeyUsage=critical,digitalSignature,keyAgreement\n");
  for (const char* r : kRoles) {
    const std::string role = r;
    const fs::path d = tmp / role;
    fs::create_directory(d);
    std::vector<std::string> req = {ssl, "req", "-new"};
    req.insert(req.end(), ec_key.begin(), ec_key.end());
    req.insert(req.end(), {"-keyout", (d / "key.pem").string(), "-out", (db / (role + ".csr")).string(), "-subj",
                           "/O=ddsrl/CN=ddsrl-" + role});
    run(req, "creating the " + role + " key");
    run({ssl, "ca", "-batch", "-notext", "-config", (db / "ca.cnf").string(), "-extensions", "leaf", "-cert",
         (tmp / "identity_ca.pem").string(), "-keyfile", (tmp / "private" / "identity_ca.key").string(), "-in",
         (db / (role + ".csr")).string(), "-out", (d / "cert.pem").string(), "-startdate", start, "-enddate", end},
        "issuing the " + role + " certificate");
    write_file(d / "permissions.xml", permissions_xml(role, utc(-o.days_before_now, true), utc(o.days - o.days_before_now, true)));
    sign(d / "permissions.xml", d / "permissions.p7s");
  }
  // Readable by the group that runs the fleet: everything but the keys.
  for (const auto& e : fs::recursive_directory_iterator(tmp)) {
    const bool secret = e.path().extension() == ".key" || e.path().filename() == "key.pem" ||
                        e.path().parent_path().filename() == "ca" || e.path().filename() == "private";
    if (!secret) fs::permissions(e.path(), e.is_directory() ? fs::perms(0750) : fs::perms(0640));
  }
  fs::permissions(tmp, fs::perms(0750));
  if (rename(tmp.c_str(), target.c_str()) != 0) {
    throw std::runtime_error(target.string() + ": cannot be created: " + std::strerror(errno));
  }
  cleanup.done = true;
}

std::vector<std::pair<std::string, std::string>> security_properties(const std::string& dir, const std::string& identity) {
  const fs::path d = fs::absolute(dir).lexically_normal();
  // Fast DDS 2.9 takes "file://" and the path after it.
  const auto uri = [](const fs::path& p) { return "file://" + p.string(); };
  const std::string auth = "dds.sec.auth.builtin.PKI-DH.";
  const std::string access = "dds.sec.access.builtin.Access-Permissions.";
  return {
      {"dds.sec.auth.plugin", "builtin.PKI-DH"},
      {auth + "identity_ca", uri(d / "identity_ca.pem")},
      {auth + "identity_certificate", uri(d / identity / "cert.pem")},
      {auth + "private_key", uri(d / identity / "key.pem")},
      {"dds.sec.access.plugin", "builtin.Access-Permissions"},
      {access + "permissions_ca", uri(d / "permissions_ca.pem")},
      {access + "governance", uri(d / "governance.p7s")},
      {access + "permissions", uri(d / identity / "permissions.p7s")},
      {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"},
  };
}

}  // namespace ddsrl::core::dds
