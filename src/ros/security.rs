//! Which enclave a node secures its participant with: its `security:` section and ROS 2's
//! variables, resolved as ROS 2 resolves them, and the enclave's files checked before DDS
//! reads them so that a missing or forged file is named.
//!
//! The variables can turn security on (`ROS_SECURITY_ENABLE=true`) and override the keystore,
//! the enclave and the strategy, never turn off a section the configuration has: on an
//! operational network a stray variable must not unsecure a node.

use std::path::{Path, PathBuf};

use openssl::pkcs7::{Pkcs7, Pkcs7Flags};
use openssl::stack::Stack;
use openssl::x509::store::X509StoreBuilder;
use openssl::x509::X509;

use super::keystore::{invalid_file, read_certificate, read_private_key};
use crate::control::config::{Security, Strategy};
use crate::error::{read_bytes, Error, Result};

/// The files of an enclave DDS Security reads (ROS 2's names, rmw_dds_common's list).
pub const ENCLAVE_FILES: [&str; 6] = [
    "identity_ca.cert.pem",
    "cert.pem",
    "key.pem",
    "permissions_ca.cert.pem",
    "governance.p7s",
    "permissions.p7s",
];

/// The enclave folder to secure a node with (`None`: unsecured), from its configuration,
/// its own enclave name and the environment `var` reads.
pub fn enclave(
    config: Option<&Security>,
    own: &str,
    var: &dyn Fn(&str) -> Option<String>,
) -> Result<Option<PathBuf>> {
    let var = |k: &str| var(k).filter(|v| !v.trim().is_empty());
    let from_env = match var("ROS_SECURITY_ENABLE").as_deref().map(str::trim) {
        None | Some("false") => false,
        Some("true") => true,
        Some(v) => {
            return Err(Error::invalid(
                "ROS_SECURITY_ENABLE",
                format!("{v:?} is neither true nor false"),
            ))
        }
    };
    if config.is_none() && !from_env {
        return Ok(None);
    }
    let keystore = match (var("ROS_SECURITY_KEYSTORE"), config) {
        (Some(k), _) => PathBuf::from(k),
        (None, Some(c)) => c.keystore.clone(),
        (None, None) => {
            return Err(Error::invalid(
                "ROS_SECURITY_KEYSTORE",
                "is not set: ROS_SECURITY_ENABLE=true needs a keystore",
            ))
        }
    };
    let strategy = match var("ROS_SECURITY_STRATEGY").as_deref().map(str::trim) {
        Some("Enforce") => Strategy::Enforce,
        Some("Permissive") => Strategy::Permissive,
        Some(v) => {
            return Err(Error::invalid(
                "ROS_SECURITY_STRATEGY",
                format!("{v:?} is neither Enforce nor Permissive"),
            ))
        }
        None => config.map_or(Strategy::Enforce, |c| c.strategy),
    };
    let name = var("ROS_SECURITY_ENCLAVE_OVERRIDE")
        .or_else(|| config.and_then(|c| c.enclave.clone()))
        .unwrap_or_else(|| own.to_owned());
    crate::control::config::check_topic_name(&name).map_err(|reason| {
        Error::invalid(
            "ROS_SECURITY_ENCLAVE_OVERRIDE",
            format!("{name:?} {reason}"),
        )
    })?;
    let dir = super::keystore::Keystore::open(&keystore)
        .map(|k| k.enclave_dir(&name))
        .and_then(|dir| check_enclave(&dir).map(|()| dir));
    match (dir, strategy) {
        (Ok(dir), _) => Ok(Some(dir)),
        (Err(e), Strategy::Permissive) if is_missing(&e) => {
            tracing::warn!("security: {e}; running unsecured (strategy Permissive)");
            Ok(None)
        }
        (Err(e), _) => Err(Error::invalid(
            format!("security (enclave {name})"),
            e.to_string(),
        )),
    }
}

fn is_missing(e: &Error) -> bool {
    matches!(e, Error::Parse { reason, .. } if reason.starts_with("missing"))
}

/// Checks an enclave before DDS reads it: every file there, the identity issued by the
/// identity CA, the key the identity's, and both documents signed by the permissions CA.
pub fn check_enclave(dir: &Path) -> Result<()> {
    for f in ENCLAVE_FILES {
        let path = dir.join(f);
        if !path.is_file() {
            return Err(Error::Parse {
                path,
                reason: "missing from the enclave".into(),
            });
        }
    }
    let cert = |f: &str| read_certificate(&dir.join(f));
    let (identity_ca, identity, permissions_ca) = (
        cert("identity_ca.cert.pem")?,
        cert("cert.pem")?,
        cert("permissions_ca.cert.pem")?,
    );
    let key = read_private_key(&dir.join("key.pem"))?;
    let signed_by = |issuer: &X509, subject: &X509| -> bool {
        issuer
            .public_key()
            .and_then(|k| subject.verify(&k))
            .unwrap_or(false)
    };
    if !signed_by(&identity_ca, &identity) {
        return Err(refused(
            dir,
            "cert.pem",
            "is not issued by identity_ca.cert.pem",
        ));
    }
    if !identity.public_key().is_ok_and(|k| k.public_eq(&key)) {
        return Err(refused(dir, "key.pem", "is not the key of cert.pem"));
    }
    for doc in ["governance.p7s", "permissions.p7s"] {
        verify_document(&dir.join(doc), &permissions_ca)?;
    }
    Ok(())
}

/// Verifies an S/MIME document against the permissions CA.
fn verify_document(path: &Path, ca: &X509) -> Result<()> {
    let bytes = read_bytes(path)?;
    let verify = || -> std::result::Result<(), openssl::error::ErrorStack> {
        let (p7, content) = Pkcs7::from_smime(&bytes)?;
        let mut store = X509StoreBuilder::new()?;
        store.add_cert(ca.clone())?;
        let store = store.build();
        let certs = Stack::new()?;
        p7.verify(
            &certs,
            &store,
            content.as_deref(),
            None,
            Pkcs7Flags::empty(),
        )
    };
    verify().map_err(|e| invalid_file(path, "S/MIME signed by permissions_ca.cert.pem", e))
}

fn refused(dir: &Path, file: &str, reason: &str) -> Error {
    Error::Parse {
        path: dir.join(file),
        reason: reason.into(),
    }
}
