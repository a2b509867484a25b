#![allow(clippy::unwrap_used)]
//! Regression test of `patches/rustdds-0.15.1-data-frag-inline-qos.patch` (docs/dependencies.md).
//!
//! RustDDS 0.15.1 wrote the inline QoS of a DATA_FRAG submessage with a one-byte Option tag
//! that the submessage header's length does not count, so every fragmented sample that carries
//! inline QoS was malformed on the wire. ros2-client puts `related_sample_identity` into the
//! inline QoS of every service reply, so every reply big enough to be fragmented was lost.
//!
//! RustDDS's submessage types are private (the patch carries the byte-level unit tests in
//! rustdds's own `data_frag.rs`), so this test works through the public API: one participant
//! writes a 200 kB sample (fragmented: RustDDS sends DATA_FRAG above ~64 kB) with a
//! related_sample_identity, as a service reply does, and a second participant must receive
//! it, byte for byte. Without the patch the reader never gets it. Like every DDS test of the
//! repository it runs in the private network namespace of `tests/ros/netns.sh` (it re-runs
//! itself there) and prints SKIPPED when no namespace can be made.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use ros2_client::dds::rustdds::{
    self, policy, DomainParticipant, QosPolicyBuilder, RTPSEntity, SampleIdentity, SequenceNumber,
    TopicKind, WriteOptionsBuilder,
};

const TEST_NAME: &str = "fragmented_sample_with_related_sample_identity_arrives";
const SAMPLE_BYTES: usize = 200_000;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

#[test]
fn fragmented_sample_with_related_sample_identity_arrives() {
    if std::env::var_os("UV_PRINT_IN_NETNS").is_none() {
        let netns = repo().join("tests/ros/netns.sh");
        let available = Command::new("bash")
            .arg(&netns)
            .arg("true")
            .status()
            .is_ok_and(|s| s.success());
        if !available {
            println!("SKIPPED: cannot create a private network namespace");
            return;
        }
        let status = Command::new("bash")
            .arg(&netns)
            .arg("timeout")
            .arg("60")
            .arg(std::env::current_exe().unwrap())
            .args(["--exact", TEST_NAME, "--nocapture", "--test-threads=1"])
            .status()
            .unwrap();
        assert!(
            status.success(),
            "the test inside the namespace failed: {status}"
        );
        return;
    }
    send_and_receive();
}

/// Inside the namespace: write one fragmented sample with inline QoS, read it in another
/// participant.
fn send_and_receive() {
    let qos = QosPolicyBuilder::new()
        .reliability(policy::Reliability::Reliable {
            max_blocking_time: rustdds::Duration::from_secs(1),
        })
        .durability(policy::Durability::TransientLocal)
        .history(policy::History::KeepLast { depth: 1 })
        .build();
    let writer_participant = DomainParticipant::new(0).unwrap();
    let reader_participant = DomainParticipant::new(0).unwrap();
    let type_name = "uv_print::test::Bytes".to_string();
    let topic_name = "uv_print_rustdds_data_frag".to_string();
    let writer_topic = writer_participant
        .create_topic(
            topic_name.clone(),
            type_name.clone(),
            &qos,
            TopicKind::NoKey,
        )
        .unwrap();
    let reader_topic = reader_participant
        .create_topic(topic_name, type_name, &qos, TopicKind::NoKey)
        .unwrap();
    let writer = writer_participant
        .create_publisher(&qos)
        .unwrap()
        .create_datawriter_no_key_cdr::<Vec<u8>>(&writer_topic, None)
        .unwrap();
    let mut reader = reader_participant
        .create_subscriber(&qos)
        .unwrap()
        .create_datareader_no_key_cdr::<Vec<u8>>(&reader_topic, None)
        .unwrap();

    let sample: Vec<u8> = (0..SAMPLE_BYTES).map(|i| (i * 7 % 251) as u8).collect();
    // What a ros2-client service server sends with its reply: the request's identity.
    let request = SampleIdentity {
        writer_guid: reader_participant.guid(),
        sequence_number: SequenceNumber::new(42),
    };
    writer
        .write_with_options(
            sample.clone(),
            WriteOptionsBuilder::new()
                .related_sample_identity(request)
                .build(),
        )
        .unwrap();

    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        if let Some(received) = reader.take_next_sample().unwrap() {
            let received = received.into_value();
            assert_eq!(received.len(), sample.len());
            assert!(received == sample, "the sample arrived with other bytes");
            return;
        }
        assert!(
            Instant::now() < deadline,
            "no sample within 20 s: the fragmented sample with inline QoS did not arrive"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}
