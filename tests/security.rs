//! DDS Security's keystore and enclave resolution: `wakesteer keystore` makes SROS2's layout,
//! OpenSSL's own command line verifies what it signed, forged or missing files are named, and
//! the `ROS_SECURITY_*` variables resolve as ROS 2 resolves them. (The secured closed loop
//! runs in tests/closed_loop.rs.)

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use wakesteer::control::config::{Security, Strategy};
use wakesteer::ros::keystore::{Keystore, Policy, CONTROLLER_ENCLAVE, PLANT_ENCLAVE};
use wakesteer::ros::security::{check_enclave, enclave, ENCLAVE_FILES};

/// A keystore with both of wakesteer's enclaves, made with the command line.
fn keystore(name: &str) -> PathBuf {
    let dir = common::temp_dir(name).join("keys");
    let dir_s = dir.to_str().unwrap();
    common::wakesteer_ok(["keystore", "create", dir_s]);
    for e in [CONTROLLER_ENCLAVE, PLANT_ENCLAVE] {
        common::wakesteer_ok(["keystore", "enclave", dir_s, e]);
    }
    dir
}

/// An enclave `/stranger` in keystore `keys`, granted only the topic `/other`.
fn stranger(keys: &str) {
    common::wakesteer_ok([
        "keystore",
        "enclave",
        keys,
        "/stranger",
        "--publish",
        "/other",
    ]);
}

fn no_env(_: &str) -> Option<String> {
    None
}

fn config(keystore: &Path, strategy: Strategy) -> Security {
    Security {
        keystore: keystore.to_owned(),
        enclave: None,
        strategy,
    }
}

#[test]
fn the_keystore_has_sros2s_layout_and_openssl_verifies_its_signatures() {
    let dir = keystore("keystore-layout");
    for f in [
        "public/ca.cert.pem",
        "public/identity_ca.cert.pem",
        "public/permissions_ca.cert.pem",
        "private/ca.key.pem",
        "enclaves/governance.xml",
        "enclaves/governance.p7s",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let controller = dir.join("enclaves/wakesteer/controller");
    for f in ENCLAVE_FILES.iter().chain(&["permissions.xml"]) {
        assert!(controller.join(f).is_file(), "enclave file {f} missing");
    }
    check_enclave(&controller).unwrap();
    check_enclave(&dir.join("enclaves/wakesteer/plant")).unwrap();

    // An independent check: the openssl command verifies both documents against the CA and
    // the identity against the identity CA.
    let ca = dir.join("public/permissions_ca.cert.pem");
    for doc in ["governance.p7s", "permissions.p7s"] {
        let out = Command::new("openssl")
            .args(["smime", "-verify", "-in"])
            .arg(controller.join(doc))
            .arg("-CAfile")
            .arg(&ca)
            .output()
            .expect("the openssl command runs");
        assert!(
            out.status.success(),
            "{doc}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            String::from_utf8_lossy(&out.stdout).contains("<dds"),
            "{doc}"
        );
    }
    let out = Command::new("openssl")
        .args(["verify", "-CAfile"])
        .arg(dir.join("public/identity_ca.cert.pem"))
        .arg(controller.join("cert.pem"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let subject = Command::new("openssl")
        .args(["x509", "-noout", "-subject", "-in"])
        .arg(controller.join("cert.pem"))
        .output()
        .unwrap();
    assert!(
        String::from_utf8_lossy(&subject.stdout).contains("CN = /wakesteer/controller"),
        "{}",
        String::from_utf8_lossy(&subject.stdout)
    );
    let _ = std::fs::remove_dir_all(dir.parent().unwrap());
}

/// Each enclave is granted its own node's topics and nothing else: the controller publishes
/// setpoints and decisions, the plant wind, states and the clock.
#[test]
fn each_enclave_may_publish_only_its_own_topics() {
    let dir = keystore("keystore-permissions");
    let section = |enclave: &str, tag: &str| -> String {
        let xml = std::fs::read_to_string(
            dir.join("enclaves")
                .join(enclave.trim_start_matches('/'))
                .join("permissions.xml"),
        )
        .unwrap();
        let open = format!("<{tag}>");
        let close = format!("</{tag}>");
        let start = xml.find(&open).unwrap();
        xml[start..start + xml[start..].find(&close).unwrap()].to_owned()
    };
    let controller_pub = section(CONTROLLER_ENCLAVE, "publish");
    let plant_pub = section(PLANT_ENCLAVE, "publish");
    for t in ["rt/wind_farm/yaw_setpoints", "rt/wakesteer/decision"] {
        assert!(
            controller_pub.contains(&format!("<topic>{t}</topic>")),
            "{t}"
        );
        assert!(!plant_pub.contains(&format!("<topic>{t}</topic>")), "{t}");
    }
    for t in [
        "rt/wind_farm/wind_condition",
        "rt/wind_farm/turbine_states",
        "rt/clock",
    ] {
        assert!(plant_pub.contains(&format!("<topic>{t}</topic>")), "{t}");
        assert!(
            !controller_pub.contains(&format!("<topic>{t}</topic>")),
            "{t}"
        );
    }
    assert!(section(CONTROLLER_ENCLAVE, "subscribe").contains("rt/wind_farm/wind_condition"));

    // Another enclave is granted only what is named; with nothing named it is refused.
    let keys = dir.to_str().unwrap();
    let out = common::wakesteer(["keystore", "enclave", keys, "/stranger"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--publish"));
    stranger(keys);
    let stranger = section("/stranger", "publish");
    assert!(stranger.contains("<topic>rt/other</topic>"));
    assert!(!stranger.contains("wind_farm"));
    let _ = std::fs::remove_dir_all(dir.parent().unwrap());
}

#[test]
fn a_bad_keystore_request_is_refused_by_name() {
    let dir = common::temp_dir("keystore-refused");
    std::fs::write(dir.join("file"), "").unwrap();
    let out = common::wakesteer(["keystore", "create", dir.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("not empty"));
    let keys = dir.join("keys");
    Keystore::create(&keys).unwrap();
    for (enclave, publish, reason) in [
        ("wakesteer/controller", "/a", "must start with /"),
        ("/wakesteer//controller", "/a", "empty token"),
        ("/x", "no_slash", "publish"),
        ("/x", "/a b", "publish"),
    ] {
        let policy = Policy {
            publish: vec![publish.into()],
            ..Policy::default()
        };
        let e = Keystore::open(&keys)
            .unwrap()
            .create_enclave(enclave, &policy)
            .unwrap_err()
            .to_string();
        assert!(e.contains(reason), "{enclave} {publish}: {e}");
    }
    let e = Keystore::open(&dir).unwrap_err().to_string();
    assert!(
        e.contains("ca.cert.pem") && e.contains("not a keystore"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// A forged document, a key that is not the identity's and a missing file are each named;
/// with Permissive a missing file lets the node run unsecured, never a forged one.
#[test]
fn forged_or_missing_enclave_files_are_named() {
    let dir = keystore("keystore-forged");
    let other = keystore("keystore-other");
    let controller = dir.join("enclaves/wakesteer/controller");
    let foreign = other.join("enclaves/wakesteer/controller");
    let resolve = |strategy| enclave(Some(&config(&dir, strategy)), CONTROLLER_ENCLAVE, &no_env);
    assert_eq!(
        resolve(Strategy::Enforce).unwrap(),
        Some(controller.clone())
    );

    for (file, reason) in [
        ("permissions.p7s", "signed by permissions_ca.cert.pem"),
        ("key.pem", "is not the key of cert.pem"),
        ("cert.pem", "is not issued by identity_ca.cert.pem"),
    ] {
        let own = controller.join(file);
        let saved = std::fs::read(&own).unwrap();
        std::fs::copy(foreign.join(file), &own).unwrap();
        for strategy in [Strategy::Enforce, Strategy::Permissive] {
            let e = resolve(strategy).unwrap_err().to_string();
            assert!(e.contains(file) && e.contains(reason), "{file}: {e}");
        }
        std::fs::write(&own, saved).unwrap();
    }

    std::fs::remove_file(controller.join("cert.pem")).unwrap();
    let e = resolve(Strategy::Enforce).unwrap_err().to_string();
    assert!(e.contains("cert.pem") && e.contains("missing"), "{e}");
    assert_eq!(resolve(Strategy::Permissive).unwrap(), None);
    for d in [dir, other] {
        let _ = std::fs::remove_dir_all(d.parent().unwrap());
    }
}

/// ROS 2's variables: ROS_SECURITY_ENABLE=true secures a node without a section (and needs
/// a keystore), the others override the section's keys, and bad values are named. No
/// variable turns off a section.
#[test]
fn the_ros_security_variables_resolve_as_ros2s() {
    let dir = keystore("keystore-env");
    let keys = dir.to_str().unwrap().to_owned();
    let env = |pairs: &'static [(&'static str, &'static str)], keys: String| {
        move |k: &str| -> Option<String> {
            if k == "ROS_SECURITY_KEYSTORE" && pairs.iter().any(|(p, _)| *p == "KEYSTORE") {
                return Some(keys.clone());
            }
            pairs
                .iter()
                .find(|(p, _)| *p == k)
                .map(|(_, v)| v.to_string())
        }
    };
    assert_eq!(enclave(None, CONTROLLER_ENCLAVE, &no_env).unwrap(), None);
    let on = env(
        &[("ROS_SECURITY_ENABLE", "true"), ("KEYSTORE", "")],
        keys.clone(),
    );
    assert_eq!(
        enclave(None, CONTROLLER_ENCLAVE, &on).unwrap(),
        Some(dir.join("enclaves/wakesteer/controller"))
    );
    let other = env(
        &[
            ("ROS_SECURITY_ENABLE", "true"),
            ("KEYSTORE", ""),
            ("ROS_SECURITY_ENCLAVE_OVERRIDE", "/wakesteer/plant"),
        ],
        keys.clone(),
    );
    assert_eq!(
        enclave(None, CONTROLLER_ENCLAVE, &other).unwrap(),
        Some(dir.join("enclaves/wakesteer/plant"))
    );
    let off = env(&[("ROS_SECURITY_ENABLE", "false")], keys.clone());
    let section = config(&dir, Strategy::Enforce);
    assert!(enclave(Some(&section), CONTROLLER_ENCLAVE, &off)
        .unwrap()
        .is_some());

    for (pairs, named) in [
        (
            &[("ROS_SECURITY_ENABLE", "true")][..],
            "ROS_SECURITY_KEYSTORE",
        ),
        (&[("ROS_SECURITY_ENABLE", "yes")][..], "ROS_SECURITY_ENABLE"),
        (
            &[
                ("ROS_SECURITY_ENABLE", "true"),
                ("KEYSTORE", ""),
                ("ROS_SECURITY_STRATEGY", "Strict"),
            ][..],
            "ROS_SECURITY_STRATEGY",
        ),
        (
            &[
                ("ROS_SECURITY_ENABLE", "true"),
                ("KEYSTORE", ""),
                ("ROS_SECURITY_ENCLAVE_OVERRIDE", "/nobody"),
            ][..],
            "nobody",
        ),
    ] {
        let e = enclave(None, CONTROLLER_ENCLAVE, &env(pairs, keys.clone()))
            .unwrap_err()
            .to_string();
        assert!(e.contains(named), "{pairs:?}: {e}");
    }
    let _ = std::fs::remove_dir_all(dir.parent().unwrap());
}

/// Access control: a participant with a valid identity may write only the topics its
/// permissions grant. The controller's enclave cannot publish wind, nor an enclave granted
/// another topic the farm's topics; each may publish what it was granted.
#[test]
fn access_control_refuses_topics_an_enclave_was_not_granted() {
    use rustdds::dds::result::CreateError;
    use rustdds::{
        DomainParticipantBuilder, DomainParticipantSecurityConfigFiles, QosPolicyBuilder, TopicKind,
    };
    let dir = keystore("keystore-access");
    let keys = dir.to_str().unwrap();
    stranger(keys);
    let domain = 150 + (std::process::id() % 50) as u16;
    let qos = QosPolicyBuilder::new().build();
    // Whether `enclave` may write DDS topic `name`: refused at the topic or at the writer.
    let may_write = |enclave: &str, name: &str| -> bool {
        let files = DomainParticipantSecurityConfigFiles::with_ros_default_names(
            dir.join("enclaves").join(enclave),
            String::new(),
        );
        let p = DomainParticipantBuilder::new(domain)
            .with_only_networks([std::net::Ipv4Addr::LOCALHOST])
            .builtin_security(files)
            .build()
            .unwrap();
        let refused = |e: CreateError| match e {
            CreateError::NotAllowedBySecurity { .. } => false,
            other => panic!("{enclave} on {name}: {other:?}"),
        };
        let topic = match p.create_topic(name.into(), "T".into(), &qos, TopicKind::NoKey) {
            Ok(t) => t,
            Err(e) => return refused(e),
        };
        let publisher = p.create_publisher(&qos).unwrap();
        match publisher.create_datawriter_no_key_cdr::<String>(&topic, None) {
            Ok(_) => true,
            Err(e) => refused(e),
        }
    };
    assert!(may_write(
        "wakesteer/controller",
        "rt/wind_farm/yaw_setpoints"
    ));
    assert!(!may_write(
        "wakesteer/controller",
        "rt/wind_farm/wind_condition"
    ));
    assert!(may_write("wakesteer/plant", "rt/wind_farm/wind_condition"));
    assert!(!may_write("wakesteer/plant", "rt/wind_farm/yaw_setpoints"));
    assert!(may_write("stranger", "rt/other"));
    for topic in [
        "rt/wind_farm/yaw_setpoints",
        "rt/wind_farm/wind_condition",
        "rt/clock",
    ] {
        assert!(!may_write("stranger", topic), "{topic}");
    }
    let _ = std::fs::remove_dir_all(dir.parent().unwrap());
}

#[test]
fn a_secured_node_refuses_a_domain_its_keystore_does_not_cover() {
    let dir = keystore("keystore-domain");
    let config = dir.parent().unwrap().join("controller.yaml");
    std::fs::write(
        &config,
        format!(
            "layout: {}/config/layouts/hornsrev1.yaml\nsecurity: {{keystore: {}}}\n\
             recording: {{dir: {}}}\n",
            env!("CARGO_MANIFEST_DIR"),
            dir.display(),
            dir.parent().unwrap().join("rec").display()
        ),
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_wakesteer"))
        .args(["run", "--config", config.to_str().unwrap()])
        .env("ROS_DOMAIN_ID", "231")
        .env("ROS_LOCALHOST_ONLY", "1")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{stderr}");
    assert!(
        stderr.contains("ROS_DOMAIN_ID")
            && stderr.contains("231: a secured node's keystore covers domains 0-230"),
        "{stderr}"
    );
}
