//! Real-peer tests live in `tests/`; the scenario (Cyclone DDS peer) is `real_peer.py`,
//! run inside the private network namespace of `netns.sh`.
