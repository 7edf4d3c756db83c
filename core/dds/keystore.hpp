// A DDS Security keystore (`ddsrl security init DIR`, README "Security"): the files Fast DDS
// 2.9's builtin plugins read, one identity per role. Layout:
//   DIR/identity_ca.pem      the identity CA's certificate: who may join (PKI-DH)
//   DIR/permissions_ca.pem   the permissions CA's certificate: who signs the two XML documents
//   DIR/governance.p7s       what the domains protect (signed; governance.xml beside it, readable)
//   DIR/ROLE/cert.pem        ROLE's identity certificate, subject CN=ddsrl-ROLE,O=ddsrl
//   DIR/ROLE/key.pem         its private key (0600)
//   DIR/ROLE/permissions.p7s what ROLE may publish and subscribe (signed; .xml beside it)
//   DIR/private/*.key        the two CA keys (0600 in a 0700 folder): needed only to issue
//                            again; move them off the fleet's hosts
// for ROLE in kRoles. Every process of a run uses one identity: the fleet roles theirs, the
// launcher and `ddsrl control` "launcher", `ddsrl top` "monitor".
//
// init_keystore runs Debian's `openssl` command (no shell; arguments as a vector), so the
// keys are made by the same library Fast DDS verifies them with.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace ddsrl::core::dds {

inline constexpr const char* kRoles[] = {"launcher", "replay", "learner", "actor", "monitor"};

struct KeystoreOptions {
  int days = 365;  // validity of the certificates and permission grants, from now
  // Certificates valid from `days_before_now` days ago (tests make expired ones with days <
  // days_before_now; 0 otherwise).
  int days_before_now = 0;
  std::string openssl = "openssl";  // the command
};

// Creates the keystore in `dir`, which must not exist (a keystore is never overwritten: its
// CA keys are what every host trusts). It is made in a sibling temporary folder and renamed
// into place, so a failure leaves nothing. Throws std::runtime_error naming the folder or the
// openssl step and its message.
void init_keystore(const std::string& dir, const KeystoreOptions& options = {});

// The permissions document of `role` (kRoles) valid from `not_before` to `not_after`
// (YYYY-MM-DDTHH:MM:SS, UTC): the topics it may publish and subscribe on any partition of
// domains 0..kMaxDomain; everything else denied. Throws std::invalid_argument for another role.
std::string permissions_xml(const std::string& role, const std::string& not_before, const std::string& not_after);

// The governance document: unauthenticated participants refused, join access control, and
// every topic's discovery, liveliness, metadata and data encrypted (README "Security" says why).
std::string governance_xml();

// Why the keystore `dir` cannot give `identity` a secure participant ("" when it can): a file
// missing or unreadable, a certificate that does not verify against the identity CA (expired,
// not yet valid, another CA), a key that is not the certificate's, or a governance or
// permissions document whose signature does not verify against the permissions CA (tampered,
// another CA) or that grants nothing to the certificate's subject (another identity's). The
// message names the file.
std::string keystore_problem(const std::string& dir, const std::string& identity);

// Why the certificate of identity folder `identity` is not that identity's ("" when its subject
// is CN=ddsrl-IDENTITY, or when keystore_problem has something to say about the file): a
// folder copied from another role. Such a certificate still authenticates (it is signed by the
// CA), but grants only its own role's permissions, so a process using it fails later, at the
// first writer or reader those permissions deny. The launcher refuses it before it starts a
// process; a role started by hand warns (the permissions decide).
std::string keystore_identity_mismatch(const std::string& dir, const std::string& identity);

// The Fast DDS participant properties (name, value) that enable PKI-DH authentication,
// Access-Permissions and AES-GCM-GMAC with `identity` of keystore `dir` (absolute file: URIs).
std::vector<std::pair<std::string, std::string>> security_properties(const std::string& dir,
                                                                     const std::string& identity);

}  // namespace ddsrl::core::dds
