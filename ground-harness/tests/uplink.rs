//! The ground side of the uplink over a lossy in-memory link: whatever the
//! link drops, duplicates or corrupts, an upload ends with the new table
//! active (byte for byte) or, when it gives up, with the old table
//! untouched — never a mix; and over TCP against the native flight-core
//! loop.

use std::time::Duration;

use fsw_core::link::MAX_CHUNK_LEN;
use fsw_core::store::TableKey;
use ground_harness::uplink::{
    LinkFaults, MemoryLink, Session, UplinkSettings, encode_uploads, key_of, serve_stream, tcp_link,
};
use tables::TableKind;

fn settings(attempts: u32) -> UplinkSettings {
    UplinkSettings {
        chunk_len: 64,
        timeout: Duration::from_millis(1),
        attempts,
        drain: Duration::from_millis(0),
    }
}

#[test]
fn a_lossy_link_ends_with_the_new_table_or_the_old_one_never_a_mix() {
    let old = test_support::small_surrogate_image(0, 1, 1.0);
    let new = test_support::small_surrogate_image(0, 2, 2.0);
    assert_ne!(old, new);
    let key = key_of(&new).unwrap();
    assert_eq!(
        key,
        TableKey {
            kind: TableKind::Surrogate,
            table_id: 0
        }
    );
    let (mut completed, mut gave_up) = (0, 0);
    for seed in 0..200u64 {
        let mut store = test_support::store();
        test_support::upload_direct(&mut store, key, &old, 0).unwrap();
        let rate = 0.05 + 0.25 * (seed % 4) as f64 / 3.0;
        let faults = LinkFaults {
            drop: rate,
            duplicate: rate,
            corrupt: rate,
        };
        let mut link = MemoryLink::new(store, faults, seed);
        let mut log = |_: &str| {};
        let attempts = if seed % 2 == 0 { 8 } else { 2 };
        let result = Session::new(&mut link, settings(attempts), &mut log).upload(&new);
        let active = test_support::dump_all(&link.store, key).unwrap();
        match result {
            Ok(_) => {
                assert_eq!(active, new, "seed {seed}: upload said done");
                completed += 1;
            }
            Err(_) => {
                assert!(
                    active == old || active == new,
                    "seed {seed}: a mix is active"
                );
                gave_up += 1;
            }
        }
        // The store is never left in the middle of an upload that a clean
        // link could not finish.
        let mut clean = MemoryLink::new(link.store, LinkFaults::default(), seed);
        let mut log = |_: &str| {};
        Session::new(&mut clean, settings(3), &mut log)
            .upload(&new)
            .unwrap();
        assert_eq!(test_support::dump_all(&clean.store, key).unwrap(), new);
    }
    // Both paths were exercised.
    assert!(completed > 100, "{completed} completed");
    assert!(gave_up > 0, "no upload gave up");
}

#[test]
fn a_refused_image_leaves_the_active_table_and_says_why() {
    let old = test_support::small_surrogate_image(0, 1, 1.0);
    let mut bad = test_support::small_surrogate_image(0, 2, 2.0);
    let middle = bad.len() / 2;
    bad[middle] ^= 0x40;
    let key = key_of(&old).unwrap();
    let mut store = test_support::store();
    test_support::upload_direct(&mut store, key, &old, 0).unwrap();
    let mut link = MemoryLink::new(store, LinkFaults::default(), 1);
    let mut lines = Vec::new();
    let mut log = |line: &str| lines.push(line.to_string());
    // The ground refuses it itself …
    let local = Session::new(&mut link, settings(3), &mut log)
        .upload(&bad)
        .unwrap_err();
    assert!(local.to_string().contains("CRC"), "{local}");
    // … and so does the flight core when it arrives anyway.
    let meta = tables::decode_header(&old).unwrap().meta;
    let error = Session::new(&mut link, settings(3), &mut log)
        .upload_unchecked(key, &meta, &bad)
        .unwrap_err();
    assert!(error.to_string().contains("refused"), "{error}");
    assert_eq!(test_support::dump_all(&link.store, key).unwrap(), old);
    // Verification compares byte for byte.
    let mut log = |_: &str| {};
    let mut session = Session::new(&mut link, settings(3), &mut log);
    session.verify(&old).unwrap();
    let mismatch = session
        .verify(&test_support::small_surrogate_image(0, 2, 2.0))
        .unwrap_err();
    assert!(mismatch.to_string().contains("differs"), "{mismatch}");
}

#[test]
fn the_frame_stream_is_the_upload_commands_and_tcp_reaches_a_flight_core() {
    let images = vec![
        test_support::small_surrogate_image(0, 3, 1.5),
        test_support::small_surrogate_image(1, 4, 0.5),
    ];
    let stream = encode_uploads(&images, MAX_CHUNK_LEN).unwrap();
    // begin + chunks + commit + activate per image, each frame ending in 0.
    let frames = stream.iter().filter(|&&b| b == 0).count();
    let expected: usize = images
        .iter()
        .map(|i| 3 + i.len().div_ceil(MAX_CHUNK_LEN))
        .sum();
    assert_eq!(frames, expected);
    // Replaying the stream into a store activates both images.
    let mut store = test_support::store();
    let mut pending = stream.clone();
    while let Some(end) = pending.iter().position(|&b| b == 0) {
        let mut frame: Vec<u8> = pending.drain(..=end).collect();
        let mut reply = vec![0u8; fsw_core::link::MAX_FRAME_LEN];
        fsw_core::link::handle_frame(
            &mut store,
            &mut fsw_core::DecisionWorkspace::new(),
            &mut frame,
            &mut reply,
        )
        .unwrap();
    }
    for image in &images {
        let key = key_of(image).unwrap();
        assert_eq!(&test_support::dump_all(&store, key).unwrap(), image);
    }
    // Over TCP to the native flight-core loop.
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let address = listener.local_addr().unwrap().to_string();
    let server = std::thread::spawn(move || {
        let (mut socket, _) = listener.accept().unwrap();
        let mut store = test_support::store();
        serve_stream(&mut socket, &mut store).unwrap();
        store
    });
    {
        let mut link = tcp_link(&address, Duration::from_secs(5)).unwrap();
        let mut log = |_: &str| {};
        let mut session = Session::new(
            &mut link,
            UplinkSettings {
                timeout: Duration::from_secs(5),
                ..UplinkSettings::default()
            },
            &mut log,
        );
        for image in &images {
            session.upload(image).unwrap();
            session.verify(image).unwrap();
        }
    }
    let store = server.join().unwrap();
    for image in &images {
        let key = key_of(image).unwrap();
        assert_eq!(&test_support::dump_all(&store, key).unwrap(), image);
    }
}
