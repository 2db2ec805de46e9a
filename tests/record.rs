//! Recordings: round trip through the mcap reader, session names, and a `kill -9` loses at
//! most the last decision period.

mod common;

use std::ffi::OsStr;
use std::io::BufRead;
use std::process::{Command, Stdio};

use wakesteer::io::msgs::Decision;
use wakesteer::io::record::from_cdr;

fn wind_csv(path: &std::path::Path, seconds: usize) {
    let mut text = String::from("t,speed,direction,ti\n");
    for k in 0..seconds {
        text += &format!(
            "{k},{},{},0.06\n",
            8.0 + (k as f64 / 300.0).sin(),
            250.0 + 40.0 * k as f64 / seconds as f64
        );
    }
    std::fs::write(path, text).unwrap();
}

/// Decisions readable from a (possibly unfinished) file, chunk by chunk.
fn decisions(bytes: &[u8]) -> Vec<Decision> {
    let mut out = Vec::new();
    for m in mcap::MessageStream::new(bytes).unwrap() {
        match m {
            Ok(m) if m.channel.topic == "/wakesteer/decision" => {
                out.push(from_cdr(&m.data).unwrap())
            }
            Ok(_) => {}
            Err(_) => break, // the torn end of a killed file
        }
    }
    out
}

#[test]
fn dry_run_recording_round_trips() {
    let dir = std::env::temp_dir().join(format!("wakesteer-rec-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    wind_csv(&dir.join("wind.csv"), 200);
    let wind = dir.join("wind.csv");
    let args = [
        OsStr::new("dry-run"),
        OsStr::new("--wind"),
        wind.as_os_str(),
    ];
    common::wakesteer_ok(args.into_iter().chain([OsStr::new("-o"), dir.as_os_str()]));
    let bytes = std::fs::read(dir.join("dry_run_000.mcap")).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a finished file has a summary");
    let topics: Vec<&str> = summary
        .channels
        .values()
        .map(|c| c.topic.as_str())
        .collect();
    for t in [
        "/wind_farm/wind_condition",
        "/wind_farm/turbine_states",
        "/wind_farm/yaw_setpoints",
        "/wakesteer/decision",
    ] {
        assert!(topics.contains(&t), "{t} missing: {topics:?}");
    }
    for c in summary.channels.values() {
        assert_eq!(c.message_encoding, "cdr");
        assert!(c.metadata["offered_qos_profiles"].contains("reliability: 1"));
        assert_eq!(c.schema.as_ref().unwrap().encoding, "ros2msg");
    }
    let d = decisions(&bytes);
    assert_eq!(d.len(), 19);
    assert!(d
        .iter()
        .all(|d| d.yaw_offset.iter().all(|y| (-25.0..=25.0).contains(y))));
    assert_eq!(d[0].turbine_ids.len(), 80);
    std::fs::remove_dir_all(dir).unwrap();
}

/// A node's session takes a name no recording in its directory has, even when one started
/// in the same second, and names the newest session before it.
#[test]
fn a_new_session_takes_a_free_name_and_links_to_the_newest() {
    use wakesteer::io::record::next_session;
    let dir = common::temp_dir("session-names");
    assert_eq!(
        next_session(&dir, "wakesteer", 100),
        ("wakesteer_100".into(), None)
    );
    assert_eq!(
        next_session(&dir.join("absent"), "wakesteer", 100),
        ("wakesteer_100".into(), None)
    );
    for f in [
        "wakesteer_99_000.mcap",
        "wakesteer_100_000.mcap",
        "wakesteer_100_001.mcap",
        "wakesteer_100-1_000.mcap",
        "other_500_000.mcap",
        "wakesteer_x_000.mcap",
    ] {
        std::fs::write(dir.join(f), b"").unwrap();
    }
    let newest = Some("wakesteer_100-1".to_string());
    assert_eq!(
        next_session(&dir, "wakesteer", 100),
        ("wakesteer_100-2".into(), newest.clone())
    );
    assert_eq!(
        next_session(&dir, "wakesteer", 101),
        ("wakesteer_101".into(), newest)
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn kill_9_loses_at_most_the_last_decision_period() {
    let dir = std::env::temp_dir().join(format!("wakesteer-kill-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    wind_csv(&dir.join("wind.csv"), 36_000);
    let mut child = Command::new(env!("CARGO_BIN_EXE_wakesteer"))
        .args(["dry-run", "--wind"])
        .arg(dir.join("wind.csv"))
        .arg("-o")
        .arg(&dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut lines = std::io::BufReader::new(child.stdout.take().unwrap()).lines();
    let mut announced = 0;
    while announced < 6 {
        let line = lines.next().expect("the dry run ended early").unwrap();
        if line.starts_with("decision ") {
            announced += 1;
        }
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let bytes = std::fs::read(dir.join("dry_run_000.mcap")).unwrap();
    assert!(
        mcap::Summary::read(&bytes)
            .map(|s| s.is_none())
            .unwrap_or(true),
        "killed: no summary"
    );
    let d = decisions(&bytes);
    assert!(
        d.len() >= announced,
        "{} decisions on disk, {announced} announced before the kill",
        d.len()
    );
    assert_eq!(
        d.iter().map(|d| d.sequence).collect::<Vec<_>>(),
        (1..=d.len() as u64).collect::<Vec<_>>()
    );
    std::fs::remove_dir_all(dir).unwrap();
}

mod decoding {
    use wakesteer::io::msgs::{Decision, YawSetpoints};
    use wakesteer::io::record::{from_cdr, to_cdr};

    #[test]
    fn cdr_round_trips_and_refuses_damage() {
        let d = Decision {
            sequence: 7,
            turbine_ids: vec!["A".into()],
            yaw_offset: vec![1.5],
            fallback: "x".into(),
            recording: String::new(),
            ..Default::default()
        };
        let bytes = to_cdr(&d).unwrap();
        assert_eq!(
            &bytes[..4],
            &[0, 1, 0, 0],
            "XCDR1 little-endian encapsulation"
        );
        assert_eq!(from_cdr::<Decision>(&bytes).unwrap(), d);
        for cut in [0, 3, 4, 10, bytes.len() - 1] {
            assert!(
                from_cdr::<Decision>(&bytes[..cut]).is_err(),
                "truncated at {cut}"
            );
        }
        let sp = to_cdr(&YawSetpoints {
            turbine_ids: vec!["WT01".into()],
            ..Default::default()
        })
        .unwrap();
        let mut huge = sp.clone();
        huge[4 + 8..4 + 12].copy_from_slice(&u32::MAX.to_le_bytes()); // frame_id length, after sec and nanosec
        assert!(
            from_cdr::<YawSetpoints>(&huge).is_err(),
            "a corrupt length fails, without allocating"
        );
    }
}

/// The fuzz target for message decoding: random bytes, and damaged valid encodings (which reach
/// deeper than pure noise), for every message type. Decoding may fail; it must not panic, hang or
/// allocate on a corrupt length.
mod fuzz {
    use proptest::prelude::*;
    use wakesteer::io::msgs::{
        Decision, Header, TurbineState, TurbineStates, WindCondition, YawSetpoints,
    };
    use wakesteer::io::record::{from_cdr, to_cdr};

    fn valid_encodings() -> Vec<Vec<u8>> {
        let header = Header {
            frame_id: "farm".into(),
            ..Default::default()
        };
        vec![
            to_cdr(&WindCondition {
                header: header.clone(),
                speed: 8.0,
                direction: 270.0,
                turbulence_intensity: 0.06,
            })
            .unwrap(),
            to_cdr(&TurbineStates {
                header: header.clone(),
                turbines: vec![
                    TurbineState {
                        turbine_id: "WT01".into(),
                        available: true,
                        ..Default::default()
                    };
                    3
                ],
            })
            .unwrap(),
            to_cdr(&YawSetpoints {
                header: header.clone(),
                turbine_ids: vec!["WT01".into(), "WT02".into()],
                yaw_offset: vec![5.0, -5.0],
                ..Default::default()
            })
            .unwrap(),
            to_cdr(&Decision {
                header,
                turbine_ids: vec!["WT01".into()],
                yaw_offset: vec![1.0],
                fallback: "stale wind".into(),
                recording: String::new(),
                ..Default::default()
            })
            .unwrap(),
        ]
    }

    fn decode_all(bytes: &[u8]) {
        let _ = from_cdr::<WindCondition>(bytes);
        let _ = from_cdr::<TurbineStates>(bytes);
        let _ = from_cdr::<YawSetpoints>(bytes);
        let _ = from_cdr::<Decision>(bytes);
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 20_000, ..ProptestConfig::default() })]

        #[test]
        fn random_bytes_never_panic(mut bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
            decode_all(&bytes);
            if bytes.len() >= 4 {
                bytes[..4].copy_from_slice(&[0, 1, 0, 0]); // past the header check
                decode_all(&bytes);
            }
        }

        #[test]
        fn damaged_messages_never_panic(
            which in 0usize..4,
            flips in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
            cut in any::<prop::sample::Index>(),
        ) {
            let mut bytes = valid_encodings()[which].clone();
            for (at, value) in flips {
                let k = at.index(bytes.len());
                bytes[k] = value;
            }
            decode_all(&bytes);
            decode_all(&bytes[..cut.index(bytes.len() + 1)]);
        }
    }
}
