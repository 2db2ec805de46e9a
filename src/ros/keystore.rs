//! SROS2 keystores: one certificate authority, and per enclave an identity and the
//! permissions its participant is granted, laid out as `ros2 security create_keystore` and
//! `create_enclave` lay them out, so that ROS 2 tools and DDS implementations read them too.
//!
//! ```text
//! DIR/public/ca.cert.pem         identity_ca.cert.pem, permissions_ca.cert.pem -> ca.cert.pem
//! DIR/private/ca.key.pem         identity_ca.key.pem, permissions_ca.key.pem -> ca.key.pem
//! DIR/enclaves/governance.xml    and governance.p7s, signed by the CA
//! DIR/enclaves/<enclave>/        cert.pem, key.pem, permissions.xml, permissions.p7s, and
//!                                links to the CA certificates and the governance
//! ```
//!
//! The governance encrypts discovery, liveliness and every topic's data and admits no
//! unauthenticated participant; each enclave's permissions allow exactly its own topics, all
//! else denied. The cryptography is OpenSSL's.

use std::path::{Path, PathBuf};

use openssl::asn1::Asn1Time;
use openssl::bn::{BigNum, MsbOption};
use openssl::ec::{EcGroup, EcKey};
use openssl::hash::MessageDigest;
use openssl::nid::Nid;
use openssl::pkcs7::{Pkcs7, Pkcs7Flags};
use openssl::pkey::{PKey, Private};
use openssl::stack::Stack;
use openssl::x509::extension::{BasicConstraints, KeyUsage};
use openssl::x509::{X509Builder, X509NameBuilder, X509};

use crate::control::config::{check_topic_name, Security, Strategy, Topics};
use crate::error::{write_file, Error, Result};

/// The enclaves of wakesteer's two nodes.
pub const CONTROLLER_ENCLAVE: &str = "/wakesteer/controller";
pub const PLANT_ENCLAVE: &str = "/wakesteer/plant";

/// How long the CA and the identities are valid [days]: as SROS2's (ten years).
const VALID_DAYS: u32 = 3650;

/// What one enclave's participant may publish and subscribe to: ROS 2 topic names, and the
/// nodes whose parameter services it serves.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Policy {
    pub publish: Vec<String>,
    pub subscribe: Vec<String>,
    pub nodes: Vec<String>,
}

impl Policy {
    /// The controller: it reads wind, turbine states and the clock, and writes setpoints and
    /// its decisions.
    pub fn controller(t: &Topics) -> Policy {
        Policy {
            publish: vec![t.yaw_setpoints.clone(), t.decision.clone()],
            subscribe: vec![
                t.wind_condition.clone(),
                t.turbine_states.clone(),
                t.clock.clone(),
            ],
            nodes: vec!["wakesteer_controller".into()],
        }
    }

    /// The plant: it writes wind, turbine states and the clock, and reads setpoints.
    pub fn plant(t: &Topics) -> Policy {
        Policy {
            publish: vec![
                t.wind_condition.clone(),
                t.turbine_states.clone(),
                t.clock.clone(),
            ],
            subscribe: vec![t.yaw_setpoints.clone()],
            nodes: vec!["wakesteer_plant".into()],
        }
    }

    /// The policy `keystore enclave` grants: the topics and nodes named, or, with none
    /// named, those of wakesteer's own enclave of that name on the default topics.
    pub fn for_enclave(
        enclave: &str,
        publish: Vec<String>,
        subscribe: Vec<String>,
        nodes: Vec<String>,
    ) -> Result<Policy> {
        check_enclave_name(enclave)?;
        if !(publish.is_empty() && subscribe.is_empty() && nodes.is_empty()) {
            let policy = Policy {
                publish,
                subscribe,
                nodes,
            };
            policy.validate()?;
            return Ok(policy);
        }
        match enclave {
            CONTROLLER_ENCLAVE => Ok(Policy::controller(&Topics::default())),
            PLANT_ENCLAVE => Ok(Policy::plant(&Topics::default())),
            _ => Err(Error::invalid(
                "enclave",
                format!(
                    "{enclave:?} is not {CONTROLLER_ENCLAVE} or {PLANT_ENCLAVE}: name what it \
                     may do with --publish, --subscribe and --node"
                ),
            )),
        }
    }

    /// The DDS topic names this policy lets its participant write and read. ROS 2 topics
    /// are `rt/` + the name; every ROS 2 participant also shares `ros_discovery_info` and
    /// `rt/parameter_events`, writes `rt/rosout`, and serves its nodes' parameter services
    /// (requests on `rq/<node>/...`, replies on `rr/<node>/...`).
    fn dds_topics(&self) -> (Vec<String>, Vec<String>) {
        let rt = |names: &[String]| names.iter().map(|n| format!("rt{n}")).collect::<Vec<_>>();
        let mut publish = rt(&self.publish);
        let mut subscribe = rt(&self.subscribe);
        publish
            .extend(["ros_discovery_info", "rt/parameter_events", "rt/rosout"].map(String::from));
        subscribe.extend(["ros_discovery_info", "rt/parameter_events"].map(String::from));
        for node in &self.nodes {
            publish.push(format!("rr/{node}/*"));
            subscribe.push(format!("rq/{node}/*"));
        }
        (publish, subscribe)
    }

    fn validate(&self) -> Result<()> {
        for (field, names) in [("publish", &self.publish), ("subscribe", &self.subscribe)] {
            for name in names {
                check_topic_name(name)
                    .map_err(|r| Error::invalid(field, format!("{name:?} {r}")))?;
            }
        }
        for node in &self.nodes {
            if node.is_empty() || !node.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
                return Err(Error::invalid(
                    "node",
                    format!("{node:?} may hold only letters, digits and _"),
                ));
            }
        }
        Ok(())
    }
}

/// A keystore on disk: its folder, with the CA in it.
#[derive(Debug, Clone)]
pub struct Keystore {
    root: PathBuf,
}

impl Keystore {
    /// Makes a keystore in `dir` (which must not exist, or be empty): a new CA, and the
    /// governance it signs.
    pub fn create(dir: &Path) -> Result<Keystore> {
        if dir.exists() {
            let empty = std::fs::read_dir(dir)
                .map_err(Error::io(dir))?
                .next()
                .is_none();
            if !empty {
                return Err(Error::Parse {
                    path: dir.to_owned(),
                    reason: "is not empty: a keystore is made in a new folder".into(),
                });
            }
        }
        let k = Keystore {
            root: dir.to_owned(),
        };
        for sub in ["public", "private", "enclaves"] {
            let d = dir.join(sub);
            std::fs::create_dir_all(&d).map_err(Error::io(&d))?;
        }
        let key = new_key()?;
        let cert = certificate("wakesteer CA", &key, None)?;
        write_file(&k.ca_cert_path(), pem(cert.to_pem())?)?;
        write_private(&k.ca_key_path(), &pem(key.private_key_to_pem_pkcs8())?)?;
        for role in ["identity_ca", "permissions_ca"] {
            link(
                "ca.cert.pem",
                &dir.join("public").join(format!("{role}.cert.pem")),
            )?;
            link(
                "ca.key.pem",
                &dir.join("private").join(format!("{role}.key.pem")),
            )?;
        }
        let governance = governance_xml();
        let enclaves = dir.join("enclaves");
        write_file(&enclaves.join("governance.xml"), &governance)?;
        write_file(
            &enclaves.join("governance.p7s"),
            sign(&governance, &cert, &key)?,
        )?;
        Ok(k)
    }

    /// An existing keystore: `dir` must hold the CA's certificate and key.
    pub fn open(dir: &Path) -> Result<Keystore> {
        let k = Keystore {
            root: dir.to_owned(),
        };
        for f in [k.ca_cert_path(), k.ca_key_path()] {
            if !f.is_file() {
                return Err(Error::Parse {
                    path: f,
                    reason: format!("missing: {} is not a keystore", dir.display()),
                });
            }
        }
        Ok(k)
    }

    /// The folder of enclave `name` (`/a/b` → `DIR/enclaves/a/b`).
    pub fn enclave_dir(&self, name: &str) -> PathBuf {
        self.root
            .join("enclaves")
            .join(name.trim_start_matches('/'))
    }

    /// Makes enclave `name` (`/`-separated, e.g. `/wakesteer/controller`): a key and an
    /// identity certificate whose subject is `CN=name`, and its permissions, granted by the
    /// CA. An existing enclave of that name is replaced.
    pub fn create_enclave(&self, name: &str, policy: &Policy) -> Result<PathBuf> {
        check_enclave_name(name)?;
        policy.validate()?;
        let ca_cert = read_certificate(&self.ca_cert_path())?;
        let ca_key = read_private_key(&self.ca_key_path())?;
        let dir = self.enclave_dir(name);
        std::fs::create_dir_all(&dir).map_err(Error::io(&dir))?;
        let key = new_key()?;
        let cert = certificate(name, &key, Some((&ca_cert, &ca_key)))?;
        write_file(&dir.join("cert.pem"), pem(cert.to_pem())?)?;
        write_private(&dir.join("key.pem"), &pem(key.private_key_to_pem_pkcs8())?)?;
        let permissions = permissions_xml(name, policy, &cert)?;
        write_file(&dir.join("permissions.xml"), &permissions)?;
        write_file(
            &dir.join("permissions.p7s"),
            sign(&permissions, &ca_cert, &ca_key)?,
        )?;
        // Relative links, as SROS2 makes them, so the keystore can be moved whole.
        let up = "../".repeat(name.trim_start_matches('/').split('/').count());
        for (target, file) in [
            (
                format!("{up}../public/identity_ca.cert.pem"),
                "identity_ca.cert.pem",
            ),
            (
                format!("{up}../public/permissions_ca.cert.pem"),
                "permissions_ca.cert.pem",
            ),
            (format!("{up}governance.p7s"), "governance.p7s"),
        ] {
            link(&target, &dir.join(file))?;
        }
        Ok(dir)
    }

    fn ca_cert_path(&self) -> PathBuf {
        self.root.join("public").join("ca.cert.pem")
    }

    fn ca_key_path(&self) -> PathBuf {
        self.root.join("private").join("ca.key.pem")
    }
}

/// A keystore made for one run, with both of wakesteer's enclaves, removed when dropped.
#[derive(Debug)]
pub struct Throwaway {
    dir: PathBuf,
}

impl Throwaway {
    /// Makes a keystore in the temporary folder and points both nodes' security at it,
    /// each granted its own topics.
    pub fn secure(
        controller: &mut Option<Security>,
        controller_topics: &Topics,
        plant: &mut Option<Security>,
        plant_topics: &Topics,
    ) -> Result<Throwaway> {
        let dir = std::env::temp_dir().join(format!("wakesteer-keystore-{}", std::process::id()));
        let t = Throwaway { dir };
        let k = Keystore::create(&t.dir)?;
        k.create_enclave(CONTROLLER_ENCLAVE, &Policy::controller(controller_topics))?;
        k.create_enclave(PLANT_ENCLAVE, &Policy::plant(plant_topics))?;
        for s in [controller, plant] {
            *s = Some(Security {
                keystore: t.dir.clone(),
                enclave: None,
                strategy: Strategy::Enforce,
            });
        }
        Ok(t)
    }
}

impl Drop for Throwaway {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn check_enclave_name(name: &str) -> Result<()> {
    check_topic_name(name).map_err(|r| Error::invalid("enclave", format!("{name:?} {r}")))
}

type SslResult<T> = std::result::Result<T, openssl::error::ErrorStack>;

fn ssl(what: &'static str) -> impl Fn(openssl::error::ErrorStack) -> Error {
    move |e| Error::invalid(what, format!("OpenSSL failed: {e}"))
}

/// A PEM certificate from `path`, a refusal naming the file otherwise.
pub(super) fn read_certificate(path: &Path) -> Result<X509> {
    X509::from_pem(&crate::error::read_bytes(path)?)
        .map_err(|e| invalid_file(path, "a PEM certificate", e))
}

/// An unencrypted PEM private key from `path`, a refusal naming the file otherwise.
pub(super) fn read_private_key(path: &Path) -> Result<PKey<Private>> {
    PKey::private_key_from_pem(&crate::error::read_bytes(path)?)
        .map_err(|e| invalid_file(path, "an unencrypted PEM private key", e))
}

/// `path` is not `what` as OpenSSL reads it.
pub(super) fn invalid_file(path: &Path, what: &str, e: openssl::error::ErrorStack) -> Error {
    Error::Parse {
        path: path.to_owned(),
        reason: format!("is not {what} ({e})"),
    }
}

fn pem(bytes: SslResult<Vec<u8>>) -> Result<Vec<u8>> {
    bytes.map_err(ssl("PEM encoding"))
}

/// An ECDSA P-256 key, as SROS2 makes.
fn new_key() -> Result<PKey<Private>> {
    EcGroup::from_curve_name(Nid::X9_62_PRIME256V1)
        .and_then(|g| EcKey::generate(&g))
        .and_then(PKey::from_ec_key)
        .map_err(ssl("key generation"))
}

/// A certificate for `common_name` and `key`: self-signed as a CA without an issuer, else an
/// end identity signed by the issuer's certificate and key.
fn certificate(
    common_name: &str,
    key: &PKey<Private>,
    issuer: Option<(&X509, &PKey<Private>)>,
) -> Result<X509> {
    let build = || -> SslResult<X509> {
        let mut name = X509NameBuilder::new()?;
        name.append_entry_by_nid(Nid::COMMONNAME, common_name)?;
        let name = name.build();
        let mut b = X509Builder::new()?;
        b.set_version(2)?;
        let mut serial = BigNum::new()?;
        serial.rand(127, MsbOption::MAYBE_ZERO, false)?;
        let (serial, from, to) = (
            serial.to_asn1_integer()?,
            Asn1Time::days_from_now(0)?,
            Asn1Time::days_from_now(VALID_DAYS)?,
        );
        b.set_serial_number(&serial)?;
        b.set_subject_name(&name)?;
        b.set_pubkey(key)?;
        b.set_not_before(&from)?;
        b.set_not_after(&to)?;
        match issuer {
            None => {
                b.set_issuer_name(&name)?;
                b.append_extension(BasicConstraints::new().critical().ca().build()?)?;
                // It also signs the governance and permissions documents.
                let usage = KeyUsage::new()
                    .critical()
                    .digital_signature()
                    .key_cert_sign()
                    .crl_sign()
                    .build()?;
                b.append_extension(usage)?;
                b.sign(key, MessageDigest::sha256())?;
            }
            Some((ca, ca_key)) => {
                b.set_issuer_name(ca.subject_name())?;
                b.append_extension(BasicConstraints::new().critical().build()?)?;
                b.append_extension(KeyUsage::new().critical().digital_signature().build()?)?;
                b.sign(ca_key, MessageDigest::sha256())?;
            }
        }
        Ok(b.build())
    };
    build().map_err(ssl("certificate"))
}

/// `document` signed by the CA as S/MIME with a detached signature (`openssl smime -sign
/// -text`, as SROS2 signs).
fn sign(document: &str, cert: &X509, key: &PKey<Private>) -> Result<Vec<u8>> {
    let flags = Pkcs7Flags::TEXT | Pkcs7Flags::DETACHED;
    Stack::new()
        .and_then(|certs| Pkcs7::sign(cert, key, &certs, document.as_bytes(), flags))
        .and_then(|p7| p7.to_smime(document.as_bytes(), flags))
        .map_err(ssl("S/MIME signing"))
}

fn write_private(path: &Path, pem: &[u8]) -> Result<()> {
    use std::os::unix::fs::PermissionsExt;
    write_file(path, pem)?;
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o600)).map_err(Error::io(path))
}

/// A relative symbolic link `path` → `target` (an existing one replaced).
fn link(target: &str, path: &Path) -> Result<()> {
    if path.symlink_metadata().is_ok() {
        std::fs::remove_file(path).map_err(Error::io(path))?;
    }
    std::os::unix::fs::symlink(target, path).map_err(Error::io(path))
}

/// A keystore's governance and permissions cover domains 0 to this, as SROS2's templates do;
/// Cyclone DDS refuses a document whose range goes past 230.
pub const MAX_SECURED_DOMAIN: u16 = 230;

/// The domain governance: domains 0-230; no unauthenticated participants; discovery,
/// liveliness, RTPS messages and every topic's data encrypted; access control on reads and
/// writes of every topic.
fn governance_xml() -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id_range><min>0</min><max>{MAX_SECURED_DOMAIN}</max></id_range>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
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
"#
    )
}

/// The permissions of enclave `name`: one grant to the certificate's subject, valid while it
/// is, allowing the policy's topics in domains 0-230 and denying the rest.
fn permissions_xml(name: &str, policy: &Policy, cert: &X509) -> Result<String> {
    let subject = format!("CN={name}");
    let (not_before, not_after) = (validity(cert.not_before())?, validity(cert.not_after())?);
    let (publish, subscribe) = policy.dds_topics();
    let topics = |names: &[String]| -> String {
        names
            .iter()
            .map(|t| format!("            <topic>{t}</topic>\n"))
            .collect()
    };
    Ok(format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="{name}">
      <subject_name>{subject}</subject_name>
      <validity>
        <not_before>{not_before}</not_before>
        <not_after>{not_after}</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id_range><min>0</min><max>{MAX_SECURED_DOMAIN}</max></id_range>
        </domains>
        <publish>
          <topics>
{}          </topics>
        </publish>
        <subscribe>
          <topics>
{}          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
"#,
        topics(&publish),
        topics(&subscribe),
    ))
}

/// An ASN.1 time as the permissions' `YYYY-MM-DDThh:mm:ss` (UTC).
fn validity(t: &openssl::asn1::Asn1TimeRef) -> Result<String> {
    // Asn1Time prints as "Jan  2 03:04:05 2026 GMT".
    let text = t.to_string();
    chrono::NaiveDateTime::parse_from_str(text.trim_end_matches(" GMT"), "%b %e %H:%M:%S %Y")
        .map(|d| d.format("%Y-%m-%dT%H:%M:%S").to_string())
        .map_err(|e| Error::invalid("certificate validity", format!("{text:?}: {e}")))
}
