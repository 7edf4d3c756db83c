// keystore_problem (keystore.hpp): the checks Fast DDS makes when a secure participant is
// created, made first with the same OpenSSL, so that a refusal names the file and the reason
// instead of Fast DDS's "cannot create participant".
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>

#include <filesystem>
#include <memory>

#include "core/dds/keystore.hpp"

namespace ddsrl::core::dds {
namespace fs = std::filesystem;

namespace {

template <class T, void (*F)(T*)>
struct Free {
  void operator()(T* p) const { F(p); }
};
using Bio = std::unique_ptr<BIO, Free<BIO, BIO_free_all>>;
using Cert = std::unique_ptr<X509, Free<X509, X509_free>>;
using Key = std::unique_ptr<EVP_PKEY, Free<EVP_PKEY, EVP_PKEY_free>>;
using Store = std::unique_ptr<X509_STORE, Free<X509_STORE, X509_STORE_free>>;
using StoreCtx = std::unique_ptr<X509_STORE_CTX, Free<X509_STORE_CTX, X509_STORE_CTX_free>>;
using Pkcs7 = std::unique_ptr<PKCS7, Free<PKCS7, PKCS7_free>>;

std::string ssl_error() {
  const unsigned long e = ERR_get_error();
  ERR_clear_error();
  if (e == 0) return "not in the expected format";
  char buf[256];
  ERR_error_string_n(e, buf, sizeof buf);
  return buf;
}

Bio open(const fs::path& p, std::string& why) {
  Bio b(BIO_new_file(p.c_str(), "r"));
  if (!b) why = p.string() + ": cannot be read (missing or not readable by this user)";
  return b;
}

Cert read_cert(const fs::path& p, std::string& why) {
  Bio b = open(p, why);
  if (!b) return nullptr;
  Cert c(PEM_read_bio_X509(b.get(), nullptr, nullptr, nullptr));
  if (!c) why = p.string() + ": not a PEM certificate (" + ssl_error() + ")";
  return c;
}

// A store that trusts `ca` alone, with the verification time now.
Store trusting(X509* ca) {
  Store s(X509_STORE_new());
  X509_STORE_add_cert(s.get(), ca);
  return s;
}

// The signed XML document `p7s` verified against the permissions CA, as Fast DDS does
// (S/MIME, text mode, the signer's certificate embedded or the CA's own).
// `content` (when given) receives the signed document.
std::string check_signed(const fs::path& p7s, X509* permissions_ca, std::string* content_text = nullptr) {
  std::string why;
  Bio b = open(p7s, why);
  if (!b) return why;
  BIO* content = nullptr;
  Pkcs7 p7(SMIME_read_PKCS7(b.get(), &content));
  Bio content_owner(content);
  if (!p7) return p7s.string() + ": not an S/MIME signed document (" + ssl_error() + ")";
  Store store = trusting(permissions_ca);
  STACK_OF(X509)* signers = sk_X509_new_null();
  sk_X509_push(signers, permissions_ca);
  Bio out(BIO_new(BIO_s_mem()));
  const int ok = PKCS7_verify(p7.get(), signers, store.get(), content, out.get(), PKCS7_TEXT);
  sk_X509_free(signers);
  if (ok != 1) {
    return p7s.string() + ": its signature does not verify against the permissions CA (tampered, or signed by " +
           "another CA: " + ssl_error() + ")";
  }
  if (content_text) {
    char* data = nullptr;
    const long n = BIO_get_mem_data(out.get(), &data);
    content_text->assign(data, n > 0 ? static_cast<std::size_t>(n) : 0);
  }
  return "";
}

// The common name of a certificate's subject ("" when it has none).
std::string common_name(X509* cert) {
  char cn[256] = {};
  const int n = X509_NAME_get_text_by_NID(X509_get_subject_name(cert), NID_commonName, cn, sizeof cn);
  return n > 0 ? std::string(cn, static_cast<std::size_t>(n)) : std::string();
}

// Whether one of the permissions document's grants names a subject whose CN is `cn`. Fast DDS
// picks the grant whose <subject_name> is the certificate's subject; a document of another
// role has none, and the participant is refused at creation.
bool grants_common_name(const std::string& xml, const std::string& cn) {
  const std::string open = "<subject_name>", close = "</subject_name>";
  for (std::size_t at = xml.find(open); at != std::string::npos; at = xml.find(open, at + 1)) {
    const std::size_t begin = at + open.size(), end = xml.find(close, begin);
    if (end == std::string::npos) return false;
    const std::string name = xml.substr(begin, end - begin);
    for (std::size_t part = 0; part < name.size();) {
      std::size_t comma = name.find(',', part);
      if (comma == std::string::npos) comma = name.size();
      std::string field = name.substr(part, comma - part);
      field.erase(0, field.find_first_not_of(' '));
      if (field == "CN=" + cn) return true;
      part = comma + 1;
    }
  }
  return false;
}

}  // namespace

std::string keystore_problem(const std::string& dir, const std::string& identity) {
  const fs::path d = fs::absolute(dir).lexically_normal();
  std::error_code ec;
  if (!fs::is_directory(d, ec)) return d.string() + ": no such keystore folder (make one with ddsrl security init)";
  if (!fs::is_directory(d / identity, ec)) {
    return (d / identity).string() + ": the keystore has no identity '" + identity + "' (ddsrl security init makes one per role)";
  }
  std::string why;
  const Cert identity_ca = read_cert(d / "identity_ca.pem", why);
  if (!identity_ca) return why;
  const Cert cert = read_cert(d / identity / "cert.pem", why);
  if (!cert) return why;
  {
    Store store = trusting(identity_ca.get());
    StoreCtx ctx(X509_STORE_CTX_new());
    X509_STORE_CTX_init(ctx.get(), store.get(), cert.get(), nullptr);
    if (X509_verify_cert(ctx.get()) != 1) {
      return (d / identity / "cert.pem").string() + ": does not verify against " + (d / "identity_ca.pem").string() +
             ": " + X509_verify_cert_error_string(X509_STORE_CTX_get_error(ctx.get()));
    }
  }
  {
    Bio b = open(d / identity / "key.pem", why);
    if (!b) return why;
    Key key(PEM_read_bio_PrivateKey(b.get(), nullptr, nullptr, nullptr));
    if (!key) return (d / identity / "key.pem").string() + ": not a PEM private key (" + ssl_error() + ")";
    if (X509_check_private_key(cert.get(), key.get()) != 1) {
      ERR_clear_error();
      return (d / identity / "key.pem").string() + ": is not the key of " + (d / identity / "cert.pem").string();
    }
  }
  const Cert permissions_ca = read_cert(d / "permissions_ca.pem", why);
  if (!permissions_ca) return why;
  if (std::string w = check_signed(d / "governance.p7s", permissions_ca.get()); !w.empty()) return w;
  std::string permissions;
  if (std::string w = check_signed(d / identity / "permissions.p7s", permissions_ca.get(), &permissions); !w.empty()) {
    return w;
  }
  if (const std::string cn = common_name(cert.get()); !grants_common_name(permissions, cn)) {
    return (d / identity / "permissions.p7s").string() + ": grants nothing to this folder's certificate (CN=" + cn +
           "): it is another identity's permissions (copied from another role's folder?)";
  }
  return "";
}

std::string keystore_identity_mismatch(const std::string& dir, const std::string& identity) {
  const fs::path cert_file = fs::absolute(dir).lexically_normal() / identity / "cert.pem";
  std::string why;
  const Cert cert = read_cert(cert_file, why);
  if (!cert) return "";  // keystore_problem's to say
  const std::string expected = "ddsrl-" + identity;
  const std::string got = common_name(cert.get());
  if (got == expected) return "";
  const std::string role = got.rfind("ddsrl-", 0) == 0 ? got.substr(6) : "";
  return cert_file.string() + ": is the certificate of " +
         (role.empty() ? (got.empty() ? std::string("no common name") : "CN=" + got) : "the '" + role + "' identity") +
         ", not of '" + identity + "' (CN=" + expected + "): the folder was copied from another role, and " +
         "it may do only what that role's permissions grant";
}

}  // namespace ddsrl::core::dds
